#include "schema.hpp"

#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <regex>

#include <arpa/inet.h>

#include "mvpd/calibration/board.hpp"

namespace mvpd::config::schema {

// The inference files' bounds are inference's (kModelConfigInput, kCheckpointInput:
// mvpd/inference/options/options.hpp), so that config refuses what the model readers would.
using inference::kCheckpointInput;
using inference::kModelConfigInput;
// A Cyclone DDS XML file: checked only, Cyclone reads it (~2 KiB).
inline constexpr InputLimits kDdsConfigInput{"Cyclone DDS XML file", std::uint64_t{16} << 20};

YAML::Node emit_number(double v) {
  return YAML::Node(format_double(v));
}

// The shortest text that reads back as the same float (0.1, not 0.10000000149011612).
YAML::Node emit_float(float v) {
  char buf[32];
  for (int precision = 1; precision <= 9; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, static_cast<double>(v));
    if (std::strtof(buf, nullptr) == v) break;
  }
  return YAML::Node(std::string(buf));
}

namespace {

template <typename T>
void kv(YAML::Emitter& out, const std::string& key, const T& value) {
  out << YAML::Key << key << YAML::Value << value;
}

// Records where a field was read, for the tracker's problems (ReadContext::placed).
void place(ReadContext& ctx, const YAML::Node& map, const std::string& key) {
  if (ctx.placed != nullptr) ctx.placed->emplace(ctx.place_prefix + key, map[key]);
}

std::string range(double lo, double hi) {
  return format_double(lo) + " .. " + format_double(hi);
}

// The parts every scalar field shares: key, member name, comparison and copy of one member.
template <typename S, typename T>
Field<S> scalar(const std::string& key, T S::*m) {
  Field<S> f;
  f.key = key;
  f.member = key;
  f.same = [m](const S& a, const S& b) { return a.*m == b.*m; };
  f.assign = [m](S& to, const S& from) { to.*m = from.*m; };
  return f;
}

template <typename S>
Field<S> number(const std::string& key, double S::*m, double lo, double hi) {
  Field<S> f = scalar(key, m);
  f.values = range(lo, hi);
  f.read = [key, m, lo, hi](ReadContext& ctx, const YAML::Node& map, const std::string& path,
                            S& s) {
    if (!map[key]) return;
    place(ctx, map, key);
    if (auto v = ctx.reader.number(map[key], path + key, lo, hi)) s.*m = *v;
  };
  f.emit = [key, m](YAML::Emitter& out, const S& s) { kv(out, key, emit_number(s.*m)); };
  f.text = [m](const S& s) { return format_double(s.*m); };
  return f;
}

template <typename S>
Field<S> number32(const std::string& key, float S::*m, double lo, double hi) {
  Field<S> f = scalar(key, m);
  f.values = range(lo, hi);
  f.read = [key, m, lo, hi](ReadContext& ctx, const YAML::Node& map, const std::string& path,
                            S& s) {
    if (!map[key]) return;
    place(ctx, map, key);
    if (auto v = ctx.reader.number(map[key], path + key, lo, hi)) s.*m = static_cast<float>(*v);
  };
  f.emit = [key, m](YAML::Emitter& out, const S& s) { kv(out, key, emit_float(s.*m)); };
  f.text = [m](const S& s) { return emit_float(s.*m).Scalar(); };
  return f;
}

template <typename S>
Field<S> integer(const std::string& key, int S::*m, long long lo, long long hi) {
  Field<S> f = scalar(key, m);
  f.values = std::to_string(lo) + " .. " + std::to_string(hi);
  f.read = [key, m, lo, hi](ReadContext& ctx, const YAML::Node& map, const std::string& path,
                            S& s) {
    if (!map[key]) return;
    place(ctx, map, key);
    if (auto v = ctx.reader.integer(map[key], path + key, lo, hi)) s.*m = static_cast<int>(*v);
  };
  f.emit = [key, m](YAML::Emitter& out, const S& s) { kv(out, key, s.*m); };
  f.text = [m](const S& s) { return std::to_string(s.*m); };
  return f;
}

template <typename S>
Field<S> flag(const std::string& key, bool S::*m) {
  Field<S> f = scalar(key, m);
  f.values = "true, false";
  f.read = [key, m](ReadContext& ctx, const YAML::Node& map, const std::string& path, S& s) {
    if (!map[key]) return;
    place(ctx, map, key);
    if (auto v = ctx.reader.boolean(map[key], path + key)) s.*m = *v;
  };
  f.emit = [key, m](YAML::Emitter& out, const S& s) { kv(out, key, s.*m); };
  f.text = [m](const S& s) { return std::string(s.*m ? "true" : "false"); };
  return f;
}

// A check of a text value after it was read: records its problems; false: the value is not kept.
template <typename S>
using TextCheck = std::function<bool(ReadContext&, const YAML::Node& node, const std::string& what,
                                     const std::string& value, const S& s)>;

template <typename S>
Field<S> text(const std::string& key, std::string S::*m, TextCheck<S> check = nullptr) {
  Field<S> f = scalar(key, m);
  f.values = check ? "" : "text";
  f.read = [key, m, check](ReadContext& ctx, const YAML::Node& map, const std::string& path, S& s) {
    if (!map[key]) return;
    place(ctx, map, key);
    if (auto v = ctx.reader.string(map[key], path + key))
      if (!check || check(ctx, map[key], path + key, *v, s)) s.*m = *v;
  };
  f.emit = [key, m](YAML::Emitter& out, const S& s) { kv(out, key, s.*m); };
  f.text = [m](const S& s) { return s.*m; };
  return f;
}

std::string joined(const std::vector<std::string>& words) {
  std::string s;
  for (const auto& w : words) s += (s.empty() ? "" : ", ") + w;
  return s;
}

// A text member that holds one of `words`.
template <typename S>
Field<S> word(const std::string& key, std::string S::*m, std::vector<std::string> words,
              TextCheck<S> check = nullptr) {
  Field<S> f = scalar(key, m);
  f.values = joined(words);
  f.read = [key, m, words, check](ReadContext& ctx, const YAML::Node& map, const std::string& path,
                                  S& s) {
    if (!map[key]) return;
    place(ctx, map, key);
    if (auto v = ctx.reader.choice(map[key], path + key, words)) {
      s.*m = *v;
      if (check) check(ctx, map[key], path + key, *v, s);
    }
  };
  f.emit = [key, m](YAML::Emitter& out, const S& s) { kv(out, key, s.*m); };
  f.text = [m](const S& s) { return s.*m; };
  return f;
}

// An enum member spelled by one of `names` in the file.
template <typename S, typename E>
Field<S> choice(const std::string& key, E S::*m, std::vector<std::pair<std::string, E>> names) {
  Field<S> f = scalar(key, m);
  std::vector<std::string> words;
  for (const auto& [name, value] : names) words.push_back(name);
  f.values = joined(words);
  auto name_of = [names](E value) {
    for (const auto& [name, v] : names)
      if (v == value) return name;
    return names.back().first;
  };
  f.read = [key, m, names, words](ReadContext& ctx, const YAML::Node& map, const std::string& path,
                                  S& s) {
    if (!map[key]) return;
    place(ctx, map, key);
    if (auto v = ctx.reader.choice(map[key], path + key, words))
      for (const auto& [name, value] : names)
        if (name == *v) s.*m = value;
  };
  f.emit = [key, m, name_of](YAML::Emitter& out, const S& s) { kv(out, key, name_of(s.*m)); };
  f.text = [m, name_of](const S& s) { return name_of(s.*m); };
  return f;
}

// A member the file does not spell (derived, or where a section is present): compared only.
template <typename S, typename T>
Field<S> derived(const std::string& member, T S::*m) {
  Field<S> f = scalar(std::string(), m);
  f.member = member;
  return f;
}

// A struct member written as a map of its own under `key` (block or flow style).
template <typename S, typename Sub>
Field<S> sub(const std::string& key, Sub S::*m, const Table<Sub>& table, bool flow = false) {
  Field<S> f;
  f.key = key;
  f.member = key;
  const Table<Sub>* t = &table;
  f.read = [key, m, t](ReadContext& ctx, const YAML::Node& map, const std::string& path, S& s) {
    if (!map[key]) return;
    const std::string prefix = ctx.place_prefix;
    ctx.place_prefix += key + ".";
    t->read_map(ctx, map[key], path + key, s.*m);
    ctx.place_prefix = prefix;
  };
  f.emit = [key, m, t, flow](YAML::Emitter& out, const S& s) {
    out << YAML::Key << key << YAML::Value;
    if (flow) out << YAML::Flow;
    out << YAML::BeginMap;
    t->emit_fields(out, s.*m);
    out << YAML::EndMap;
  };
  f.nested = [m, t, key](CompareSink& sink, const std::string& type, const std::string& prefix,
                         const S& a, const S& b) {
    sink.seen_only(type, key);
    t->compare(sink, prefix + key + ".", a.*m, b.*m);
  };
  f.nested_take_hot = [m, t](S& to, const S& from) { t->take_hot(to.*m, from.*m); };
  f.rows = [m, t](std::vector<DocRow>& out, const std::string& path, const S& defaults) {
    t->rows(out, path, defaults.*m);
  };
  return f;
}

// A struct member whose keys sit in the section's own map (tracking's options); compared under
// the section's prefix.
template <typename S, typename Sub>
Field<S> inlined(const std::string& member, Sub S::*m, const Table<Sub>& table) {
  Field<S> f;
  f.member = member;
  const Table<Sub>* t = &table;
  f.read = [m, t](ReadContext& ctx, const YAML::Node& map, const std::string& path, S& s) {
    t->read_fields(ctx, map, path, s.*m);
  };
  f.emit = [m, t](YAML::Emitter& out, const S& s) { t->emit_fields(out, s.*m); };
  f.nested = [m, t, member](CompareSink& sink, const std::string& type, const std::string& prefix,
                            const S& a, const S& b) {
    sink.seen_only(type, member);
    t->compare(sink, prefix, a.*m, b.*m);
  };
  f.nested_take_hot = [m, t](S& to, const S& from) { t->take_hot(to.*m, from.*m); };
  f.rows = [m, t](std::vector<DocRow>& out, const std::string& path, const S& defaults) {
    t->rows(out, path, defaults.*m);
  };
  f.inline_keys = [t] { return t->keys(); };
  return f;
}

// Fields of S itself written as a map under `key` (transport.topics, service.http); `table`
// holds them and is owned by the field.
template <typename S>
Field<S> group_of(const std::string& key, Table<S> table) {
  Field<S> f;
  f.key = key;
  auto t = std::make_shared<const Table<S>>(std::move(table));
  f.read = [key, t](ReadContext& ctx, const YAML::Node& map, const std::string& path, S& s) {
    if (map[key]) t->read_map(ctx, map[key], path + key, s);
  };
  f.emit = [key, t](YAML::Emitter& out, const S& s) {
    out << YAML::Key << key << YAML::Value << YAML::BeginMap;
    t->emit_fields(out, s);
    out << YAML::EndMap;
  };
  f.nested = [t](CompareSink& sink, const std::string& type, const std::string& prefix, const S& a,
                 const S& b) {
    (void)type;  // the table carries the same type name
    t->compare(sink, prefix, a, b);
  };
  f.nested_take_hot = [t](S& to, const S& from) { t->take_hot(to, from); };
  f.rows = [t](std::vector<DocRow>& out, const std::string& path, const S& defaults) {
    t->rows(out, path, defaults);
  };
  return f;
}

constexpr const char* kSyncGroup = "sync";
constexpr const char* kInferenceGroup = "inference model/device";
constexpr const char* kTrackingGroup = "tracking (the tracker is built at start)";
constexpr const char* kTransportGroup = "transport (DDS QoS is fixed when a writer is created)";
constexpr const char* kPreviewGroup = "service.preview (the preview encoder is built at start)";
constexpr const char* kRoleGroup = "service.role/frames (the node's parts are built at start)";
constexpr const char* kHttpGroup = "service.http (the endpoints are bound at start)";

// "HOST:PORT" with an IPv4 literal and a port 0-65535 (what the HTTP server binds; the http module
// checks the same when it starts), or "".
bool valid_listen_address(const std::string& s) {
  if (s.empty()) return true;
  const std::size_t colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= s.size() || s.size() - colon > 6)
    return false;
  for (std::size_t i = colon + 1; i < s.size(); ++i)
    if (s[i] < '0' || s[i] > '9') return false;
  if (std::stoi(s.substr(colon + 1)) > 65535) return false;
  in_addr addr{};
  return ::inet_pton(AF_INET, s.substr(0, colon).c_str(), &addr) == 1;
}

