// The rig schema's field tables: for each struct of a section, one row per field with its YAML
// key, its accepted values, its reload class and its doc line. The loader, the emitter, the
// reload comparison, the hot-reload application and the options table of docs/configuration.md
// all walk these tables (schema.cpp), so a field is declared once. Defaults are the structs' own
// member initializers (rig.hpp and the module option headers); the tables only read them.
//
// Private to config/. Tables are built once (function-local statics) and read-only after that:
// thread-safe.
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "mvpd/base/input_file.hpp"
#include "mvpd/base/yaml/reader.hpp"
#include "mvpd/config/compare.hpp"
#include "mvpd/config/rig.hpp"

namespace mvpd::config::schema {

// What a field's reader may need from the loader beyond the YAML node.
struct ReadContext {
  YamlReader& reader;
  // A path relative to the rig file's directory, made absolute.
  std::function<std::string(const std::string&)> resolve_path;
  // A path that must name a usable file of `kind`; the problem is recorded at `node` otherwise.
  std::function<std::optional<std::string>(const YAML::Node& node, const std::string& what,
                                           InputLimits kind)>
      existing_file;
  // Called with inference.model_config once it names an existing file (the model check).
  std::function<void(const YAML::Node& node, const std::string& path)> model_config_read;
  // Where each field was read (key as tracking::option_problems() names it: "gate_mm",
  // "kalman.process_noise_mm_s2"), so that the tracker's problems are placed at their key; null
  // outside `tracking:`. Nodes are stored by copy construction only: assigning a YAML::Node would
  // overwrite the document.
  std::map<std::string, YAML::Node>* placed = nullptr;
  std::string place_prefix;  // prepended to keys stored in `placed` ("one_euro.")
};

// Collects what the comparison finds: differences (diff) and, for the completeness test, the
// (struct, field) pairs classified (seen). Either may be null.
struct CompareSink {
  RigDiff* diff = nullptr;
  std::set<std::pair<std::string, std::string>>* seen = nullptr;

  void field(const std::string& type, const std::string& prefix, const std::string& member,
             bool same, Reload reload, const std::string& group) {
    if (seen != nullptr) seen->emplace(type, member);
    if (diff != nullptr && !same)
      diff->changes.push_back(
          {prefix + member, reload, reload == Reload::kRestart ? group : std::string()});
  }
  void seen_only(const std::string& type, const std::string& member) {
    if (seen != nullptr) seen->emplace(type, member);
  }
};

// One row of the options table in docs/configuration.md.
struct DocRow {
  std::string key;  // "sync.tolerance_ms"
  std::string default_value;
  std::string values;  // "0 .. 10000", "timestamp | trigger"
  Reload reload = Reload::kRestart;
  std::string doc;
};

template <typename S>
struct Table;

// A field of struct S: a YAML key (empty: not in the file, compared only) and the operations the
// schema's users need, each written once per kind of value by the factories below.
template <typename S>
struct Field {
  std::string key;     // YAML key in the section's map
  std::string member;  // name in compare()'s FieldChange (prefix + member)
  Reload reload = Reload::kRestart;
  std::string group;  // restart group, as the daemon's reload line names it
  std::string doc;
  std::string values;  // accepted values, for the doc table

  // Reads map[key] (when present) into S; `path` is the section's dotted YAML path with a
  // trailing '.' ("transport.qos.").
  std::function<void(ReadContext&, const YAML::Node& map, const std::string& path, S&)> read;
  // Writes "key: value" (or nothing) into the open map.
  std::function<void(YAML::Emitter&, const S&)> emit;
  // The scalar as emitted, for the doc table's default column; null for maps.
  std::function<std::string(const S&)> text;
  // A scalar: whether two structs hold the same value, and the copy of a hot one.
  std::function<bool(const S&, const S&)> same;
  std::function<void(S& to, const S& from)> assign;
  // A nested map: its own comparison, hot copy and doc rows (`path`: "transport.qos.").
  std::function<void(CompareSink&, const std::string& type, const std::string& prefix, const S& a,
                     const S& b)>
      nested;
  std::function<void(S& to, const S& from)> nested_take_hot;
  std::function<void(std::vector<DocRow>&, const std::string& path, const S& defaults)> rows;
  // A struct whose keys sit in this section's own map (tracking's options): those keys.
  std::function<std::vector<std::string>()> inline_keys;
  // When the key is absent and must not be: the sentence, at the section's map.
  std::string required;
  std::string default_text;          // overrides text(defaults) in the doc table
  bool required_after_path = false;  // `required` follows the section's path

