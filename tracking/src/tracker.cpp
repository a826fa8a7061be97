#include "mvpd/tracking/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mvpd/base/median.hpp"

namespace mvpd::tracking {
namespace {

constexpr double kNsPerS = 1e9;
// The time step a stamp that does not advance is given (counted in non_monotonic_stamps): the
// filters need dt > 0, and 1 ms is below any camera's frame period.
constexpr std::int64_t kMinStepNs = 1'000'000;
// Cost of a pair the gate forbids: far above any real distance (mm), small enough that sums of
// a few hundred of them keep sub-mm resolution in a double.
constexpr double kForbidden = 1e9;
// A bone's running length is the mean of its first measurements, then an average over about
// this many: long enough to ignore noise, short enough to converge after a bad start.
constexpr double kBoneWindow = 30;
// How long a joint's velocity relative to its body persists in a prediction (s): a limb's swing
// reverses within half a gait cycle (~0.5 s), so a tenth of that.
constexpr double kLimbMemory_s = 0.1;

double seconds(std::int64_t ns) {
  return static_cast<double>(ns) / kNsPerS;
}

double norm(const Vec3d& a, const Vec3d& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Weight of the new sample in an average with time constant tau after dt.
double ema_alpha(double dt_s, double tau_s) {
  return 1.0 - std::exp(-dt_s / tau_s);
}

}  // namespace

const char* to_string(TrackState state) {
  switch (state) {
    case TrackState::kTentative:
      return "tentative";
    case TrackState::kConfirmed:
      return "confirmed";
    case TrackState::kCoasting:
      return "coasting";
  }
  return "unknown";
}

Result<Tracker> Tracker::create(const TrackerOptions& options) {
  MVPD_TRY(validate(options));
  return Tracker(options);
}

Tracker::Tracker(const TrackerOptions& options)
    : options_(options),
      output_kalman_(options.kalman),
      output_filter_(options.filter == FilterType::kKalman &&
                     options.kalman.output_process_noise_mm_s2 > 0) {
  output_kalman_.process_noise_mm_s2 = options.kalman.output_process_noise_mm_s2;
  look_dims_ = options_.appearance.enabled ? 3 * options_.bones.size() : 0;
  look_scratch_.reserve(options_.bones.size());
  joint_bones_.resize(static_cast<std::size_t>(options_.num_joints));
  for (std::size_t b = 0; b < options_.bones.size(); ++b) {
    joint_bones_[options_.bones[b].first].push_back(static_cast<int>(b));
    joint_bones_[options_.bones[b].second].push_back(static_cast<int>(b));
  }
}

void Tracker::reset() {
  for (int s : order_) free_slots_.push_back(s);
  order_.clear();
  next_id_ = 1;
  have_stamp_ = false;
  last_stamp_ns_ = 0;
  stats_ = {};
  while (!out_.empty()) {
    spare_.push_back(std::move(out_.back()));
    out_.pop_back();
  }
}

const std::vector<double>* Tracker::bone_lengths(std::uint32_t id) const {
  for (int s : order_)
    if (slots_[s].id == id) return &slots_[s].bone_len;
  return nullptr;
}

bool Tracker::usable(float conf) const {
  return conf > 0 && conf >= options_.joint_confidence_threshold;
}

// ---- input ----------------------------------------------------------------------------------

void Tracker::begin_frame(std::size_t persons) {
  const std::size_t j = static_cast<std::size_t>(options_.num_joints);
  // reserve, not resize: the arrays grow as detections are added and keep their capacity.
  det_score_.clear();
  det_source_.clear();
  det_pos_.clear();
  det_conf_.clear();
  det_look_.clear();
  det_look_.reserve(persons * look_dims_);
  det_centroid_.clear();
  det_all_usable_.clear();
  det_centroid_.reserve(persons);
  det_all_usable_.reserve(persons);
  det_score_.reserve(persons);
  det_source_.reserve(persons);
  det_pos_.reserve(persons * j);
  det_conf_.reserve(persons * j);
  stats_.frames++;
  stats_.detections += persons;
}

void Tracker::add_detection(int source, float score, const Joint3* joints, const float* conf,
                            const float* appearance) {
  if (!std::isfinite(score)) {
    stats_.ignored_detections++;
    return;
  }
  const int nj = options_.num_joints;
  const std::size_t base = det_pos_.size();
  int good = 0;
  for (int j = 0; j < nj; ++j) {
    const Joint3& p = joints[j];
    float c = conf ? conf[j] : 1.0f;
    // A joint with a non-finite coordinate or confidence is unusable, not an error: the network
    // may emit NaN for a joint no view saw.
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || !std::isfinite(c))
      c = 0;
    c = std::min(c, 1.0f);
    if (!usable(c)) c = 0;
    good += c > 0;
    det_pos_.push_back({c > 0 ? p.x : 0.0, c > 0 ? p.y : 0.0, c > 0 ? p.z : 0.0});
    det_conf_.push_back(c);
  }
  if (good == 0) {  // nothing to place this person by
    det_pos_.resize(base);
    det_conf_.resize(base);
    stats_.ignored_detections++;
    return;
  }
  Vec3d c{0, 0, 0};
  for (int j = 0; j < nj; ++j)
    for (int k = 0; k < 3; ++k) c[k] += det_pos_[base + j][k] / nj;
  det_centroid_.push_back(c);
  det_all_usable_.push_back(good == nj);
  det_score_.push_back(score);
  det_source_.push_back(source);
  // A bone with any non-finite value is unseen (all three NaN), so that a distance only ever
  // checks a bone's first value.
  for (std::size_t b = 0; b < look_dims_; b += 3) {
    const bool seen = appearance && std::isfinite(appearance[b]) &&
                      std::isfinite(appearance[b + 1]) && std::isfinite(appearance[b + 2]);
    for (std::size_t k = 0; k < 3; ++k)
      det_look_.push_back(seen ? appearance[b + k] : std::numeric_limits<float>::quiet_NaN());
  }
}

const std::vector<TrackedPerson>& Tracker::update(const std::vector<Detection>& detections,
                                                  std::int64_t stamp_ns) {
  begin_frame(detections.size());
  const std::size_t nj = static_cast<std::size_t>(options_.num_joints);
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    if (d.joints_mm.size() != nj ||
        (!d.joint_confidence.empty() && d.joint_confidence.size() != nj)) {
      stats_.ignored_detections++;
      continue;
    }
    const bool look = look_dims_ > 0 && d.appearance.size() == look_dims_;
    if (look_dims_ > 0 && !d.appearance.empty() && !look) stats_.appearance_ignored++;
    add_detection(static_cast<int>(i), d.score, d.joints_mm.data(),
                  d.joint_confidence.empty() ? nullptr : d.joint_confidence.data(),
                  look ? d.appearance.data() : nullptr);
  }
  return run(stamp_ns);
}