// `bones: skeleton` (the published 15-joint skeleton) or a list of [a, b] joint pairs; absent:
// the skeleton's bones for the 15-joint skeleton, none for another (it has no default).
Field<tracking::TrackerOptions> bones_field() {
  using O = tracking::TrackerOptions;
  Field<O> f = scalar("bones", &O::bones);
  f.values = "skeleton, [[a, b], ...]";
  f.read = [](ReadContext& ctx, const YAML::Node& map, const std::string& path, O& o) {
    const YAML::Node b = map["bones"];
    if (!b) {
      if (o.num_joints != O{}.num_joints) o.bones.clear();
      return;
    }
    place(ctx, map, "bones");
    if (b.IsScalar()) {
      if (ctx.reader.choice(b, path + "bones (or a list of [a, b] joint pairs)", {"skeleton"}))
        o.bones = tracking::panoptic15_bones();
      return;
    }
    if (!ctx.reader.expect_sequence(b, path + "bones (skeleton or a list of [a, b] joint pairs)"))
      return;
    o.bones.clear();
    for (std::size_t i = 0; i < b.size(); ++i) {
      const YAML::Node pair = b[i];
      const std::string what = path + "bones[" + std::to_string(i) + "]";
      if (!pair.IsSequence() || pair.size() != 2) {
        ctx.reader.error(pair, what + " must be a pair [a, b] of joint indices");
        continue;
      }
      auto first = ctx.reader.integer(pair[0], what + "[0]", INT_MIN, INT_MAX);
      auto second = ctx.reader.integer(pair[1], what + "[1]", INT_MIN, INT_MAX);
      if (!first || !second) continue;
      // Keyed by its index in o.bones, which option_problems() names.
      if (ctx.placed != nullptr)
        ctx.placed->emplace("bones[" + std::to_string(o.bones.size()) + "]", pair);
      o.bones.emplace_back(static_cast<int>(*first), static_cast<int>(*second));
    }
  };
  // The skeleton's bones by name, as a user writes them; any other list as pairs.
  f.emit = [](YAML::Emitter& out, const O& o) {
    if (o.bones == tracking::panoptic15_bones()) {
      kv(out, "bones", "skeleton");
      return;
    }
    out << YAML::Key << "bones" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const auto& [a, b] : o.bones)
      out << YAML::Flow << YAML::BeginSeq << a << b << YAML::EndSeq;
    out << YAML::EndSeq;
  };
  f.text = [](const O& o) {
    return std::string(o.bones == tracking::panoptic15_bones() ? "skeleton" : "[]");
  };
  return f;
}

