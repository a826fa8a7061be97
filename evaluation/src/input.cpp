#include "mvpd/evaluation/input.hpp"

#include "mvpd/base/diagnostics.hpp"
#include "mvpd/base/input_file.hpp"
#include "mvpd/base/json/reader.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

namespace mvpd::evaluation {

const char* style_name(Style style) {
  switch (style) {
    case Style::kPanoptic:
      return "panoptic";
    case Style::kShelf:
      return "shelf";
    case Style::kCampus:
      return "campus";
  }
  return "?";
}

float to_float32(double v) {
  volatile float f = static_cast<float>(v);
  return f;
}

float add_float32(float a, float b) {
  volatile float s = a + b;
  return s;
}

const std::array<const char*, kShelfJoints> kShelfJointNames{
    "R-Ankle", "R-Knee",     "R-Hip",      "L-Hip",   "L-Knee",  "L-Ankle",     "R-Wrist",
    "R-Elbow", "R-Shoulder", "L-Shoulder", "L-Elbow", "L-Wrist", "Bottom-Head", "Top-Head"};

Result<Style> parse_style(std::string_view name) {
  if (name == "panoptic") return Style::kPanoptic;
  if (name == "shelf") return Style::kShelf;
  if (name == "campus") return Style::kCampus;
  return make_error(ErrorCode::kInvalidInput, "unknown evaluation format '" + std::string(name) +
                                                  "' (expected panoptic, shelf or campus)");
}

namespace {

using nlohmann::json;

// Collects the first problem with its place; parsing stops at the first error.
class Parser {
 public:
  Parser(const std::string& file, const InputOptions& options) : file_(file), options_(options) {}

  Error error(const std::string& where, const std::string& what) const {
    return make_error(ErrorCode::kInvalidInput, file_ + ": " + where + ": " + what);
  }

  Result<double> number(const json& value, const std::string& where) const {
    if (!value.is_number()) {
      return error(where, "expected a number, got " + describe(value));
    }
    const double v = value.get<double>();
    if (!std::isfinite(v)) return error(where, "the number is not finite");
    return v;
  }

  // "id": an integer 0..2^32-1 (the wire type's uint32). nullopt when the key is absent.
  Result<std::optional<std::int64_t>> id(const json& person, const std::string& where) const {
    if (!person.contains("id")) return std::optional<std::int64_t>{};
    const json& v = person.at("id");
    if (!v.is_number_integer() || v.get<std::int64_t>() < 0 ||
        v.get<std::int64_t>() > std::int64_t{4294967295}) {
      return error(where + ".id", "expected an integer id 0..4294967295, got " + describe(v));
    }
    return std::optional<std::int64_t>{v.get<std::int64_t>()};
  }

  // joints_mm ([[x, y, z], ...], millimetres) or joints_m (metres). *absent: the value is null.
  Result<std::vector<Point3>> joints(const json& person, const std::string& where, bool allow_null,
                                     bool* absent) const {
    const char* key = nullptr;
    double scale = 1.0;
    if (person.contains("joints_mm")) {
      key = "joints_mm";
    } else if (person.contains("joints_m")) {
      key = "joints_m";
      scale = 1000.0;  // gt = actor_3d[a][fi] * 1000.0 in the official code
    } else {
      return error(where, "missing \"joints_mm\" (or \"joints_m\")");
    }
    const json& list = person.at(key);
    const std::string here = where + "." + key;
    if (list.is_null()) {
      if (!allow_null) return error(here, "is null, but a predicted row needs joints");
      *absent = true;
      return std::vector<Point3>{};
    }
    if (!list.is_array() || list.empty()) {
      return error(here, "expected a non-empty list of [x, y, z] joints, got " + describe(list));
    }
    std::vector<Point3> out;
    out.reserve(list.size());
    for (std::size_t j = 0; j < list.size(); ++j) {
      const json& p = list[j];
      const std::string pj = here + "[" + std::to_string(j) + "]";
      if (!p.is_array() || p.size() != 3) {
        return error(pj, "expected [x, y, z], got " + describe(p));
      }
      Point3 point;
      for (std::size_t c = 0; c < 3; ++c) {
        MVPD_ASSIGN_OR_RETURN(const double v, number(p[c], pj + "[" + std::to_string(c) + "]"));
        point[c] = v * scale;
      }
      out.push_back(point);
    }
    if (absent) *absent = false;
    return out;
  }