const std::vector<TrackedPerson>& Tracker::update(const DetectionBatch& batch,
                                                  std::int64_t stamp_ns) {
  const bool readable = batch.persons == 0 || (batch.scores && batch.joints_mm);
  begin_frame(readable ? batch.persons : 0);
  if (!readable) stats_.ignored_detections += batch.persons;
  const std::size_t nj = static_cast<std::size_t>(options_.num_joints);
  const bool look = look_dims_ > 0 && batch.appearance && batch.appearance_dims == look_dims_;
  if (readable && look_dims_ > 0 && batch.appearance && !look)
    stats_.appearance_ignored += batch.persons;
  for (std::size_t i = 0; readable && i < batch.persons; ++i)
    add_detection(static_cast<int>(i), batch.scores[i], batch.joints_mm + i * nj,
                  batch.joint_confidence ? batch.joint_confidence + i * nj : nullptr,
                  look ? batch.appearance + i * look_dims_ : nullptr);
  return run(stamp_ns);
}

// ---- one frame set --------------------------------------------------------------------------

const std::vector<TrackedPerson>& Tracker::run(std::int64_t stamp_ns) {
  if (have_stamp_ && stamp_ns <= last_stamp_ns_) {
    stats_.non_monotonic_stamps++;
    stamp_ns = last_stamp_ns_ + kMinStepNs;
  }
  have_stamp_ = true;
  last_stamp_ns_ = stamp_ns;

  for (int s : order_) predict(slots_[s], stamp_ns);
  suppress_duplicates();
  associate();
  rescue_suppressed();

  // Matched tracks take their detection; the others miss.
  for (int s : order_) {
    Track& t = slots_[s];
    t.age_frames++;
    if (t.detection >= 0) update_track(t, t.detection, stamp_ns);
  }
  // Unmatched detections start tracks, unless they sit on an existing track (a duplicate the NMS
  // did not catch, or a person the gate refused: a second track would be a duplicate person).
  const std::size_t live_before = order_.size();
  for (std::size_t k = 0; k < kept_.size(); ++k) {
    const int d = kept_[k];
    if (det_track_[d] >= 0) continue;
    if (det_score_[d] < options_.new_track_min_score) continue;
    bool near_track = false;
    // Pose only, whatever the appearance says: a detection placed off its person samples the
    // colours of whatever it lands on, and would start a false second track beside him (on the
    // demo's tuning sequences, trusting the cue here tripled the false positives).
    for (std::size_t i = 0; i < live_before && options_.nms_distance_mm > 0; ++i)
      near_track = near_track || track_distance(slots_[order_[i]], d, options_.nms_distance_mm) <
                                     options_.nms_distance_mm;
    if (near_track) {
      stats_.duplicate_spawns_suppressed++;
      continue;
    }
    start_track(d, stamp_ns);
  }

  // Track life: confirmation, and deletion of tracks unseen too long or never confirmed.
  order_scratch_.clear();
  for (int s : order_) {
    Track& t = slots_[s];
    if (!t.confirmed && t.hits >= static_cast<std::uint32_t>(options_.confirm_hits)) {
      t.confirmed = true;
      stats_.tracks_confirmed++;
    }
    const double since_hit = seconds(stamp_ns - t.last_hit_ns);
    const bool expired = since_hit > options_.delete_s;
    const bool unconfirmed =
        !t.confirmed && t.age_frames >= static_cast<std::uint32_t>(options_.confirm_window);
    if (expired || unconfirmed) {
      free_slots_.push_back(s);
      stats_.tracks_deleted++;
    } else {
      order_scratch_.push_back(s);
    }
  }
  order_.swap(order_scratch_);

  publish(stamp_ns);
  return out_;
}