// A file the loader checks exists (and is usable as `kind`), stored as its absolute path.
template <typename S>
Field<S> existing(const std::string& key, std::string S::*m, InputLimits kind,
                  bool model_config = false) {
  Field<S> f = scalar(key, m);
  f.values = "an existing file";
  f.read = [key, m, kind, model_config](ReadContext& ctx, const YAML::Node& map,
                                        const std::string& path, S& s) {
    if (!map[key]) return;
    if (auto p = ctx.existing_file(map[key], path + key, kind)) {
      s.*m = *p;
      if (model_config && ctx.model_config_read) ctx.model_config_read(map[key], *p);
    }
  };
  f.emit = [key, m](YAML::Emitter& out, const S& s) { kv(out, key, s.*m); };
  f.text = [m](const S& s) { return s.*m; };
  return f;
}

// transport.cyclonedds_xml: inline XML (it holds a '<') or a file ("file://PATH" or PATH),
// written back as file://ABSOLUTE-PATH; not written when empty.
Field<TransportConfig> cyclonedds_xml_field() {
  using T = TransportConfig;
  Field<T> f = scalar<T, std::string>("cyclonedds_xml", &T::cyclonedds_xml);
  f.values = "XML or a file";
  f.read = [](ReadContext& ctx, const YAML::Node& map, const std::string& path, T& s) {
    const YAML::Node node = map["cyclonedds_xml"];
    if (!node) return;
    const std::string what = path + "cyclonedds_xml";
    auto v = ctx.reader.string(node, what);
    if (!v) return;
    if (v->find('<') != std::string::npos) {
      s.cyclonedds_xml = *v;
      return;
    }
    std::string p = v->rfind("file://", 0) == 0 ? v->substr(7) : *v;
    p = ctx.resolve_path(p);
    // Cyclone DDS reads the file itself: check here that it is a regular file of sane size, so
    // a FIFO or device never reaches it.
    Status usable = check_input_file(p, kDdsConfigInput);
    if (!usable.ok() && usable.error().code == ErrorCode::kNotFound) {
      ctx.reader.error(node,
                       what + ": file '" + p + "' does not exist (inline XML must start with '<')");
    } else if (!usable.ok()) {
      ctx.reader.error(node, what + ": " + usable.error().message);
    }
    s.cyclonedds_xml = "file://" + p;
  };
  f.emit = [](YAML::Emitter& out, const T& s) {
    if (!s.cyclonedds_xml.empty()) kv(out, "cyclonedds_xml", s.cyclonedds_xml);
  };
  f.text = [](const T& s) { return s.cyclonedds_xml; };
  return f;
}

constexpr const char* kTopicRule = "a letter or '_', then letters, digits, '_', '/'";

bool topic_name(ReadContext& ctx, const YAML::Node& node, const std::string& what,
                const std::string& v, const TransportConfig&) {
  static const std::regex kTopic("[A-Za-z_][A-Za-z0-9_/]{0,200}");
  if (std::regex_match(v, kTopic)) return true;
  ctx.reader.error(node, what + " '" + v +
                             "' must start with a letter or '_' and hold only letters, "
                             "digits, '_' and '/'");
  return false;
}

}  // namespace

const Table<RigConfig>& rig_table() {
  using R = RigConfig;
  // Lengths are held in mm whatever the file used, so the resolved file says mm.
  Field<R> units = word<R>("units", &R::units, {"mm", "m"});
  units.emit = [](YAML::Emitter& out, const R&) { kv(out, "units", "mm"); };
  static const Table<R> table{
      "RigConfig",
      kRigNameGroup,
      {
          text<R>("name", &R::name,
                  [](ReadContext& ctx, const YAML::Node& node, const std::string& what,
                     const std::string& v, const R&) {
                    if (v.empty()) ctx.reader.error(node, what + " must not be empty");
                    if (v.size() > kMaxRigNameBytes)
                      ctx.reader.error(node, what + " is " + std::to_string(v.size()) +
                                                 " bytes long, more than the " +
                                                 std::to_string(kMaxRigNameBytes) +
                                                 " that fit a DDS writer's user data");
                    return true;
                  })
              .named("rig.name")
              .accepts("non-empty text")
              .about("the rig's name on DDS; absent: the file name without extension"),
          // Units only say how the file spells lengths: RigConfig holds mm, so the lengths
          // themselves are compared where they are used.
          std::move(units).named("rig.units").ignored().about("unit of the translations `t`"),
          // MvP regresses joints in a z-up world: a y-down (Panoptic) calibration must be
          // converted on import (`mvpctl calib import --panoptic` does), not declared here.
          word<R>("axes", &R::axes, {"z-up"})
              .named("rig.axes")
              .ignored()
              .about("the world frame (MvP's convention)"),
      },
      {},
      {}};
  return table;
}