  Status check_joint_count(std::size_t count, const std::string& where) {
    if (num_joints_ == 0) {
      num_joints_ = count;
      first_joints_place_ = where;
      return {};
    }
    if (count != num_joints_) {
      return error(where, "expected " + std::to_string(num_joints_) + " joints like " +
                              first_joints_place_ + ", got " + std::to_string(count));
    }
    return {};
  }

  Result<GtPerson> gt_person(const json& value, const std::string& where) {
    GtPerson g;
    if (value.is_null()) {
      saw_shelf_marker_ = true;  // an absent actor slot
      return g;
    }
    if (!value.is_object())
      return error(where, "expected an object or null, got " + describe(value));
    if (value.contains("actor")) {
      saw_shelf_marker_ = true;
      const json& a = value.at("actor");
      if (!a.is_number_integer() || a.get<std::int64_t>() < 0 || a.get<std::int64_t>() > 1000) {
        return error(where + ".actor", "expected an actor index 0..1000, got " + describe(a));
      }
      g.actor = a.get<int>();
    }
    MVPD_ASSIGN_OR_RETURN(const std::optional<std::int64_t> gid, id(value, where));
    if (gid) g.id = *gid;
    if (value.contains("joints_m") && !value.contains("joints_mm")) saw_shelf_marker_ = true;
    bool absent = false;
    MVPD_ASSIGN_OR_RETURN(g.joints_mm, joints(value, where, /*allow_null=*/true, &absent));
    if (absent) {
      saw_shelf_marker_ = true;
      return g;
    }
    const std::string jkey = value.contains("joints_mm") ? ".joints_mm" : ".joints_m";
    MVPD_TRY(check_joint_count(g.joints_mm.size(), where + jkey));
    const char* vis_key =
        value.contains("vis") ? "vis" : (value.contains("visibility") ? "visibility" : nullptr);
    if (vis_key != nullptr) {
      saw_vis_ = true;
      const json& vis = value.at(vis_key);
      const std::string here = where + "." + vis_key;
      if (!vis.is_array() || vis.size() != g.joints_mm.size()) {
        return error(here, "expected " + std::to_string(g.joints_mm.size()) +
                               " visibility flags (one per joint), got " + describe(vis));
      }
      for (std::size_t j = 0; j < vis.size(); ++j) {
        const json& f = vis[j];
        if (f.is_boolean()) {
          g.visible.push_back(f.get<bool>() ? 1 : 0);
        } else if (f.is_number()) {
          // joints_3d_vis[:, 0] > 0
          g.visible.push_back(f.get<double>() > 0 ? 1 : 0);
        } else {
          return error(here + "[" + std::to_string(j) + "]",
                       "expected 0/1 or true/false, got " + describe(f));
        }
      }
    }
    return g;
  }