void Tracker::predict(Track& t, std::int64_t stamp_ns) {
  t.detection = -1;
  const bool kalman = options_.filter == FilterType::kKalman;
  // The body's velocity: the mean of the joints' velocities.
  Vec3d body{0, 0, 0};
  int n = 0;
  for (const JointTrack& j : t.joints) {
    if (!j.initialised) continue;
    const Vec3d& v = kalman ? j.kalman.velocity() : j.euro.velocity();
    for (int k = 0; k < 3; ++k) body[k] += v[k];
    ++n;
  }
  for (int k = 0; k < 3 && n; ++k) body[k] /= n;
  double cached_h = -1, own = 0;
  for (JointTrack& j : t.joints) {
    j.weight = 1;
    if (!j.initialised) continue;
    // Extrapolation stops at extrapolate_s: a track unseen longer waits where it was last
    // heading rather than walking on through walls.
    const double h = std::min(seconds(stamp_ns - j.last_ns), options_.extrapolate_s);
    // A limb swings: its velocity relative to the body decays (time constant kLimbMemory_s), so
    // over one frame a joint follows its own velocity, over a second the body's. Constant
    // velocity per joint would throw a coasting person's feet a metre ahead.
    if (h != cached_h) {  // the joints of a track usually share their last measurement time
      cached_h = h;
      own = kLimbMemory_s * (1 - std::exp(-h / kLimbMemory_s));
    }
    const Vec3d& p = kalman ? j.kalman.position() : j.euro.position();
    const Vec3d& v = kalman ? j.kalman.velocity() : j.euro.velocity();
    for (int k = 0; k < 3; ++k) j.pred[k] = p[k] + body[k] * h + (v[k] - body[k]) * own;
    // The published pose moves as the prediction does, from the output filter's position, so a
    // joint that goes unmeasured does not jump from one filter's estimate to the other's.
    if (output_filter_) {
      const Vec3d& q = j.output.position();
      for (int k = 0; k < 3; ++k) j.shown[k] = q[k] + (j.pred[k] - p[k]);
    } else {
      j.shown = j.pred;
    }
  }
  refresh_centroid(t);
}

void Tracker::refresh_centroid(Track& t) const {
  t.all_usable = true;
  t.centroid = {0, 0, 0};
  const double nj = static_cast<double>(t.joints.size());
  for (const JointTrack& j : t.joints) {
    t.all_usable = t.all_usable && j.initialised && usable(j.net_conf);
    for (int k = 0; k < 3; ++k) t.centroid[k] += j.pred[k] / nj;
  }
}