namespace {

// A number or `auto` (unset: the device decides).
template <typename S>
Field<S> auto_or_number(const std::string& key, std::optional<double> S::*m, double lo, double hi) {
  Field<S> f = scalar(key, m);
  f.values = "auto, " + range(lo, hi);
  f.read = [key, m, lo, hi](ReadContext& ctx, const YAML::Node& map, const std::string& path,
                            S& s) {
    if (!map[key]) return;
    if (map[key].IsScalar() && map[key].Scalar() == "auto") {
      (s.*m).reset();
    } else if (auto v = ctx.reader.number(map[key], path + key + " (a number or 'auto')", lo, hi)) {
      s.*m = *v;
    }
  };
  f.emit = [key, m](YAML::Emitter& out, const S& s) {
    if (s.*m)
      kv(out, key, emit_number(*(s.*m)));
    else
      kv(out, key, "auto");
  };
  f.text = [m](const S& s) { return s.*m ? format_double(*(s.*m)) : std::string("auto"); };
  return f;
}

// The pixel formats of each source type, the first the default.
const std::vector<std::string>& pixel_formats(SourceType type) {
  static const std::map<std::string, std::vector<std::string>> kFormats = {
      {"v4l2", {"yuyv", "mjpeg", "grey", "rgb24", "nv12"}},
      {"gige", {"mono8", "bayer_rg8", "bayer_gr8", "bayer_bg8", "rgb8"}},
      {"replay", {"rgb24"}},
      {"synthetic", {"rgb24"}},
      {"dds", {"rgb24"}},
  };
  return kFormats.at(to_string(type));
}

Field<SourceConfig> pixel_format_field() {
  using S = SourceConfig;
  Field<S> f = scalar("pixel_format", &S::pixel_format);
  f.values =
      "v4l2: yuyv, mjpeg, grey, rgb24, nv12; gige: mono8, bayer_rg8, bayer_gr8, "
      "bayer_bg8, rgb8; replay, synthetic, dds: rgb24";
  f.default_text = "the type's first";
  f.read = [](ReadContext& ctx, const YAML::Node& map, const std::string& path, S& s) {
    const auto& formats = pixel_formats(s.type());
    s.pixel_format = formats.front();
    if (map["pixel_format"])
      if (auto v = ctx.reader.choice(map["pixel_format"], path + "pixel_format", formats))
        s.pixel_format = *v;
  };
  f.emit = [](YAML::Emitter& out, const S& s) { kv(out, "pixel_format", s.pixel_format); };
  f.text = [](const S& s) { return s.pixel_format; };
  return f;
}

}  // namespace

const Table<SourceConfig>& source_table() {
  using S = SourceConfig;
  // Every source setting is applied when the device is opened.
  static const Table<S> table{
      "SourceOptions",
      kCamerasGroup,
      {
          std::move(integer("width", &S::width, 1, 16384).defaults_to("the calibration's"))
              .about("image width; must equal the calibration's"),
          std::move(integer("height", &S::height, 1, 16384).defaults_to("the calibration's"))
              .about("image height; must equal the calibration's"),
          number("fps", &S::fps, 0.1, 1000).about("frames per second"),
          pixel_format_field().about("the pixels the device delivers"),
          auto_or_number("exposure_us", &S::exposure_us, 1, 1e7).about("exposure time"),
          auto_or_number("gain_db", &S::gain_db, -20, 60).about("analog gain"),
          choice("trigger", &S::trigger,
                 {{"free-run", TriggerMode::kFreeRun},
                  {"software", TriggerMode::kSoftware},
                  {"hardware", TriggerMode::kHardware}})
              .about("software: every software-triggered camera fired together (not v4l2, dds)"),
          text("trigger_line", &S::trigger_line).about("hardware trigger input"),
          integer("buffers", &S::buffers, 2, 64).about("driver buffers"),
      },
      {},
      {}};
  return table;
}

namespace {

// A text written only when set (a gige camera's address, serial or name: one of them is).
template <typename S>
Field<S> optional_text(const std::string& key, std::string S::*m, TextCheck<S> check = nullptr) {
  return text<S>(key, m, std::move(check)).written_if([m](const S& s) { return !(s.*m).empty(); });
}

// A name another mvpd gave (a capture node's rig or camera): not empty, and short enough for a
// DDS writer's user data.
bool node_name(ReadContext& ctx, const YAML::Node& node, const std::string& what,
               const std::string& v) {
  if (v.empty()) {
    ctx.reader.error(node, what + " is empty");
    return false;
  }
  if (v.size() > kMaxRigNameBytes) {
    ctx.reader.error(node, what + " is " + std::to_string(v.size()) +
                               " bytes long, more than the " + std::to_string(kMaxRigNameBytes) +
                               " a name may have");
    return false;
  }
  return true;
}

bool is_charuco(const capture::SyntheticOptions& y) {
  return y.scene == capture::SyntheticSceneKind::kCharuco;
}

}  // namespace

const Table<capture::V4l2Options>& v4l2_table() {
  using V = capture::V4l2Options;
  static const Table<V> table{"V4l2Options",
                              kCamerasGroup,
                              {
                                  text<V>("device", &V::device)
                                      .needed_after_path("(v4l2) needs 'device', e.g. /dev/video0")
                                      .about("v4l2: the device node"),
                              },
                              {},
                              {}};
  return table;
}

