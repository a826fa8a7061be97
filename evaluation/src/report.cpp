#include "mvpd/evaluation/report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "mvpd/base/panoptic15.hpp"

namespace mvpd::evaluation {
namespace {

// "%g"-free fixed formatting so tables line up; NaN/inf spelled out.
std::string fixed(double v, int width, int precision) {
  char buf[64];
  if (std::isnan(v)) {
    std::snprintf(buf, sizeof buf, "%*s", width, "nan");
  } else if (std::isinf(v)) {
    std::snprintf(buf, sizeof buf, "%*s", width, v > 0 ? "inf" : "-inf");
  } else {
    std::snprintf(buf, sizeof buf, "%*.*f", width, precision, v);
  }
  return buf;
}

std::string threshold_key(double t) {
  char buf[32];
  if (t == std::floor(t) && std::fabs(t) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", t);
  } else {
    std::snprintf(buf, sizeof buf, "%g", t);
  }
  return buf;
}

nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string count(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

nlohmann::json to_json(const PanopticMetrics& m, bool include_entries) {
  nlohmann::json metrics;
  nlohmann::json thresholds = nlohmann::json::array(), ap = nlohmann::json::array(),
                 recall = nlohmann::json::array();
  nlohmann::json ap_by = nlohmann::json::object(), recall_by = nlohmann::json::object();
  for (const ThresholdResult& t : m.thresholds) {
    thresholds.push_back(t.threshold_mm);
    ap.push_back(t.ap);
    recall.push_back(t.recall);
    ap_by[threshold_key(t.threshold_mm)] = t.ap;
    recall_by[threshold_key(t.threshold_mm)] = t.recall;
  }
  metrics["thresholds_mm"] = thresholds;
  metrics["ap"] = ap;
  metrics["recall"] = recall;
  metrics["ap_by_threshold"] = ap_by;
  metrics["recall_by_threshold"] = recall_by;
  metrics["mpjpe_mm"] = finite_or_null(m.mpjpe_mm);
  metrics["recall_500mm"] = m.recall_500mm;
  metrics["recall_threshold_mm"] = m.recall_threshold_mm;
  nlohmann::json counts{{"frames", m.frames},
                        {"frames_without_gt", m.frames_without_gt},
                        {"total_gt", m.total_gt},
                        {"num_eval_entries", m.entries.size()},
                        {"kept_rows", m.kept_rows},
                        {"dropped_rows", m.dropped_rows},
                        {"mpjpe_matched", m.mpjpe_matched}};
  nlohmann::json tp = nlohmann::json::object();
  for (const ThresholdResult& t : m.thresholds) {
    tp[threshold_key(t.threshold_mm)] = {{"tp", t.true_positives}, {"fp", t.false_positives}};
  }
  counts["by_threshold"] = tp;
  nlohmann::json doc{{"format", "panoptic"}, {"metrics", metrics}, {"counts", counts}};
  if (include_entries) {
    nlohmann::json entries = nlohmann::json::array();
    for (const EvalEntry& e : m.entries) {
      entries.push_back({{"frame_index", e.frame_index},
                         {"row", e.row},
                         {"gt_id", e.gt_id},
                         {"mpjpe", finite_or_null(e.mpjpe_mm)},
                         {"score", e.score}});
    }
    doc["eval_list"] = {{"entries", entries}, {"sorted_order", m.sorted_order}};
  }
  return doc;
}

nlohmann::json to_json(const PcpMetrics& m) {
  nlohmann::json bones = nlohmann::json::object();
  const auto& groups = pcp_bone_groups();
  for (std::size_t g = 0; g < groups.size(); ++g) bones[groups[g].name] = m.bone_person_pcp[g];
  nlohmann::json metrics{
      {"actor_pcp", m.actor_pcp},           {"avg_pcp", finite_or_null(m.avg_pcp)},
      {"avg_pcp_actors", m.average_actors}, {"bone_person_pcp", bones},
      {"recall_500mm", m.recall_500mm},     {"recall_threshold_mm", m.recall_threshold_mm}};
  nlohmann::json counts{{"frames", m.frames},
                        {"num_actors", m.actor_pcp.size()},
                        {"total_gt", m.total_gt},
                        {"match_gt", m.match_gt},
                        {"kept_rows", m.kept_rows},
                        {"dropped_rows", m.dropped_rows},
                        {"correct_parts", m.correct_parts},
                        {"total_parts", m.total_parts},
                        {"frames_without_predictions", m.frames_without_predictions}};
  // Key order of nlohmann::json objects is alphabetical; the group order is in pcp_bone_groups.
  return {{"metrics", metrics}, {"counts", counts}};
}

std::string format_table(const PanopticMetrics& m) {
  std::ostringstream out;
  out << "Panoptic-style evaluation: " << count(m.frames, "frame", "frames") << ", "
      << count(m.total_gt, "GT person", "GT persons") << ", "
      << count(m.entries.size(), "kept prediction", "kept predictions");
  if (m.frames_without_gt) {
    out << " (" << count(m.frames_without_gt, "frame", "frames") << " without GT skipped)";
  }
  out << "\n\n";
  std::string header, values, recalls;
  for (const ThresholdResult& t : m.thresholds) {
    char name[32];
    std::snprintf(name, sizeof name, "AP%s", threshold_key(t.threshold_mm).c_str());
    char cell[40];
    std::snprintf(cell, sizeof cell, "%8s", name);
    header += cell;
    values += fixed(100.0 * t.ap, 8, 2);
    recalls += fixed(100.0 * t.recall, 8, 2);
  }
  char recall_name[40];
  std::snprintf(recall_name, sizeof recall_name, "Recall@%s",
                threshold_key(m.recall_threshold_mm).c_str());
  char cell[64];
  std::snprintf(cell, sizeof cell, " | %11s | %10s", recall_name, "MPJPE(mm)");
  out << "            " << header << cell << "\n";
  out << "AP (%)      " << values << " | " << fixed(100.0 * m.recall_500mm, 11, 2) << " | "
      << fixed(m.mpjpe_mm, 10, 2) << "\n";
  out << "Recall (%)  " << recalls << "\n";
  return out.str();
}

std::string format_table(const PcpMetrics& m, Style style) {
  std::ostringstream out;
  const char* name = style == Style::kCampus ? "Campus" : "Shelf";
  out << name << "-style PCP (%): " << count(m.frames, "frame", "frames") << ", "
      << count(m.actor_pcp.size(), "actor", "actors") << ", "
      << count(m.total_gt, "actor-frame", "actor-frames");
  if (m.frames_without_predictions) {
    out << " (" << count(m.frames_without_predictions, "frame", "frames")
        << " without a kept prediction: counted as misses)";
  }
  out << "\n\n";
  char cell[64];
  std::snprintf(cell, sizeof cell, "%-12s", "");
  out << cell;
  for (std::size_t a = 0; a < m.actor_pcp.size(); ++a) {
    std::snprintf(cell, sizeof cell, " %8s", ("Actor " + std::to_string(a + 1)).c_str());
    out << cell;
  }
  std::snprintf(cell, sizeof cell, " | Average(1-%zu)", m.average_actors);
  out << cell << "\n";
  const auto& groups = pcp_bone_groups();
  auto row = [&](const std::string& label, const std::vector<double>& v) {
    std::snprintf(cell, sizeof cell, "%-12s", label.c_str());
    out << cell;
    double sum = 0.0;
    for (std::size_t a = 0; a < v.size(); ++a) {
      out << " " << fixed(100.0 * v[a], 8, 2);
      if (a < m.average_actors) sum += v[a];
    }
    out << " | " << fixed(m.average_actors ? 100.0 * sum / m.average_actors : NAN, 13, 2) << "\n";
  };
  for (std::size_t g = 0; g < groups.size(); ++g) row(groups[g].name, m.bone_person_pcp[g]);
  std::snprintf(cell, sizeof cell, "%-12s", "Total");
  out << cell;
  for (double v : m.actor_pcp) out << " " << fixed(100.0 * v, 8, 2);
  out << " | " << fixed(100.0 * m.avg_pcp, 13, 2) << "\n";
  std::snprintf(cell, sizeof cell, "\nRecall@%s mm: %.2f %% (%zu of %zu actor-frames)\n",
                threshold_key(m.recall_threshold_mm).c_str(), 100.0 * m.recall_500mm, m.match_gt,
                m.total_gt);
  out << cell;
  return out.str();
}

nlohmann::json to_json(const TrackingMetrics& m) {
  // Counts that mean nothing without ids are null rather than a misleading 0.
  auto id_count = [&](std::size_t n) {
    return m.identities ? nlohmann::json(n) : nlohmann::json(nullptr);
  };
  nlohmann::json metrics{{"mota", finite_or_null(m.mota)},
                         {"motp_mm", finite_or_null(m.motp_mm)},
                         {"idf1", finite_or_null(m.idf1)},
                         {"idp", finite_or_null(m.idp)},
                         {"idr", finite_or_null(m.idr)},
                         {"id_switches", id_count(m.id_switches)},
                         {"fragmentations", m.fragmentations},
                         {"false_positives", m.false_positives},
                         {"misses", m.misses},
                         {"gt_tracks", m.gt_tracks},
                         {"pred_tracks", id_count(m.pred_tracks)},
                         {"matches", m.matches},
                         {"frames", m.frames},
                         {"gt_persons", m.gt_persons},
                         {"pred_persons", m.pred_persons},
                         {"idtp", id_count(m.idtp)},
                         {"idfp", id_count(m.idfp)},
                         {"idfn", id_count(m.idfn)},
                         {"threshold_mm", m.threshold_mm},
                         {"predictions", m.identities ? "tracked" : "untracked"},
                         {"jitter_mm_per_frame2", finite_or_null(m.jitter_mm_per_frame2)},
                         {"jitter_triples", m.jitter_triples},
                         {"pred_accel_mm_per_frame2", finite_or_null(m.pred_accel_mm_per_frame2)},
                         {"gt_accel_mm_per_frame2", finite_or_null(m.gt_accel_mm_per_frame2)}};
  return {{"format", "tracking"}, {"metrics", metrics}};
}

std::string format_table(const TrackingMetrics& m) {
  std::ostringstream out;
  out << "Tracking evaluation (CLEAR MOT, IDF1; a match is a mean joint distance < "
      << threshold_key(m.threshold_mm) << " mm): " << count(m.frames, "frame", "frames") << ", "
      << count(m.gt_persons, "GT person", "GT persons") << " in "
      << count(m.gt_tracks, "track", "tracks") << ", "
      << count(m.pred_persons, "prediction", "predictions");
  if (m.identities) {
    out << " in " << count(m.pred_tracks, "track", "tracks");
  } else {
    out << " without ids (raw: no MOTA, id switches or IDF1)";
  }
  out << "\n\n";
  char cell[160];
  std::snprintf(cell, sizeof cell, "%9s %9s %9s %9s %9s | %6s %6s %6s %6s %7s\n", "MOTA(%)",
                "MOTP(mm)", "IDF1(%)", "IDP(%)", "IDR(%)", "IDSW", "Frag", "FP", "Miss", "Matches");
  out << cell;
  const std::string idsw = m.identities ? std::to_string(m.id_switches) : "-";
  std::snprintf(cell, sizeof cell, " | %6s %6zu %6zu %6zu %7zu\n", idsw.c_str(), m.fragmentations,
                m.false_positives, m.misses, m.matches);
  out << fixed(100.0 * m.mota, 9, 2) << " " << fixed(m.motp_mm, 9, 2) << " "
      << fixed(100.0 * m.idf1, 9, 2) << " " << fixed(100.0 * m.idp, 9, 2) << " "
      << fixed(100.0 * m.idr, 9, 2) << cell;
  out << "\nJitter (mean joint acceleration error, mm/frame^2): "
      << fixed(m.jitter_mm_per_frame2, 0, 2) << " over "
      << count(m.jitter_triples, "triple", "triples") << " (|acceleration|: predictions "
      << fixed(m.pred_accel_mm_per_frame2, 0, 2) << ", ground truth "
      << fixed(m.gt_accel_mm_per_frame2, 0, 2) << ")\n";
  return out.str();
}

nlohmann::json to_json(const PoseBreakdown& b) {
  nlohmann::json joints = nlohmann::json::array(), widths = nlohmann::json::array();
  for (double v : b.per_joint_mm) joints.push_back(finite_or_null(v));
  for (const WidthResult& w : b.widths) {
    widths.push_back({{"name", w.name},
                      {"pred_mm", finite_or_null(w.pred_mm)},
                      {"gt_mm", finite_or_null(w.gt_mm)},
                      {"ratio", finite_or_null(w.ratio)},
                      {"count", w.count}});
  }
  return {{"matched", b.matched},
          {"gt_persons", b.gt_persons},
          {"kept_rows", b.kept_rows},
          {"rows_per_gt_person", finite_or_null(b.rows_per_gt_person)},
          {"centre_error_mm", finite_or_null(b.centre_error_mm)},
          {"centred_mpjpe_mm", finite_or_null(b.centred_mpjpe_mm)},
          {"mean_offset_mm",
           {finite_or_null(b.mean_offset_mm[0]), finite_or_null(b.mean_offset_mm[1]),
            finite_or_null(b.mean_offset_mm[2])}},
          {"per_joint_mm", joints},
          {"widths", widths}};
}

std::string format_table(const PoseBreakdown& b) {
  std::ostringstream out;
  out << "\nWhere the error of the " << count(b.matched, "matched person", "matched persons")
      << " comes from:\n";
  out << "  centre (mean of the joints) " << fixed(b.centre_error_mm, 0, 1)
      << " mm off; shape, once centred, " << fixed(b.centred_mpjpe_mm, 0, 1)
      << " mm; mean offset x " << fixed(b.mean_offset_mm[0], 0, 1) << ", y "
      << fixed(b.mean_offset_mm[1], 0, 1) << ", z " << fixed(b.mean_offset_mm[2], 0, 1) << " mm\n";
  out << "  kept rows per GT person " << fixed(b.rows_per_gt_person, 0, 2) << " (" << b.kept_rows
      << " for " << b.gt_persons << ")\n";
  out << "  per joint (mm):";
  for (std::size_t j = 0; j < b.per_joint_mm.size(); ++j) {
    out << (j ? ", " : " ")
        << (b.per_joint_mm.size() == kPanoptic15Joints ? kPanoptic15JointNames[j]
                                                       : std::to_string(j))
        << " " << fixed(b.per_joint_mm[j], 0, 1);
  }
  out << "\n";
  if (!b.widths.empty()) {
    out << "  widths, predicted / true mm (ratio):";
    for (std::size_t w = 0; w < b.widths.size(); ++w) {
      const WidthResult& r = b.widths[w];
      out << (w ? ", " : " ") << r.name << " " << fixed(r.pred_mm, 0, 0) << " / "
          << fixed(r.gt_mm, 0, 0) << " (" << fixed(r.ratio, 0, 3) << ")";
    }
    out << "\n";
  }
  return out.str();
}

std::string format_sweep(const std::vector<PanopticSweepPoint>& points) {
  std::ostringstream out;
  out << "Confidence sweep (a row is kept iff score > T):\n\n";
  if (points.empty()) return out.str();
  char cell[64];
  std::snprintf(cell, sizeof cell, "%8s", "T");
  out << cell;
  for (const ThresholdResult& t : points.front().metrics.thresholds) {
    std::snprintf(cell, sizeof cell, "%8s", ("AP" + threshold_key(t.threshold_mm)).c_str());
    out << cell;
  }
  std::snprintf(cell, sizeof cell, " | %11s | %10s | %6s\n",
                ("Recall@" + threshold_key(points.front().metrics.recall_threshold_mm)).c_str(),
                "MPJPE(mm)", "kept");
  out << cell;
  for (const PanopticSweepPoint& p : points) {
    out << fixed(p.score_threshold, 8, 3);
    for (const ThresholdResult& t : p.metrics.thresholds) out << fixed(100.0 * t.ap, 8, 2);
    std::snprintf(cell, sizeof cell, " | %11.2f | ", 100.0 * p.metrics.recall_500mm);
    out << cell << fixed(p.metrics.mpjpe_mm, 10, 2);
    std::snprintf(cell, sizeof cell, " | %6zu\n", p.metrics.entries.size());
    out << cell;
  }
  return out.str();
}

std::string format_sweep(const std::vector<PcpSweepPoint>& points) {
  std::ostringstream out;
  out << "Confidence sweep, PCP (%) (a row is kept iff score > T):\n\n";
  if (points.empty()) return out.str();
  char cell[64];
  std::snprintf(cell, sizeof cell, "%8s", "T");
  out << cell;
  for (std::size_t a = 0; a < points.front().metrics.actor_pcp.size(); ++a) {
    std::snprintf(cell, sizeof cell, " %8s", ("Actor " + std::to_string(a + 1)).c_str());
    out << cell;
  }
  std::snprintf(
      cell, sizeof cell, " | %12s | %10s | %6s\n",
      ("Average(1-" + std::to_string(points.front().metrics.average_actors) + ")").c_str(),
      "Recall@500", "kept");
  out << cell;
  for (const PcpSweepPoint& p : points) {
    out << fixed(p.score_threshold, 8, 3);
    for (double v : p.metrics.actor_pcp) out << " " << fixed(100.0 * v, 8, 2);
    out << " | " << fixed(100.0 * p.metrics.avg_pcp, 12, 2) << " | "
        << fixed(100.0 * p.metrics.recall_500mm, 10, 2);
    std::snprintf(cell, sizeof cell, " | %6zu\n", p.metrics.kept_rows);
    out << cell;
  }
  return out.str();
}

}  // namespace mvpd::evaluation