  Result<PredRow> pred_row(const json& value, const std::string& where) {
    if (!value.is_object()) return error(where, "expected an object, got " + describe(value));
    PredRow p;
    MVPD_ASSIGN_OR_RETURN(const std::optional<std::int64_t> pid, id(value, where));
    if (pid) p.id = *pid;
    MVPD_ASSIGN_OR_RETURN(p.joints_mm, joints(value, where, /*allow_null=*/false, nullptr));
    const std::string jkey = value.contains("joints_mm") ? ".joints_mm" : ".joints_m";
    MVPD_TRY(check_joint_count(p.joints_mm.size(), where + jkey));
    const bool has_score = value.contains("score");
    if (has_score) {
      MVPD_ASSIGN_OR_RETURN(p.score, number(value.at("score"), where + ".score"));
    }
    const bool use_threshold = options_.score_threshold.has_value() &&
                               (options_.threshold_all_rows || !value.contains("valid"));
    if (use_threshold) {
      if (!has_score) {
        return error(where, "has no \"score\" to compare with the score threshold");
      }
    } else if (value.contains("valid")) {
      const json& v = value.at("valid");
      if (v.is_boolean()) {
        p.valid = v.get<bool>() ? 0.0 : -1.0;
      } else {
        MVPD_ASSIGN_OR_RETURN(p.valid, number(v, where + ".valid"));
      }
    } else {
      return error(where,
                   "has no \"valid\" flag and no score threshold was given "
                   "(mvpctl eval --threshold T sets valid = score > T ? 0 : -1)");
    }
    if (value.contains("joint_scores")) {
      const json& js = value.at("joint_scores");
      const std::string here = where + ".joint_scores";
      if (!js.is_array() || js.size() != p.joints_mm.size()) {
        return error(here, "expected " + std::to_string(p.joints_mm.size()) +
                               " joint scores (one per joint), got " + describe(js));
      }
      for (std::size_t j = 0; j < js.size(); ++j) {
        MVPD_ASSIGN_OR_RETURN(const double c, number(js[j], here + "[" + std::to_string(j) + "]"));
        if (c < 0.0 || c > 1.0) {
          return error(here + "[" + std::to_string(j) + "]",
                       "a joint score is 0..1, got " + describe(js[j]));
        }
        p.joint_scores.push_back(c);
      }
    }
    if (value.contains("appearance")) {
      const json& ap = value.at("appearance");
      const std::string here = where + ".appearance";
      // A descriptor is a few values per bone; far more is not one (a bounded read).
      constexpr std::size_t kMaxAppearance = 3 * 256;
      if (!ap.is_array() || ap.size() % 3 != 0 || ap.size() > kMaxAppearance) {
        return error(here, "expected 3 colour values per bone (at most " +
                               std::to_string(kMaxAppearance) + "), got " + describe(ap));
      }
      for (std::size_t i = 0; i < ap.size(); ++i) {
        if (ap[i].is_null()) {
          p.appearance.push_back(std::numeric_limits<double>::quiet_NaN());
          continue;
        }
        MVPD_ASSIGN_OR_RETURN(const double c, number(ap[i], here + "[" + std::to_string(i) + "]"));
        if (c < 0.0 || c > 1.0) {
          return error(here + "[" + std::to_string(i) + "]",
                       "a colour value is 0..1 (or null: unseen), got " + describe(ap[i]));
        }
        p.appearance.push_back(c);
      }
    }
    if (!has_score)
      missing_score_place_ = missing_score_place_.empty() ? where : missing_score_place_;
    if (options_.round_predictions_to_float32) {
      for (Point3& point : p.joints_mm) {
        for (double& c : point) c = static_cast<double>(to_float32(c));
      }
      p.score = static_cast<double>(to_float32(p.score));
    }
    // validate_3d computes (score > inference_conf_thr).float() - 1 on a float32 torch tensor,
    // where the Python threshold is converted to float32 first (0.3f > 0.3 is false).
    if (use_threshold) {
      const bool above = options_.round_predictions_to_float32
                             ? to_float32(p.score) > to_float32(*options_.score_threshold)
                             : p.score > *options_.score_threshold;
      p.valid = above ? 0.0 : -1.0;
    }
    return p;
  }