const Table<capture::GigeOptions>& gige_table() {
  using G = capture::GigeOptions;
  // Read last of the three ways to name the camera, camera_name also checks them together: exactly
  // one is given, and an address is an IPv4 address (in that order, before the stream settings).
  Field<G> camera_name = optional_text<G>("camera_name", &G::camera_name);
  auto read_name = camera_name.read;
  camera_name.read = [read_name](ReadContext& ctx, const YAML::Node& map, const std::string& path,
                                 G& g) {
    read_name(ctx, map, path, g);
    const int given = !g.address.empty() + !g.serial.empty() + !g.camera_name.empty();
    if (given != 1)
      ctx.reader.error(map, path.substr(0, path.size() - 1) +
                                " (gige) needs exactly one of 'address', 'serial' or "
                                "'camera_name'");
    static const std::regex kIpv4(
        "((25[0-5]|2[0-4][0-9]|1?[0-9]?[0-9])\\.){3}(25[0-5]|2[0-4][0-9]|1?[0-9]?[0-9])");
    if (!g.address.empty() && !std::regex_match(g.address, kIpv4))
      ctx.reader.error(map["address"], path + "address '" + g.address + "' is not an IPv4 address");
  };
  static const Table<G> table{
      "GigeOptions",
      kCamerasGroup,
      {
          optional_text<G>("address", &G::address)
              .accepts("an IPv4 address")
              .about("gige: the camera's address, opened without discovery (one of address, "
                     "serial, camera_name)"),
          optional_text<G>("serial", &G::serial).about("gige: the camera's serial number"),
          std::move(camera_name).about("gige: the Aravis device id (Vendor-Model-Serial)"),
          std::move(
              integer<G>("packet_size", &G::packet_size, 0, 16384).defaults_to("0 (negotiate)"))
              .about("gige: stream packet size in bytes"),
          flag<G>("packet_resend", &G::packet_resend)
              .about("gige: ask for resends of lost packets"),
          integer<G>("offset_x", &G::offset_x, 0, 16384).about("gige: ROI offset"),
          integer<G>("offset_y", &G::offset_y, 0, 16384).about("gige: ROI offset"),
      },
      {},
      {}};
  return table;
}

const Table<capture::ReplayOptions>& replay_table() {
  using P = capture::ReplayOptions;
  Field<P> path = scalar<P, std::string>("path", &P::path);
  path.values = "an existing directory";
  path.read = [](ReadContext& ctx, const YAML::Node& map, const std::string& where, P& s) {
    if (!map["path"]) return;
    if (auto v = ctx.reader.string(map["path"], where + "path")) {
      s.path = ctx.resolve_path(*v);
      std::error_code ec;
      if (!std::filesystem::is_directory(s.path, ec))
        ctx.reader.error(map["path"],
                         where + "path: recording directory '" + s.path + "' does not exist");
    }
  };
  path.emit = [](YAML::Emitter& out, const P& s) { kv(out, "path", s.path); };
  path.text = [](const P& s) { return s.path; };
  static const Table<P> table{
      "ReplayOptions",
      kCamerasGroup,
      {
          std::move(path)
              .needed_after_path("(replay) needs 'path', the recording directory")
              .about("replay: the recording directory"),
          std::move(text<P>("camera", &P::camera).defaults_to("the camera's name"))
              .about("replay: the camera's name in the recording"),
          flag<P>("loop", &P::loop).about("replay: start again at the end"),
          flag<P>("realtime", &P::realtime)
              .about("replay: pace by the recorded timestamps (false: as fast as consumed)"),
      },
      {},
      {}};
  return table;
}

const Table<capture::SyntheticOptions>& synthetic_table() {
  using Y = capture::SyntheticOptions;
  Field<Y> seed = scalar<Y, std::uint64_t>("seed", &Y::seed);
  seed.values = "0 .. " + std::to_string(1LL << 62);
  seed.read = [](ReadContext& ctx, const YAML::Node& map, const std::string& where, Y& s) {
    if (!map["seed"]) return;
    if (auto v = ctx.reader.integer(map["seed"], where + "seed", 0, (1LL << 62)))
      s.seed = static_cast<std::uint64_t>(*v);
  };
  seed.emit = [](YAML::Emitter& out, const Y& s) { kv(out, "seed", s.seed); };
  seed.text = [](const Y& s) { return std::to_string(s.seed); };
  // board and floor_frames belong to scene charuco (read after scene: the table's order).
  Field<Y> board = scalar<Y, std::string>("board", &Y::board);
  board.values = "a board file (`mvpctl calib board`)";
  board.read = [](ReadContext& ctx, const YAML::Node& map, const std::string& where, Y& s) {
    if (!is_charuco(s)) {
      if (map["board"]) ctx.reader.error(map["board"], where + "board needs scene: charuco");
      return;
    }
    if (!map["board"]) {
      ctx.reader.error(map, where.substr(0, where.size() - 1) +
                                " (scene charuco) needs 'board', a board file from "
                                "`mvpctl calib board`");
      return;
    }
    auto p = ctx.reader.string(map["board"], where + "board");
    if (!p) return;
    s.board = ctx.resolve_path(*p);
    // Read and checked here, so that a bad board is reported at its place in the rig, not when
    // the camera opens.
    auto loaded = calib::load_board(s.board);
    if (!loaded.ok()) ctx.reader.error(map["board"], where + "board: " + loaded.error().message);
  };
  board.emit = [](YAML::Emitter& out, const Y& s) { kv(out, "board", s.board); };
  board.text = [](const Y& s) { return s.board; };
  Field<Y> floor = integer<Y>("floor_frames", &Y::floor_frames, 0, 1000000);
  auto read_floor = floor.read;
  floor.read = [read_floor](ReadContext& ctx, const YAML::Node& map, const std::string& where,
                            Y& s) {
    if (!is_charuco(s)) {
      if (map["floor_frames"])
        ctx.reader.error(map["floor_frames"], where + "floor_frames needs scene: charuco");
      return;
    }
    read_floor(ctx, map, where, s);
  };
  static const Table<Y> table{
      "SyntheticOptions",
      kCamerasGroup,
      {
          integer<Y>("persons", &Y::persons, 0, 100).about("synthetic: people in the scene"),
          std::move(seed).about("synthetic: the scene's random seed"),
          choice<Y>("scene", &Y::scene,
                    {{"people", capture::SyntheticSceneKind::kPeople},
                     {"actors", capture::SyntheticSceneKind::kActors},
                     {"charuco", capture::SyntheticSceneKind::kCharuco}})
              .written_if(
                  [](const Y& y) { return y.scene != capture::SyntheticSceneKind::kPeople; })
              .about("synthetic: walkers, actors (side-coloured, acting) or a ChArUco board"),
          std::move(board).written_if(is_charuco).about("synthetic, scene charuco: the board file"),
          std::move(floor)
              .written_if([](const Y& y) { return is_charuco(y) && y.floor_frames > 0; })
              .about("synthetic, scene charuco: first frames with the board on the floor"),
      },
      {},
      {}};
  return table;
}