  Field&& hot() && {
    reload = Reload::kHot;
    return std::move(*this);
  }
  Field&& ignored() && {
    reload = Reload::kIgnored;
    return std::move(*this);
  }
  Field&& in(std::string g) && {
    group = std::move(g);
    return std::move(*this);
  }
  Field&& named(std::string m) && {
    member = std::move(m);
    return std::move(*this);
  }
  Field&& about(std::string d) && {
    doc = std::move(d);
    return std::move(*this);
  }
  Field&& accepts(std::string v) && {
    values = std::move(v);
    return std::move(*this);
  }
  // The doc table's default when the struct's own is not what a reader needs to know.
  Field&& defaults_to(std::string text) && {
    default_text = std::move(text);
    return std::move(*this);
  }
  Field&& needed(std::string sentence) && {
    required = std::move(sentence);
    return std::move(*this);
  }
  // Required, the sentence said after the section's path ("camera 'a' source" + " (v4l2) needs
  // 'device'"): for sections that occur more than once (a camera's source).
  Field&& needed_after_path(std::string sentence) && {
    required = std::move(sentence);
    required_after_path = true;
    return std::move(*this);
  }
  // Written only when `when` holds (an empty optional text, a scene's own keys).
  Field&& written_if(std::function<bool(const S&)> when) && {
    auto write = emit;
    emit = [when, write](YAML::Emitter& out, const S& s) {
      if (when(s)) write(out, s);
    };
    return std::move(*this);
  }
};

// The fields of struct S, in the order they are written (keys, emitted YAML, doc table).
// read_order / compare_order: the keys in the order they are read (messages come in that order)
// and compared (RigDiff::changes and the restart sentence come in that order), where that is not
// the written order; empty: the written order.
template <typename S>
struct Table {
  std::string type;  // struct name, as the completeness test counts it ("SyncOptions")
  std::string restart_group;
  std::vector<Field<S>> fields;
  std::vector<std::string> read_order;
  std::vector<std::string> compare_order;

  std::vector<std::string> keys() const {
    std::vector<std::string> k;
    for (const auto& f : fields) {
      if (f.inline_keys) {
        for (auto& i : f.inline_keys()) k.push_back(std::move(i));
      } else if (!f.key.empty()) {
        k.push_back(f.key);
      }
    }
    return k;
  }
  std::vector<const Field<S>*> ordered(const std::vector<std::string>& order) const {
    std::vector<const Field<S>*> out;
    if (order.empty()) {
      for (const auto& f : fields) out.push_back(&f);
      return out;
    }
    for (const auto& name : order)
      for (const auto& f : fields)
        if (f.key == name || (f.key.empty() && f.member == name)) out.push_back(&f);
    return out;
  }

  // Required keys first, then every field present, in read order. `path`: "sync.".
  void read_fields(ReadContext& ctx, const YAML::Node& map, const std::string& path, S& s) const {
    for (const auto& f : fields)
      if (!f.required.empty() && !map[f.key])
        ctx.reader.error(map, f.required_after_path
                                  ? path.substr(0, path.size() - 1) + " " + f.required
                                  : f.required);
    for (const Field<S>* f : ordered(read_order))
      if (f->read) f->read(ctx, map, path, s);
  }
  // The whole section at `node` (a map): its keys checked, then its fields. `path`: "sync".
  bool read_map(ReadContext& ctx, const YAML::Node& node, const std::string& path, S& s) const {
    if (!ctx.reader.expect_map(node, path)) return false;
    ctx.reader.check_keys(node, keys(), path);
    read_fields(ctx, node, path + ".", s);
    return true;
  }
  void emit_fields(YAML::Emitter& out, const S& s) const {
    for (const auto& f : fields)
      if (f.emit) f.emit(out, s);
  }
  void compare(CompareSink& sink, const std::string& prefix, const S& a, const S& b) const {
    for (const Field<S>* f : ordered(compare_order)) {
      if (f->nested) {
        f->nested(sink, type, prefix, a, b);
      } else {
        sink.field(type, prefix, f->member, f->same(a, b), f->reload,
                   f->group.empty() ? restart_group : f->group);
      }
    }
  }
  void take_hot(S& to, const S& from) const {
    for (const auto& f : fields) {
      if (f.nested_take_hot) f.nested_take_hot(to, from);
      if (f.assign && f.reload == Reload::kHot) f.assign(to, from);
    }
  }
  void rows(std::vector<DocRow>& out, const std::string& path, const S& defaults) const {
    for (const auto& f : fields) {
      if (f.rows) {
        f.rows(out, f.key.empty() ? path : path + f.key + ".", defaults);
      } else if (!f.key.empty()) {
        const std::string def = !f.default_text.empty() ? f.default_text
                                : f.text                ? f.text(defaults)
                                                        : "";
        out.push_back({path + f.key, def, f.values, f.reload, f.doc});
      }
    }
  }
};

// The tables of the sections that are declared here; the rest of the `cameras` list (a camera's
// name and calibration) is read, written and compared by hand (load.cpp, emit.cpp, compare.cpp),
// and so are the rules that involve more than one source (a dds camera received twice) or the
// source's type (the trigger it allows).
// rig_table(): the `rig:` map (fields of RigConfig itself).
const Table<RigConfig>& rig_table();
// A source's fields of every type (SourceOptions less its per-type `device`); read once the
// source's type is known (pixel_format's choices and default depend on it).
const Table<SourceConfig>& source_table();
// The fields of each source type (SourceOptions::device's alternatives), in the source's map.
const Table<capture::V4l2Options>& v4l2_table();
const Table<capture::GigeOptions>& gige_table();
const Table<capture::ReplayOptions>& replay_table();
const Table<capture::SyntheticOptions>& synthetic_table();
const Table<capture::DdsOptions>& dds_table();
const Table<SyncConfig>& sync_table();
const Table<InferenceConfig>& inference_table();
const Table<TrackingConfig>& tracking_table();
const Table<TransportConfig>& transport_table();
const Table<ServiceConfig>& service_table();

// The doc table of every declared section (docs/configuration.md, "Options").
std::vector<DocRow> doc_rows();

// How numbers are written: the shortest text that reads back as the same value.
YAML::Node emit_number(double v);
YAML::Node emit_float(float v);

// Restart groups (the daemon's reload line names them).
inline constexpr const char* kCamerasGroup = "cameras/calibration";
inline constexpr const char* kRigNameGroup = "rig name";

}  // namespace mvpd::config::schema
