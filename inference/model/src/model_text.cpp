#include "mvpd/inference/model/model_text.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <locale>
#include <set>
#include <sstream>
#include <vector>

namespace mvpd::inference {
namespace {

constexpr const char* kMagic = "mvpd-model";
constexpr int kVersion = 1;
constexpr std::size_t kMaxFileBytes = 64 * 1024;

using Tokens = std::vector<std::string>;

// One ModelConfig member: how it is written and read. Writer and reader share this one table,
// so a field cannot be written under one name and read under another.
struct Field {
  const char* key;
  bool optional;
  std::function<bool(const ModelConfig&, std::ostream&)> write;  // false: nothing to write
  std::function<std::string(ModelConfig&, const Tokens&)> read;  // "" or what is wrong
};

std::string joined(const Tokens& t) {
  std::string s;
  for (const auto& x : t) s += (s.empty() ? "" : " ") + x;
  return s;
}

bool parse_int(const std::string& s, int& out) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || errno != 0 || v < -2147483647L || v > 2147483647L) return false;
  out = static_cast<int>(v);
  return true;
}

bool parse_double(const std::string& s, double& out) {
  std::istringstream in(s);
  in.imbue(std::locale::classic());
  in >> out;
  return !s.empty() && !in.fail() && in.peek() == std::char_traits<char>::eof();
}

std::string fmt(double v) {
  std::ostringstream o;
  o.imbue(std::locale::classic());
  o.precision(17);
  o << v;
  return o.str();
}

Field int_field(const char* key, int ModelConfig::*m) {
  return {key, false, [m](const ModelConfig& c, std::ostream& o) { return bool(o << c.*m); },
          [key, m](ModelConfig& c, const Tokens& t) -> std::string {
            if (t.size() != 1 || !parse_int(t[0], c.*m))
              return std::string(key) + " must be one integer, not '" + joined(t) + "'";
            return "";
          }};
}

Field bool_field(const char* key, bool ModelConfig::*m) {
  return {key, false,
          [m](const ModelConfig& c, std::ostream& o) { return bool(o << (c.*m ? 1 : 0)); },
          [key, m](ModelConfig& c, const Tokens& t) -> std::string {
            if (t.size() != 1 || (t[0] != "0" && t[0] != "1"))
              return std::string(key) + " must be 0 or 1, not '" + joined(t) + "'";
            c.*m = t[0] == "1";
            return "";
          }};
}

Field string_field(const char* key, std::string ModelConfig::*m) {
  return {key, false, [m](const ModelConfig& c, std::ostream& o) { return bool(o << c.*m); },
          [key, m](ModelConfig& c, const Tokens& t) -> std::string {
            if (t.size() != 1)
              return std::string(key) + " must be one word, not '" + joined(t) + "'";
            c.*m = t[0];
            return "";
          }};
}

Field int_list_field(const char* key, std::vector<int> ModelConfig::*m) {
  return {key, false,
          [m](const ModelConfig& c, std::ostream& o) {
            for (std::size_t i = 0; i < (c.*m).size(); ++i) o << (i ? " " : "") << (c.*m)[i];
            return true;
          },
          [key, m](ModelConfig& c, const Tokens& t) -> std::string {
            (c.*m).assign(t.size(), 0);
            for (std::size_t i = 0; i < t.size(); ++i)
              if (!parse_int(t[i], (c.*m)[i]))
                return std::string(key) + " must be integers, not '" + joined(t) + "'";
            return "";
          }};
}

Field double_list_field(const char* key, std::vector<double> ModelConfig::*m) {
  return {key, false,
          [m](const ModelConfig& c, std::ostream& o) {
            for (std::size_t i = 0; i < (c.*m).size(); ++i) o << (i ? " " : "") << fmt((c.*m)[i]);
            return true;
          },
          [key, m](ModelConfig& c, const Tokens& t) -> std::string {
            (c.*m).assign(t.size(), 0.0);
            for (std::size_t i = 0; i < t.size(); ++i)
              if (!parse_double(t[i], (c.*m)[i]))
                return std::string(key) + " must be numbers, not '" + joined(t) + "'";
            return "";
          }};
}

Field double3_field(const char* key, std::array<double, 3> ModelConfig::*m) {
  return {key, false,
          [m](const ModelConfig& c, std::ostream& o) {
            o << fmt((c.*m)[0]) << " " << fmt((c.*m)[1]) << " " << fmt((c.*m)[2]);
            return true;
          },
          [key, m](ModelConfig& c, const Tokens& t) -> std::string {
            if (t.size() != 3 || !parse_double(t[0], (c.*m)[0]) || !parse_double(t[1], (c.*m)[1]) ||
                !parse_double(t[2], (c.*m)[2]))
              return std::string(key) + " must be three numbers, not '" + joined(t) + "'";
            return "";
          }};
}