const Table<capture::DdsOptions>& dds_table() {
  using D = capture::DdsOptions;
  auto name = [](ReadContext& ctx, const YAML::Node& node, const std::string& what,
                 const std::string& v, const D&) { return node_name(ctx, node, what, v); };
  static const Table<D> table{
      "DdsOptions",
      kCamerasGroup,
      {
          text<D>("rig", &D::rig, name)
              .needed_after_path("(dds) needs 'rig': the capture node's rig name")
              .accepts("non-empty text")
              .about("dds: the capture node's rig name"),
          text<D>("camera", &D::camera, name)
              .needed_after_path("(dds) needs 'camera': the capture node's camera name")
              .accepts("non-empty text")
              .about("dds: the camera's name in the capture node's rig"),
      },
      {},
      {}};
  return table;
}

const Table<SyncConfig>& sync_table() {
  using S = SyncConfig;
  static const Table<S> table{
      "SyncOptions",
      kSyncGroup,
      {
          number("tolerance_ms", &S::tolerance_ms, 0, 10000)
              .about("max spread of timestamps within one frame set"),
          choice("match", &S::match,
                 {{"timestamp", SyncMatch::kTimestamp}, {"trigger", SyncMatch::kTrigger}})
              .about("match by timestamp, or by trigger index"),
          flag("use_device_timestamps", &S::use_device_timestamps)
              .about("false: host receive time (CLOCK_MONOTONIC)"),
          choice("incomplete", &S::incomplete,
                 {{"drop", IncompletePolicy::kDrop}, {"partial", IncompletePolicy::kPartial}})
              .about("drop a set that lacks a view, or send it without the view"),
          integer("ring_size", &S::ring_size, 1, 1024)
              .about("lossless only: frame sets queued between capture and its consumer"),
          choice("ring_policy", &S::ring_policy,
                 {{"latest", RingPolicy::kKeepNewest}, {"lossless", RingPolicy::kBlockProducer}})
              .about("latest: one-slot mailbox, the newest set wins; lossless: producers wait"),
          number("max_wait_ms", &S::max_wait_ms, 0, 60000)
              .about("how long a set waits for its last view"),
      },
      {"tolerance_ms", "max_wait_ms", "match", "use_device_timestamps", "incomplete", "ring_size",
       "ring_policy"},
      {}};
  return table;
}

const Table<inference::HeatmapRefinement>& heatmap_refinement_table() {
  using H = inference::HeatmapRefinement;
  static const Table<H> table{
      "HeatmapRefinement",
      kInferenceGroup,
      {
          flag("enabled", &H::enabled)
              .about("move joints onto the point the views' heatmaps agree on"),
          integer("search_px", &H::search_px, 0, 64)
              .about("heatmap pixels searched each way around a projected joint"),
          number("inlier_px", &H::inlier_px, 0.01, 64)
              .about("heatmap pixels within which a view agrees with the point"),
          integer("min_views", &H::min_views, 2, 16).about("agreeing views needed to move a joint"),
          number32("min_peak", &H::min_peak, 0, 1e6)
              .about("heatmap height below which a view does not see the joint"),
          number("max_shift_mm", &H::max_shift_mm, 0, 1e6)
              .about("a point farther from the network's joint is not taken"),
          integer("retry_search_px", &H::retry_search_px, 0, 64)
              .about("a joint that did not move: tried again this wide (0 = not)"),
          number("retry_max_shift_mm", &H::retry_max_shift_mm, 0, 1e6)
              .about("the second try's farthest move"),
      },
      {},
      {}};
  return table;
}

const Table<inference::DuplicateSuppression>& duplicate_suppression_table() {
  using D = inference::DuplicateSuppression;
  static const Table<D> table{
      "DuplicateSuppression",
      kInferenceGroup,
      {
          flag("enabled", &D::enabled).about("drop persons a higher-scored person already covers"),
          number("joint_mm", &D::joint_mm, 0, 1e6).about("joints this close are the same joint"),
          number("joint_fraction", &D::joint_fraction, 0.01, 1)
              .about("share of the same joints that makes a duplicate"),
      },
      {},
      {}};
  return table;
}

const Table<InferenceConfig>& inference_table() {
  using I = InferenceConfig;
  static const Table<I> table{
      "InferenceConfig",
      kInferenceGroup,
      {
          derived("enabled", &I::enabled),
          existing("model_config", &I::model_config, kModelConfigInput, true)
              .needed("inference needs 'model_config'")
              .about("official MvP config YAML"),
          existing("checkpoint", &I::checkpoint, kCheckpointInput)
              .needed("inference needs 'checkpoint'")
              .about("official state dict"),
          text<I>("device", &I::device,
                  [](ReadContext& ctx, const YAML::Node& node, const std::string& what,
                     const std::string& v, const I&) {
                    static const std::regex kDevice("cpu|cuda(:[0-9]{1,2})?");
                    if (!std::regex_match(v, kDevice))
                      ctx.reader.error(node,
                                       what + " must be cpu, cuda or cuda:N, not '" + v + "'");
                    return true;
                  })
              .accepts("cpu, cuda, cuda:N")
              .about("where the model runs"),
          word<I>("precision", &I::precision, {"fp32", "fp16", "bf16"},
                  [](ReadContext& ctx, const YAML::Node& node, const std::string& what,
                     const std::string& v, const I& s) {
                    if (v == "fp16" && s.device == "cpu")
                      ctx.reader.error(node, what + " fp16 needs a cuda device");
                    return true;
                  })
              .about("fp16: cuda only; bf16: the backbone in bfloat16 (cuda, or AVX512_BF16)"),
          // The worker reads the threshold per frame set.
          number("score_threshold", &I::score_threshold, 0, 1).hot().about("person score cut"),
          integer("threads", &I::threads, 0, 256).about("CPU intra-op threads, 0 = all cores"),
          sub("heatmap_refinement", &I::refine, heatmap_refinement_table()),
          sub("duplicates", &I::duplicates, duplicate_suppression_table()),
          // Derived from model_config, which is compared above.
          derived("model_views", &I::model_views).ignored(),
      },
      {},
      {}};
  return table;
}