void Tracker::suppress_duplicates() {
  const int n = static_cast<int>(det_score_.size());
  det_order_.resize(n);
  det_owner_.assign(n, -1);
  for (int i = 0; i < n; ++i) det_order_[i] = i;
  // Higher score first; equal scores by input order, so the result never depends on the sort.
  std::sort(det_order_.begin(), det_order_.end(), [&](int a, int b) {
    return det_score_[a] != det_score_[b] ? det_score_[a] > det_score_[b] : a < b;
  });
  kept_.clear();
  for (int oi = 0; oi < n; ++oi) {
    const int i = det_order_[oi];
    if (det_owner_[i] != -1) continue;
    kept_.push_back(i);
    if (options_.nms_distance_mm <= 0) continue;
    for (int oj = oi + 1; oj < n; ++oj) {
      const int j = det_order_[oj];
      if (det_owner_[j] == -1 &&
          det_distance(i, j, options_.nms_distance_mm) < options_.nms_distance_mm) {
        det_owner_[j] = i;
        stats_.duplicates_suppressed++;
      }
    }
  }
  if (!options_.nms_fuse) return;
  // Fusion: the kept pose becomes the confidence-weighted mean of itself and its duplicates
  // (decided on the original poses above, so the order of fusion does not matter).
  const int nj = options_.num_joints;
  for (int i : kept_) {
    for (int jt = 0; jt < nj; ++jt) {
      const std::size_t a = static_cast<std::size_t>(i) * nj + jt;
      double w = det_conf_[a];
      Vec3d sum{det_pos_[a][0] * w, det_pos_[a][1] * w, det_pos_[a][2] * w};
      float best = det_conf_[a];
      for (int d = 0; d < n; ++d) {
        if (det_owner_[d] != i) continue;
        const std::size_t b = static_cast<std::size_t>(d) * nj + jt;
        const double c = det_conf_[b];
        if (c <= 0) continue;
        for (int k = 0; k < 3; ++k) sum[k] += det_pos_[b][k] * c;
        w += c;
        best = std::max(best, det_conf_[b]);
      }
      if (w > 0) {
        for (int k = 0; k < 3; ++k) det_pos_[a][k] = sum[k] / w;
        det_conf_[a] = best;
      }
    }
  }
}

double Tracker::det_distance(int a, int b, double limit) const {
  if (det_all_usable_[a] && det_all_usable_[b]) {
    const double bound = norm(det_centroid_[a], det_centroid_[b]);
    if (bound > limit) return bound;
  }
  const int nj = options_.num_joints;
  const std::size_t oa = static_cast<std::size_t>(a) * nj, ob = static_cast<std::size_t>(b) * nj;
  double sum = 0;
  int n = 0;
  for (int j = 0; j < nj; ++j) {
    if (det_conf_[oa + j] <= 0 || det_conf_[ob + j] <= 0) continue;
    sum += norm(det_pos_[oa + j], det_pos_[ob + j]);
    ++n;
  }
  return n ? sum / n : std::numeric_limits<double>::infinity();
}

double Tracker::track_distance(const Track& t, int det, double limit) const {
  if (t.all_usable && det_all_usable_[det]) {
    const double bound = norm(t.centroid, det_centroid_[det]);
    if (bound > limit) return bound;
  }
  const int nj = options_.num_joints;
  const std::size_t o = static_cast<std::size_t>(det) * nj;
  double sum = 0;
  int n = 0;
  for (int j = 0; j < nj; ++j) {
    const JointTrack& jt = t.joints[j];
    if (det_conf_[o + j] <= 0 || !jt.initialised || !usable(jt.net_conf)) continue;
    sum += norm(det_pos_[o + j], jt.pred);
    ++n;
  }
  return n ? sum / n : std::numeric_limits<double>::infinity();
}

double Tracker::appearance_distance(const float* a, const float* b) const {
  const std::size_t bones = look_dims_ / 3;
  look_scratch_.clear();
  for (std::size_t i = 0; i < bones; ++i) {
    const float* x = a + 3 * i;
    const float* y = b + 3 * i;
    if (!std::isfinite(x[0]) || !std::isfinite(y[0])) continue;
    const double d0 = x[0] - y[0], d1 = x[1] - y[1], d2 = x[2] - y[2];
    look_scratch_.push_back(std::sqrt(d0 * d0 + d1 * d1 + d2 * d2));
  }
  const std::size_t n = look_scratch_.size();
  if (n == 0 || n < static_cast<std::size_t>(options_.appearance.min_bones))
    return std::numeric_limits<double>::quiet_NaN();
  return median_in_place(look_scratch_.begin(), look_scratch_.end());
}