const std::vector<Field>& fields() {
  static const std::vector<Field> table = [] {
    std::vector<Field> f{
        int_field("num_views", &ModelConfig::num_views),
        bool_field("color_rgb", &ModelConfig::color_rgb),
        int_field("image_width", &ModelConfig::image_width),
        int_field("image_height", &ModelConfig::image_height),
        int_field("backbone_num_joints", &ModelConfig::backbone_num_joints),
        int_field("resnet_layers", &ModelConfig::resnet_layers),
        bool_field("deconv_with_bias", &ModelConfig::deconv_with_bias),
        int_list_field("deconv_filters", &ModelConfig::deconv_filters),
        int_list_field("deconv_kernels", &ModelConfig::deconv_kernels),
        int_field("final_conv_kernel", &ModelConfig::final_conv_kernel),
        double3_field("space_size", &ModelConfig::space_size),
        double3_field("space_center", &ModelConfig::space_center),
        int_field("d_model", &ModelConfig::d_model),
        int_field("nhead", &ModelConfig::nhead),
        int_field("dim_feedforward", &ModelConfig::dim_feedforward),
        string_field("activation", &ModelConfig::activation),
        int_field("num_feature_levels", &ModelConfig::num_feature_levels),
        int_field("dec_n_points", &ModelConfig::dec_n_points),
        int_field("num_decoder_layers", &ModelConfig::num_decoder_layers),
        int_field("num_instance", &ModelConfig::num_instance),
        int_field("num_keypoints", &ModelConfig::num_keypoints),
        bool_field("with_pose_refine", &ModelConfig::with_pose_refine),
        string_field("pred_class_fuse", &ModelConfig::pred_class_fuse),
        string_field("fuse_view_feats", &ModelConfig::fuse_view_feats),
        string_field("query_embed_type", &ModelConfig::query_embed_type),
        string_field("projattn_posembed_mode", &ModelConfig::projattn_posembed_mode),
        int_field("pose_embed_layer", &ModelConfig::pose_embed_layer),
        int_list_field("use_feat_level", &ModelConfig::use_feat_level),
        bool_field("query_adaptation", &ModelConfig::query_adaptation),
        double_list_field("inference_conf_thr", &ModelConfig::inference_conf_thr),
    };
    f.push_back({"convert_joint_format_indices", true,
                 [](const ModelConfig& c, std::ostream& o) {
                   if (!c.convert_joint_format_indices) return false;
                   const auto& v = *c.convert_joint_format_indices;
                   for (std::size_t i = 0; i < v.size(); ++i) o << (i ? " " : "") << v[i];
                   return true;
                 },
                 [](ModelConfig& c, const Tokens& t) -> std::string {
                   std::vector<int> v(t.size());
                   for (std::size_t i = 0; i < t.size(); ++i)
                     if (!parse_int(t[i], v[i]))
                       return "convert_joint_format_indices must be integers, not '" + joined(t) +
                              "'";
                   c.convert_joint_format_indices = std::move(v);
                   return "";
                 }});
    return f;
  }();
  return table;
}

Tokens split(const std::string& line) {
  Tokens t;
  std::istringstream in(line);
  for (std::string w; in >> w;) t.push_back(w);
  return t;
}

}  // namespace

std::string format_model_text(const ModelConfig& config, const std::string& source) {
  std::ostringstream o;
  o.imbue(std::locale::classic());
  o << "# MvP model description for mvpd's inference-only build (inference/model/model_text.hpp)\n";
  if (!source.empty()) o << "# from " << source << "\n";
  o << kMagic << " " << kVersion << "\n";
  for (const auto& f : fields()) {
    std::ostringstream value;
    value.imbue(std::locale::classic());
    if (!f.write(config, value)) continue;
    o << f.key;
    if (!value.str().empty()) o << " " << value.str();
    o << "\n";
  }
  return o.str();
}

Result<ModelConfig> parse_model_text(const std::string& text, const std::string& name) {
  auto bad = [&](int line, const std::string& what) {
    return make_error(ErrorCode::kInvalidInput, name + ":" + std::to_string(line) + ": " + what);
  };
  ModelConfig config;
  std::set<std::string> seen;
  bool header = false;
  std::istringstream in(text);
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    Tokens t = split(line);
    if (t.empty()) continue;
    if (!header) {
      if (t.size() != 2 || t[0] != kMagic)
        return bad(line_no, std::string("not an mvpd model description (expected '") + kMagic +
                                " " + std::to_string(kVersion) + "' as the first line)");
      if (t[1] != std::to_string(kVersion))
        return bad(line_no, "model description version " + t[1] + " is not supported (this " +
                                "build reads version " + std::to_string(kVersion) + ")");
      header = true;
      continue;
    }
    const std::string key = t[0];
    t.erase(t.begin());
    const Field* field = nullptr;
    for (const auto& f : fields())
      if (key == f.key) field = &f;
    if (!field) return bad(line_no, "unknown key '" + key + "'");
    if (!seen.insert(key).second) return bad(line_no, key + " is given twice");
    if (std::string problem = field->read(config, t); !problem.empty())
      return bad(line_no, problem);
  }
  if (!header) return bad(line_no, "empty model description");
  std::string missing;
  for (const auto& f : fields())
    if (!f.optional && !seen.count(f.key))
      missing += (missing.empty() ? "" : ", ") + std::string(f.key);
  if (!missing.empty())
    return make_error(ErrorCode::kInvalidInput, name + ": missing keys: " + missing);
  if (Status s = config.validate(); !s.ok()) return s.error().with_context(name + ": ");
  return config;
}

Result<ModelConfig> load_model_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::FILE* probe = std::fopen(path.c_str(), "rb");
    if (!probe)
      return make_error(ErrorCode::kNotFound, path + ": cannot open the model description");
    std::fclose(probe);
    return make_error(ErrorCode::kIo, path + ": cannot read the model description");
  }
  std::string text(kMaxFileBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) return make_error(ErrorCode::kIo, path + ": read failed");
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxFileBytes)
    return make_error(ErrorCode::kInvalidInput,
                      path + ": larger than 64 KiB: not an mvpd model description");
  return parse_model_text(text, path);
}

}  // namespace mvpd::inference