namespace {

// Wide bounds: only what the type can hold; the tracker's option_problems() gives the real
// ranges (docs/tracking.md).
constexpr double kHuge = 1e300;
constexpr double kFloatMax = 3.0e38;

template <typename S>
Field<S> real(const std::string& key, double S::*m) {
  return std::move(number(key, m, -kHuge, kHuge).accepts("a number"));
}
template <typename S>
Field<S> whole(const std::string& key, int S::*m) {
  return std::move(integer(key, m, INT_MIN, INT_MAX).accepts("an integer"));
}

const Table<tracking::OneEuroOptions>& one_euro_table() {
  using E = tracking::OneEuroOptions;
  static const Table<E> table{
      "OneEuroOptions",
      kTrackingGroup,
      {
          real("min_cutoff_hz", &E::min_cutoff_hz).about("cutoff at rest, > 0"),
          real("beta_per_mm", &E::beta_per_mm).about("cutoff growth with speed, >= 0"),
          real("d_cutoff_hz", &E::d_cutoff_hz).about("cutoff of the velocity low-pass, > 0"),
      },
      {},
      {}};
  return table;
}

const Table<tracking::KalmanOptions>& kalman_table() {
  using K = tracking::KalmanOptions;
  static const Table<K> table{
      "KalmanOptions",
      kTrackingGroup,
      {
          real("process_noise_mm_s2", &K::process_noise_mm_s2)
              .about("acceleration noise of a joint, > 0"),
          real("measurement_noise_mm", &K::measurement_noise_mm)
              .about("noise of a joint measured at confidence 1, > 0"),
          real("initial_velocity_std_mm_s", &K::initial_velocity_std_mm_s)
              .about("velocity uncertainty of a new track, > 0"),
          real("output_process_noise_mm_s2", &K::output_process_noise_mm_s2)
              .about("> 0: publish a second, quicker filter's estimate; 0: off"),
      },
      {},
      {}};
  return table;
}

const Table<tracking::AppearanceOptions>& appearance_table() {
  using A = tracking::AppearanceOptions;
  static const Table<A> table{
      "AppearanceOptions",
      kTrackingGroup,
      {
          flag("enabled", &A::enabled).about("colour descriptors from the camera images"),
          real("weight_mm", &A::weight_mm).about("cost of a full colour mismatch, >= 0"),
          real("gate", &A::gate).about("colour distance beyond which a match is refused, >= 0"),
          whole("min_bones", &A::min_bones).about("bones seen in both before colours count, >= 1"),
          real("window", &A::window).about("frame sets a colour is averaged over, >= 1"),
      },
      {},
      {}};
  return table;
}

const Table<tracking::TrackerOptions>& tracker_table() {
  using O = tracking::TrackerOptions;
  static const Table<O> table{
      "TrackerOptions",
      kTrackingGroup,
      {
          whole("num_joints", &O::num_joints).about("joints per detection, >= 1"),
          std::move(number32("joint_confidence_threshold", &O::joint_confidence_threshold,
                             -kFloatMax, kFloatMax)
                        .accepts("a number"))
              .about("joints below are ignored, 0 .. 1"),
          real("nms_distance_mm", &O::nms_distance_mm)
              .about("duplicates: mean joint distance below this (0 = off)"),
          flag("nms_fuse", &O::nms_fuse).about("average duplicates instead of dropping them"),
          real("gate_mm", &O::gate_mm).about("farthest match from a track's prediction, > 0"),
          real("gate_growth_mm_per_s", &O::gate_growth_mm_per_s)
              .about("the gate widens while a track is unseen, >= 0"),
          real("rescue_s", &O::rescue_s)
              .about("a track matched this recently may take a detection the NMS dropped, >= 0"),
          std::move(number32("new_track_min_score", &O::new_track_min_score, -kFloatMax, kFloatMax)
                        .accepts("a number"))
              .about("detections below start no track, 0 .. 1"),
          whole("confirm_hits", &O::confirm_hits)
              .about("matches before a track is published, >= 1"),
          whole("confirm_window", &O::confirm_window)
              .about("within its first this many frame sets, >= confirm_hits"),
          real("coast_s", &O::coast_s).about("an unseen track is published this long, >= 0"),
          real("delete_s", &O::delete_s).about("and keeps its id this long, >= coast_s"),
          real("coast_age_ratio", &O::coast_age_ratio)
              .about("coast at most this x the time the track was seen (0: no limit), >= 0"),
          real("extrapolate_s", &O::extrapolate_s)
              .about("an unseen track's pose is predicted on this long, >= 0"),
          flag("include_tentative", &O::include_tentative).about("also publish unconfirmed tracks"),
          choice("filter", &O::filter,
                 {{"kalman", tracking::FilterType::kKalman},
                  {"one_euro", tracking::FilterType::kOneEuro}})
              .about("the smoothing filter"),
          sub("one_euro", &O::one_euro, one_euro_table(), true),
          sub("kalman", &O::kalman, kalman_table(), true),
          bones_field().about("the bone-length check's bones (absent: skeleton for 15 joints)"),
          real("bone_tolerance", &O::bone_tolerance)
              .about("allowed relative change of a bone's length, > 0"),
          real("bone_outlier_weight", &O::bone_outlier_weight)
              .about("filter weight of a joint that breaks its bone, 0 .. 1"),
          whole("bone_warmup_hits", &O::bone_warmup_hits)
              .about("measurements before a bone is checked, >= 1"),
          real("agreement_mm", &O::agreement_mm)
              .about("published confidence: network score x agreement with the track, > 0"),
          real("confidence_time_constant_s", &O::confidence_time_constant_s)
              .about("time constant of the confidence averages, > 0"),
          sub("appearance", &O::appearance, appearance_table(), true),
      },
      {},
      {}};
  return table;
}

}  // namespace

const Table<TrackingConfig>& tracking_table() {
  using T = TrackingConfig;
  static const Table<T> table{
      "TrackingConfig",
      kTrackingGroup,
      {
          flag("enabled", &T::enabled).about("false: publish the network's persons as they come"),
          inlined("options", &T::options, tracker_table()),
      },
      {},
      {}};
  return table;
}

namespace {

const Table<QosConfig>& qos_table() {
  using Q = QosConfig;
  static const Table<Q> table{
      "QosConfig",
      kTransportGroup,
      {
          choice("reliability", &Q::reliability,
                 {{"best-effort", Reliability::kBestEffort}, {"reliable", Reliability::kReliable}})
              .about("DDS reliability of the writers"),
          integer("history_depth", &Q::history_depth, 1, 10000).about("samples kept per writer"),
          number("deadline_ms", &Q::deadline_ms, 0, 3.6e6).about("0 = infinite"),
          number("liveliness_ms", &Q::liveliness_ms, 0, 3.6e6)
              .about("0 = automatic, infinite lease"),
      },
      {},
      {}};
  return table;
}

}  // namespace