double Tracker::track_appearance(const Track& t, int det) const {
  if (look_dims_ == 0) return std::numeric_limits<double>::quiet_NaN();
  return appearance_distance(t.look.data(), &det_look_[static_cast<std::size_t>(det) * look_dims_]);
}

void Tracker::associate() {
  const int rows = static_cast<int>(order_.size()), cols = static_cast<int>(kept_.size());
  det_track_.assign(det_score_.size(), -1);
  if (rows == 0 || cols == 0) return;
  cost_.resize(static_cast<std::size_t>(rows) * cols);
  for (int r = 0; r < rows; ++r) {
    const Track& t = slots_[order_[r]];
    const double gate = gate_mm(t);
    for (int c = 0; c < cols; ++c) {
      double d = track_distance(t, kept_[c], gate);
      if (d <= gate && look_dims_ > 0) {
        // Appearance: a cost on top of the pose distance, and a gate of its own. A silent cue
        // (too few bones seen) adds nothing.
        const double look = track_appearance(t, kept_[c]);
        if (apart(look)) {
          stats_.appearance_refused++;
          d = kForbidden;
        } else if (std::isfinite(look)) {
          d += options_.appearance.weight_mm * look;
        }
      }
      cost_[static_cast<std::size_t>(r) * cols + c] = d <= gate ? d : kForbidden;
    }
  }
  // Optimal (not greedy) assignment: with people crossing, the greedy nearest pair can steal the
  // other's detection and swap their ids.
  for (auto [r, c] : solver_.solve(cost_.data(), rows, cols)) {
    if (cost_[static_cast<std::size_t>(r) * cols + c] >= kForbidden) continue;
    slots_[order_[r]].detection = kept_[c];
    det_track_[kept_[c]] = order_[r];
  }
}

void Tracker::rescue_suppressed() {
  if (options_.rescue_s <= 0) return;
  const int n = static_cast<int>(det_score_.size());
  rescue_rows_.clear();
  rescue_cols_.clear();
  for (int s : order_) {
    const Track& t = slots_[s];
    if (t.detection < 0 && t.confirmed &&
        seconds(last_stamp_ns_ - t.last_hit_ns) <= options_.rescue_s)
      rescue_rows_.push_back(s);
  }
  if (rescue_rows_.empty()) return;
  // Suppressed detections whose cluster went to a track (the person that track follows has this
  // detection's neighbour; this one may be a second person's).
  for (int d = 0; d < n; ++d) {
    const int owner = det_owner_[d];
    if (owner >= 0 && det_track_[owner] >= 0) rescue_cols_.push_back(d);
  }
  if (rescue_cols_.empty()) return;
  const int rows = static_cast<int>(rescue_rows_.size());
  const int cols = static_cast<int>(rescue_cols_.size());
  cost_.resize(static_cast<std::size_t>(rows) * cols);
  for (int r = 0; r < rows; ++r) {
    const Track& t = slots_[rescue_rows_[r]];
    const double gate = gate_mm(t);
    for (int c = 0; c < cols; ++c) {
      const int d = rescue_cols_[c];
      const Track& holder = slots_[det_track_[det_owner_[d]]];
      const double mine = track_distance(t, d, gate);
      const double theirs = track_distance(holder, d, std::numeric_limits<double>::infinity());
      const bool refused = mine <= gate && mine < theirs && apart(track_appearance(t, d));
      stats_.appearance_refused += refused;
      cost_[static_cast<std::size_t>(r) * cols + c] =
          mine <= gate && mine < theirs && !refused ? mine : kForbidden;
    }
  }
  for (auto [r, c] : solver_.solve(cost_.data(), rows, cols)) {
    if (cost_[static_cast<std::size_t>(r) * cols + c] >= kForbidden) continue;
    slots_[rescue_rows_[r]].detection = rescue_cols_[c];
    det_track_[rescue_cols_[c]] = rescue_rows_[r];
    stats_.duplicates_rescued++;
  }
}

double Tracker::gate_mm(const Track& t) const {
  return options_.gate_mm + options_.gate_growth_mm_per_s * seconds(last_stamp_ns_ - t.last_hit_ns);
}

