#include "mvpd/calibration/solve/compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace mvpd::calib {
namespace {

cv::Matx33d mat(const Mat3& m) {
  cv::Matx33d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m[i][j];
  return r;
}
cv::Vec3d vec(const Vec3& v) {
  return {v[0], v[1], v[2]};
}
double angle_deg(const cv::Matx33d& d) {
  const double c = std::clamp((cv::trace(d) - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180 / M_PI;
}

}  // namespace

Result<RigAgreement> compare_rigs(const std::vector<Camera>& reference,
                                  const std::vector<Camera>& solved, bool align) {
  if (reference.empty()) return make_error(ErrorCode::kInvalidInput, "the reference has no camera");
  std::vector<const Camera*> match;
  for (const Camera& r : reference) {
    const Camera* m = nullptr;
    for (const Camera& s : solved)
      if (s.name == r.name) m = &s;
    if (m == nullptr)
      return make_error(ErrorCode::kInvalidInput,
                        "the solved rig has no camera '" + r.name + "' of the reference");
    if (m->width != r.width || m->height != r.height)
      return make_error(ErrorCode::kInvalidInput,
                        "camera '" + r.name + "' is " + std::to_string(m->width) + "x" +
                            std::to_string(m->height) + " in the solved rig but " +
                            std::to_string(r.width) + "x" + std::to_string(r.height) +
                            " in the reference");
    match.push_back(m);
  }
  const std::size_t n = reference.size();
  cv::Matx33d Ralign = cv::Matx33d::eye();
  cv::Vec3d talign(0, 0, 0);
  if (align) {
    cv::Vec3d mt(0, 0, 0), ms(0, 0, 0);
    cv::Matx33d sum = cv::Matx33d::zeros();
    for (std::size_t i = 0; i < n; ++i) {
      mt += vec(reference[i].center());
      ms += vec(match[i]->center());
      sum += mat(reference[i].R).t() * mat(match[i]->R);  // X_ref = this * X_solved, per camera
    }
    mt /= static_cast<double>(n);
    ms /= static_cast<double>(n);
    cv::Mat w, U, Vt;
    cv::SVD::compute(cv::Mat(sum), w, U, Vt);
    const cv::Matx33d Um(U), Vtm(Vt);
    cv::Matx33d D = cv::Matx33d::eye();
    if (cv::determinant(Um * Vtm) < 0) D(2, 2) = -1;
    Ralign = Um * D * Vtm;
    talign = mt - Ralign * ms;
  }
  RigAgreement a;
  a.aligned = align;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) a.R[i][j] = Ralign(i, j);
    a.t[i] = talign[i];
  }
  a.alignment_deg = angle_deg(Ralign);
  a.alignment_mm = cv::norm(talign);
  for (std::size_t i = 0; i < n; ++i) {
    const Camera& r = reference[i];
    const Camera& s = *match[i];
    CameraAgreement c;
    c.name = r.name;
    c.centre_mm = cv::norm(Ralign * vec(s.center()) + talign - vec(r.center()));
    // The solved camera's orientation in the reference world: R_s Ralign^T.
    c.rotation_deg = angle_deg(mat(s.R) * Ralign.t() * mat(r.R).t());
    c.focal_rel = std::max(std::abs(s.fx() - r.fx()) / r.fx(), std::abs(s.fy() - r.fy()) / r.fy());
    c.principal_px = std::hypot(s.cx() - r.cx(), s.cy() - r.cy());
    a.centre_mm = std::max(a.centre_mm, c.centre_mm);
    a.rotation_deg = std::max(a.rotation_deg, c.rotation_deg);
    a.focal_rel = std::max(a.focal_rel, c.focal_rel);
    a.principal_px = std::max(a.principal_px, c.principal_px);
    a.cameras.push_back(c);
  }
  return a;
}

std::vector<Camera> apply_alignment(const std::vector<Camera>& solved, const RigAgreement& a) {
  std::vector<Camera> out = solved;
  const cv::Matx33d Ra = mat(a.R);
  const cv::Vec3d ta = vec(a.t);
  for (Camera& c : out) {
    const cv::Matx33d R = mat(c.R) * Ra.t();
    const cv::Vec3d t = vec(c.t) - R * ta;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) c.R[i][j] = R(i, j);
      c.t[i] = t[i];
    }
  }
  return out;
}

std::string agreement_summary(const RigAgreement& a) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-12s %10s %10s %10s %12s\n", "camera", "centre mm", "rot deg",
                "focal %", "principal px");
  out += line;
  for (const CameraAgreement& c : a.cameras) {
    std::snprintf(line, sizeof line, "%-12s %10.3f %10.4f %10.4f %12.3f\n", c.name.c_str(),
                  c.centre_mm, c.rotation_deg, 100 * c.focal_rel, c.principal_px);
    out += line;
  }
  std::snprintf(line, sizeof line, "%-12s %10.3f %10.4f %10.4f %12.3f\n", "worst", a.centre_mm,
                a.rotation_deg, 100 * a.focal_rel, a.principal_px);
  out += line;
  if (a.aligned) {
    std::snprintf(line, sizeof line,
                  "after the best rigid alignment (%.4f deg, %.3f mm from the solved world)\n",
                  a.alignment_deg, a.alignment_mm);
  } else {
    std::snprintf(line, sizeof line, "in the reference world as solved (no alignment)\n");
  }
  out += line;
  return out;
}

std::string agreement_json(const RigAgreement& a) {
  nlohmann::json j;
  j["aligned"] = a.aligned;
  j["alignment"] = {{"deg", a.alignment_deg}, {"mm", a.alignment_mm}};
  j["worst"] = {{"centre_mm", a.centre_mm},
                {"rotation_deg", a.rotation_deg},
                {"focal_rel", a.focal_rel},
                {"principal_px", a.principal_px}};
  j["cameras"] = nlohmann::json::array();
  for (const CameraAgreement& c : a.cameras)
    j["cameras"].push_back({{"name", c.name},
                            {"centre_mm", c.centre_mm},
                            {"rotation_deg", c.rotation_deg},
                            {"focal_rel", c.focal_rel},
                            {"principal_px", c.principal_px}});
  return j.dump(2) + "\n";
}

}  // namespace mvpd::calib