const Table<TransportConfig>& transport_table() {
  using T = TransportConfig;
  static const Table<T> table{
      "TransportConfig",
      kTransportGroup,
      {
          integer<T>("domain", &T::domain, 0, 232)
              .about("DDS domain (ids above 232 overflow the UDP port range)"),
          group_of<T>("topics", {"TransportConfig",
                                 kTransportGroup,
                                 {
                                     text<T>("poses", &T::pose_topic, topic_name)
                                         .named("pose_topic")
                                         .accepts(kTopicRule)
                                         .about("tracked poses"),
                                     text<T>("skeleton", &T::skeleton_topic, topic_name)
                                         .named("skeleton_topic")
                                         .accepts(kTopicRule)
                                         .about("the skeleton description"),
                                     text<T>("status", &T::status_topic, topic_name)
                                         .named("status_topic")
                                         .accepts(kTopicRule)
                                         .about("health and counters"),
                                     text<T>("preview", &T::preview_topic, topic_name)
                                         .named("preview_topic")
                                         .accepts(kTopicRule)
                                         .about("camera previews (service.preview)"),
                                     text<T>("frames", &T::frames_topic, topic_name)
                                         .named("frames_topic")
                                         .accepts(kTopicRule)
                                         .about("camera frames of capture nodes (service.role)"),
                                 },
                                 {},
                                 {}}),
          flag<T>("ros2_compatible", &T::ros2_compatible)
              .about("\"rt/\" prefix and ROS 2 type names"),
          sub<T, QosConfig>("qos", &T::qos, qos_table()),
          cyclonedds_xml_field().about("Cyclone DDS configuration; absent: Cyclone's default"),
          // The publisher is created with its timeout.
          number<T>("publish_timeout_ms", &T::publish_timeout_ms, 0, 1000)
              .about("bound on how long a publish may block the inference worker"),
          // Checked against discovery by the running daemon from its start.
          flag("allow_redundant_publishers", &T::allow_redundant_publishers)
              .about("false: a second mvpd publishing this rig is refused"),
      },
      {},
      {}};
  return table;
}

namespace {

const Table<FramesConfig>& frames_table() {
  using F = FramesConfig;
  static const Table<F> table{
      "FramesConfig",
      kRoleGroup,
      {
          choice("encoding", &F::encoding,
                 {{"jpeg", FrameEncoding::kJpeg}, {"raw", FrameEncoding::kRaw}})
              .about("raw: the pixels as delivered, lossless"),
          integer("jpeg_quality", &F::jpeg_quality, 1, 100).about("JPEG quality of the frames"),
      },
      {},
      {}};
  return table;
}

// The encoder thread and the preview writer are created with the daemon.
const Table<PreviewConfig>& preview_table() {
  using P = PreviewConfig;
  static const Table<P> table{
      "PreviewConfig",
      kPreviewGroup,
      {
          flag("enabled", &P::enabled).about("downscaled JPEG previews on the preview topic"),
          number("rate_hz", &P::rate_hz, 0.1, 30).about("images per second per camera"),
          integer("width", &P::width, 16, 4096).about("JPEG width (the height keeps the aspect)"),
          integer("quality", &P::quality, 1, 100).about("JPEG quality"),
      },
      {},
      {}};
  return table;
}

}  // namespace

const Table<ServiceConfig>& service_table() {
  using V = ServiceConfig;
  static const Table<V> table{
      "ServiceConfig",
      kRoleGroup,
      {
          // The role decides which parts the daemon builds; the frame writer is created at start.
          choice("role", &V::role,
                 {{"all", ServiceRole::kAll},
                  {"capture", ServiceRole::kCapture},
                  {"inference", ServiceRole::kInference}})
              .about("all parts in one process, a capture node or an inference node"),
          sub("frames", &V::frames, frames_table()),
          word<V>("log_level", &V::log_level,
                  {"trace", "debug", "info", "warn", "error", "critical", "off"})
              .hot()
              .about("spdlog level"),
          number("watchdog_s", &V::watchdog_s, 0.1, 3600)
              .hot()
              .about("stall time after which the watchdog pings stop"),
          number("metrics_interval_s", &V::metrics_interval_s, 0.1, 3600)
              .hot()
              .about("health log and status topic period"),
          sub("preview", &V::preview, preview_table()),
          // The HTTP server is bound once, at start.
          group_of<V>("http",
                      {"ServiceConfig",
                       kHttpGroup,
                       {text<V>("listen", &V::http_listen,
                                [](ReadContext& ctx, const YAML::Node& node,
                                   const std::string& what, const std::string& v, const V&) {
                                  if (valid_listen_address(v)) return true;
                                  ctx.reader.error(
                                      node,
                                      what + ": '" + v +
                                          "' is not HOST:PORT with an IPv4 address and a port "
                                          "0-65535 (e.g. 127.0.0.1:9464), or '' to turn the "
                                          "endpoints off");
                                  return false;
                                })
                            .named("http_listen")
                            .accepts("HOST:PORT (IPv4), or ''")
                            .about("GET /healthz and /metrics; '' turns them off")},
                       {},
                       {}}),
      },
      {"role", "frames", "log_level", "watchdog_s", "metrics_interval_s", "http", "preview"},
      {"role", "frames", "log_level", "watchdog_s", "metrics_interval_s", "http", "preview"}};
  return table;
}

std::vector<DocRow> doc_rows() {
  std::vector<DocRow> rows;
  rig_table().rows(rows, "rig.", RigConfig{});
  source_table().rows(rows, "cameras[].source.", SourceConfig{});
  v4l2_table().rows(rows, "cameras[].source.", capture::V4l2Options{});
  gige_table().rows(rows, "cameras[].source.", capture::GigeOptions{});
  replay_table().rows(rows, "cameras[].source.", capture::ReplayOptions{});
  synthetic_table().rows(rows, "cameras[].source.", capture::SyntheticOptions{});
  dds_table().rows(rows, "cameras[].source.", capture::DdsOptions{});
  sync_table().rows(rows, "sync.", SyncConfig{});
  inference_table().rows(rows, "inference.", InferenceConfig{});
  tracking_table().rows(rows, "tracking.", TrackingConfig{});
  transport_table().rows(rows, "transport.", TransportConfig{});
  service_table().rows(rows, "service.", ServiceConfig{});
  return rows;
}

}  // namespace mvpd::config::schema