double Tracker::coast_limit_s(const Track& t) const {
  if (options_.coast_age_ratio <= 0) return options_.coast_s;
  return std::min(options_.coast_s, options_.coast_age_ratio * seconds(t.last_hit_ns - t.first_ns));
}

// ---- track update ---------------------------------------------------------------------------

void Tracker::update_track(Track& t, int det, std::int64_t stamp_ns) {
  const int nj = options_.num_joints;
  const std::size_t o = static_cast<std::size_t>(det) * nj;
  // Bone-length consistency: a measured bone far from the track's running length blames the
  // endpoint that moved more against its prediction, which is then down-weighted.
  for (std::size_t b = 0; b < options_.bones.size(); ++b) {
    const auto [ja, jb] = options_.bones[b];
    if (det_conf_[o + ja] <= 0 || det_conf_[o + jb] <= 0) continue;
    const double len = norm(det_pos_[o + ja], det_pos_[o + jb]);
    double& mean = t.bone_len[b];
    std::uint32_t& n = t.bone_n[b];
    double sample = len;
    if (n >= static_cast<std::uint32_t>(options_.bone_warmup_hits)) {
      const double lo = mean * (1 - options_.bone_tolerance);
      const double hi = mean * (1 + options_.bone_tolerance);
      if (len < lo || len > hi) {
        JointTrack& a = t.joints[ja];
        JointTrack& c = t.joints[jb];
        const double ra = a.initialised ? norm(det_pos_[o + ja], a.pred) : 0;
        const double rc = c.initialised ? norm(det_pos_[o + jb], c.pred) : 0;
        JointTrack& blamed = ra >= rc ? a : c;
        blamed.weight = std::min(blamed.weight, options_.bone_outlier_weight);
        sample = std::clamp(len, lo, hi);  // an outlier moves the estimate only a little
      }
    }
    n++;
    mean += (sample - mean) / std::min<double>(n, kBoneWindow);
  }

  const bool kalman = options_.filter == FilterType::kKalman;
  double cached_dt = -1, a = 0;
  for (int j = 0; j < nj; ++j) {
    JointTrack& jt = t.joints[j];
    const float conf = det_conf_[o + j];
    if (conf <= 0) continue;  // not measured: keeps its state, its prediction is published
    const Vec3d& z = det_pos_[o + j];
    if (!jt.initialised) {
      jt.euro.reset(z);
      jt.kalman.reset(z, options_.kalman);
      jt.output.reset(z, output_kalman_);
      jt.initialised = true;
      jt.net_conf = conf;
      jt.agreement = 1;
      jt.last_ns = stamp_ns;
      jt.pred = z;
      jt.shown = z;
      continue;
    }
    const double dt = std::max(seconds(stamp_ns - jt.last_ns), seconds(kMinStepNs));
    const double r = norm(z, jt.pred);
    if (kalman) {
      jt.kalman.predict(dt, options_.kalman);
      jt.kalman.correct(z, conf * jt.weight, options_.kalman);
      if (output_filter_) {
        jt.output.predict(dt, output_kalman_);
        jt.output.correct(z, conf * jt.weight, output_kalman_);
      }
    } else {
      // The One Euro filter has no measurement variance: a down-weighted joint's measurement is
      // pulled towards the prediction instead.
      Vec3d zw;
      for (int k = 0; k < 3; ++k) zw[k] = jt.pred[k] + jt.weight * (z[k] - jt.pred[k]);
      jt.euro.update(zw, dt, options_.one_euro);
    }
    if (dt != cached_dt) {
      cached_dt = dt;
      a = ema_alpha(dt, options_.confidence_time_constant_s);
    }
    const double agree = std::exp(-0.5 * (r / options_.agreement_mm) * (r / options_.agreement_mm));
    jt.agreement = static_cast<float>(jt.agreement + a * (agree * jt.weight - jt.agreement));
    jt.net_conf = static_cast<float>(jt.net_conf + a * (conf - jt.net_conf));
    jt.last_ns = stamp_ns;
    jt.pred = kalman ? jt.kalman.position() : jt.euro.position();
    jt.shown = output_filter_ ? jt.output.position() : jt.pred;
  }
  // Appearance: a running mean per bone over up to `window` measurements.
  if (look_dims_ > 0) {
    const float* x = &det_look_[static_cast<std::size_t>(det) * look_dims_];
    for (std::size_t b = 0; b < look_dims_ / 3; ++b) {
      if (!std::isfinite(x[3 * b])) continue;
      std::uint32_t& n = t.look_n[b];
      if (n < options_.appearance.window) n++;
      for (int k = 0; k < 3; ++k) {
        float& m = t.look[3 * b + k];
        m = n == 1 ? x[3 * b + k] : m + (x[3 * b + k] - m) / static_cast<float>(n);
      }
    }
  }
  t.hits++;
  t.last_hit_ns = stamp_ns;
  t.score = det_score_[det];
  refresh_centroid(t);  // the spawn check compares this frame set's other detections with it
}