  Result<EvalInput> document(const json& doc) {
    EvalInput input;
    const json* frames = &doc;
    std::optional<Style> file_style;
    if (doc.is_object()) {
      for (const auto& item : doc.items()) {
        static const char* kKeys[] = {"format", "num_actors", "frames"};
        bool known = false;
        for (const char* k : kKeys) known = known || item.key() == k;
        if (!known && item.key().rfind("_", 0) != 0 && item.key() != "comment") {
          return error(item.key(),
                       "unknown key (expected \"format\", \"num_actors\" or \"frames\")");
        }
      }
      if (!doc.contains("frames")) return error("top level", "missing \"frames\"");
      frames = &doc.at("frames");
      if (doc.contains("format")) {
        const json& f = doc.at("format");
        if (!f.is_string()) return error("format", "expected a string, got " + describe(f));
        auto s = parse_style(f.get<std::string>());
        if (!s.ok()) return error("format", s.error().message);
        file_style = s.value();
      }
      if (doc.contains("num_actors")) {
        const json& n = doc.at("num_actors");
        if (!n.is_number_integer() || n.get<std::int64_t>() < 1 || n.get<std::int64_t>() > 1000) {
          return error("num_actors", "expected an integer 1..1000, got " + describe(n));
        }
        input.num_actors = n.get<std::size_t>();
      }
    } else if (!doc.is_array()) {
      return error("top level",
                   "expected a list of frames or an object with \"frames\", got " + describe(doc));
    }
    if (!frames->is_array()) return error("frames", "expected a list, got " + describe(*frames));
    if (frames->empty()) return error("frames", "the list of frames is empty");
    input.frames.reserve(frames->size());
    for (std::size_t i = 0; i < frames->size(); ++i) {
      const json& f = (*frames)[i];
      const std::string where = "frames[" + std::to_string(i) + "]";
      if (!f.is_object()) return error(where, "expected an object, got " + describe(f));
      Frame frame;
      frame.frame = static_cast<std::int64_t>(i);
      if (f.contains("frame")) {
        if (!f.at("frame").is_number_integer()) {
          return error(where + ".frame", "expected an integer, got " + describe(f.at("frame")));
        }
        frame.frame = f.at("frame").get<std::int64_t>();
      }
      if (f.contains("stamp_ns")) {
        const json& st = f.at("stamp_ns");
        if (!st.is_number_integer() || st.get<std::int64_t>() < 0) {
          return error(
              where + ".stamp_ns",
              "expected a capture time in nanoseconds (an integer >= 0), got " + describe(st));
        }
        frame.stamp_ns = st.get<std::int64_t>();
      }
      for (const char* key : {"gt", "pred"}) {
        if (!f.contains(key)) return error(where, std::string("missing \"") + key + "\"");
        if (!f.at(key).is_array()) {
          return error(where + "." + key, "expected a list, got " + describe(f.at(key)));
        }
      }
      const json& gt = f.at("gt");
      for (std::size_t k = 0; k < gt.size(); ++k) {
        MVPD_ASSIGN_OR_RETURN(GtPerson g,
                              gt_person(gt[k], where + ".gt[" + std::to_string(k) + "]"));
        frame.gt.push_back(std::move(g));
      }
      const json& pred = f.at("pred");
      for (std::size_t r = 0; r < pred.size(); ++r) {
        MVPD_ASSIGN_OR_RETURN(PredRow p,
                              pred_row(pred[r], where + ".pred[" + std::to_string(r) + "]"));
        frame.pred.push_back(std::move(p));
      }
      input.frames.push_back(std::move(frame));
    }
    input.num_joints = num_joints_;
    if (num_joints_ == 0) {
      return error("frames", "no frame has a ground-truth person or a predicted row");
    }

    if (options_.style) {
      input.style = *options_.style;
      input.style_reason = "--format";
    } else if (file_style) {
      input.style = *file_style;
      input.style_reason = "the file's \"format\"";
    } else if (saw_shelf_marker_) {
      input.style = Style::kShelf;
      input.style_reason = "GT entries with \"actor\", \"joints_m\" or null (Shelf/Campus-style)";
    } else if (saw_vis_) {
      input.style = Style::kPanoptic;
      input.style_reason = "GT entries with visibility flags (Panoptic-style)";
    } else if (num_joints_ == kShelfJoints) {
      input.style = Style::kShelf;
      input.style_reason = "14 joints (the Shelf/Campus skeleton)";
    } else {
      input.style = Style::kPanoptic;
      input.style_reason =
          std::to_string(num_joints_) + " joints (not the 14-joint Shelf skeleton)";
    }
    if (input.style != Style::kPanoptic && num_joints_ != kShelfJoints) {
      return error(first_joints_place_, std::string(style_name(input.style)) +
                                            "-style PCP needs the 14 Shelf joints, "
                                            "got " +
                                            std::to_string(num_joints_));
    }
    if (input.style == Style::kPanoptic && !missing_score_place_.empty()) {
      return error(missing_score_place_,
                   "has no \"score\", which Panoptic-style AP needs to rank predictions");
    }
    return input;
  }

  static std::string describe(const json& v) {
    std::string text = v.dump();
    if (text.size() > 40) text = text.substr(0, 37) + "...";
    return text;
  }

 private:
  const std::string& file_;
  const InputOptions& options_;
  std::size_t num_joints_ = 0;
  std::string first_joints_place_;
  std::string missing_score_place_;
  bool saw_shelf_marker_ = false;
  bool saw_vis_ = false;
};

}  // namespace

Result<EvalInput> parse_eval_input(std::string_view text, const std::string& file,
                                   const InputOptions& options) {
  ParsedJson parsed = parse_json(text);
  if (parsed.error) {
    return make_error(ErrorCode::kInvalidInput,
                      parsed.error->place(file) + ": invalid JSON: " + parsed.error->detail);
  }
  json doc = std::move(parsed.value);
  // The parser checks types before every access; this is the choke point should one be missed.
  try {
    Parser parser(file, options);
    return parser.document(doc);
  } catch (const json::exception& e) {
    return make_error(ErrorCode::kInvalidInput,
                      file + ": unexpected JSON content: " + json_exception_text(e));
  }
}

Result<EvalInput> load_eval_input(const std::string& path, const InputOptions& options) {
  // base's input hygiene: a regular file within the evaluation-input limit; a directory, FIFO or
  // device (/dev/zero) is refused at once, naming the file.
  MVPD_ASSIGN_OR_RETURN(std::string text, read_input_file(path, kEvaluationInput));
  return parse_eval_input(text, path, options);
}

void apply_score_threshold(std::vector<Frame>& frames, double threshold) {
  const float t = to_float32(threshold);
  for (Frame& frame : frames) {
    for (PredRow& row : frame.pred) row.valid = to_float32(row.score) > t ? 0.0 : -1.0;
  }
}

}  // namespace mvpd::evaluation
