// Small builders for hand-computed evaluation cases: integer-coordinate skeletons whose
// distances are exact in double (3-4-5 triangles), so expected metrics can be derived by hand.
#pragma once

#include <vector>

#include "mvpd/evaluation/frames.hpp"

namespace mvpd_eval_test {

using mvpd::evaluation::Frame;
using mvpd::evaluation::GtPerson;
using mvpd::evaluation::Point3;
using mvpd::evaluation::PredRow;

// A 15-joint Panoptic-style person standing at (x, y): joint j at height 100 * j mm.
inline std::vector<Point3> panoptic_person(double x, double y = 0.0) {
  std::vector<Point3> joints;
  for (int j = 0; j < 15; ++j) joints.push_back({x, y + 10.0 * j, 100.0 * j});
  return joints;
}

// A standing 14-joint Shelf-order skeleton at (x, y). Limb lengths: legs 420/400 mm, forearms
// 250 mm, upper arms sqrt(100^2 + 250^2), head 200 mm (Bottom-Head to Top-Head), torso 600 mm
// (hip centre (x, y, 900) to Bottom-Head (x, y, 1500)).
inline std::vector<Point3> shelf_person(double x, double y = 0.0) {
  const double t[14][3] = {{-100, 0, 80},   {-100, 0, 500}, {-100, 0, 900}, {100, 0, 900},
                           {100, 0, 500},   {100, 0, 80},   {-300, 0, 900}, {-300, 0, 1150},
                           {-200, 0, 1400}, {200, 0, 1400}, {300, 0, 1150}, {300, 0, 900},
                           {0, 0, 1500},    {0, 0, 1700}};
  std::vector<Point3> joints;
  for (const auto& p : t) joints.push_back({x + p[0], y + p[1], p[2]});
  return joints;
}

inline std::vector<Point3> shifted(std::vector<Point3> joints, double dx, double dy, double dz) {
  for (Point3& p : joints) {
    p[0] += dx;
    p[1] += dy;
    p[2] += dz;
  }
  return joints;
}

inline GtPerson gt(std::vector<Point3> joints, int actor = -1) {
  GtPerson g;
  g.joints_mm = std::move(joints);
  g.actor = actor;
  return g;
}

inline GtPerson absent(int actor) {
  GtPerson g;
  g.actor = actor;
  return g;
}

inline PredRow pred(std::vector<Point3> joints, double score, double valid = 0.0) {
  PredRow p;
  p.joints_mm = std::move(joints);
  p.score = score;
  p.valid = valid;
  return p;
}

}  // namespace mvpd_eval_test