void Tracker::start_track(int det, std::int64_t stamp_ns) {
  int s;
  if (!free_slots_.empty()) {
    s = free_slots_.back();
    free_slots_.pop_back();
  } else {
    s = static_cast<int>(slots_.size());
    slots_.emplace_back();
  }
  Track& t = slots_[s];
  t.id = next_id_++;
  if (next_id_ == 0) next_id_ = 1;  // 0 is "untracked" on the wire; 2^32 tracks is not a run
  t.confirmed = false;
  t.hits = 0;
  t.age_frames = 1;
  t.first_ns = stamp_ns;
  t.last_hit_ns = stamp_ns;
  t.detection = det;
  t.joints.resize(static_cast<std::size_t>(options_.num_joints));
  for (JointTrack& j : t.joints) j = JointTrack{};
  t.bone_len.assign(options_.bones.size(), 0.0);
  t.bone_n.assign(options_.bones.size(), 0);
  t.look.assign(look_dims_, std::numeric_limits<float>::quiet_NaN());
  t.look_n.assign(look_dims_ / 3, 0);
  update_track(t, det, stamp_ns);
  order_.push_back(s);
  stats_.tracks_created++;
}

// ---- output ---------------------------------------------------------------------------------

void Tracker::publish(std::int64_t stamp_ns) {
  std::size_t count = 0;
  const int nj = options_.num_joints;
  for (int s : order_) {
    const Track& t = slots_[s];
    const double since_hit = seconds(stamp_ns - t.last_hit_ns);
    const bool matched = t.detection >= 0;
    const double coast_s = coast_limit_s(t);
    if (t.confirmed ? since_hit > coast_s : !options_.include_tentative) continue;
    if (count == out_.size()) {
      if (spare_.empty()) {
        out_.emplace_back();
      } else {
        out_.push_back(std::move(spare_.back()));
        spare_.pop_back();
      }
    }
    TrackedPerson& p = out_[count++];
    p.id = t.id;
    p.state = !t.confirmed ? TrackState::kTentative
                           : (matched ? TrackState::kConfirmed : TrackState::kCoasting);
    p.age_frames = t.age_frames;
    p.age_s = seconds(stamp_ns - t.first_ns);
    p.since_hit_s = since_hit;
    p.score = t.score;
    p.detection = matched ? det_source_[t.detection] : -1;
    p.joints_mm.resize(nj);
    p.joint_confidence.resize(nj);
    // A joint never measured sits at the centroid of the measured ones, with confidence 0.
    Vec3d centroid{0, 0, 0};
    int measured = 0;
    for (const JointTrack& j : t.joints) {
      if (!j.initialised) continue;
      for (int k = 0; k < 3; ++k) centroid[k] += j.shown[k];
      ++measured;
    }
    for (int k = 0; k < 3 && measured; ++k) centroid[k] /= measured;
    for (int jn = 0; jn < nj; ++jn) {
      const JointTrack& j = t.joints[jn];
      const Vec3d& q = j.initialised ? j.shown : centroid;
      p.joints_mm[jn] = {static_cast<float>(q[0]), static_cast<float>(q[1]),
                         static_cast<float>(q[2])};
      if (!j.initialised) {
        p.joint_confidence[jn] = 0;
        continue;
      }
      // Falls linearly to 0 over the track's coasting time of not being measured.
      const double stale = seconds(stamp_ns - j.last_ns);
      const double fresh = coast_s > 0 ? std::max(0.0, 1.0 - stale / coast_s) : (stale > 0 ? 0 : 1);
      p.joint_confidence[jn] = static_cast<float>(j.net_conf * j.agreement * fresh);
    }
  }
  while (out_.size() > count) {
    spare_.push_back(std::move(out_.back()));
    out_.pop_back();
  }
}

}  // namespace mvpd::tracking
