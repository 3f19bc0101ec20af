// Pieces of the least-squares fit of a normal mesh's finest levels
// (multilevel_fit.cpp): where an output face is sampled and
// along which direction a sample's distance to a triangle grows. Internal to
// nmc_remesh.
#pragma once

#include <array>

#include "nmc/codec/mesh.h"

namespace nmc::detail {

// Sample points of an output face (barycentrics), each standing for an equal
// share of it: the centroid alone. The finest faces are smaller than the
// input's wherever the fit matters, and the input-to-output term samples
// every input vertex and centroid, so more points a face buy nothing.
// Measured (session 20) against the centroid and one point towards each
// corner, 1 outer iteration: nmc remesh RMS÷diag lower on all 16 development
// mesh/level pairs (bunny00 4 levels 8.20e-5 -> 7.72e-5, camel 5 levels
// 8.83e-5 -> 8.67e-5), Hausdorff never higher, flipped faces and
// intersecting pairs within ±4 (armadillo 5 levels 34 -> 37 flipped, 140 ->
// 136 pairs); nmc bench knot1, femur, elephant, camel: floors +0.05 to +0.13
// dB, BD-rate vs draco-cl7 within 0.1 point (knot1 -55.9 -> -55.8 %,
// elephant -37.6 -> -37.7 %), encode CPU 5-12 % lower; the fit on bear_loop
// at 5 levels 2.7 -> 2.2 s wall.
constexpr std::array<std::array<double, 3>, 1> kFitFaceSamples = {{{1.0 / 3, 1.0 / 3, 1.0 / 3}}};

// A face must keep cos(60°) of its pre-fit orientation.
constexpr double kFitMinTurnCos = 0.5;
// Passes of FinestFitOptions::no_new_intersections.
constexpr int kFitIntersectionPasses = 3;

inline Vec3 unit_or_zero(const Vec3& v) {
  const double n = norm(v);
  return n > 0 ? v / n : Vec3();
}

inline Vec3 face_cross(const std::vector<Vec3>& p, const Face& f) {
  return cross(p[f[1]] - p[f[0]], p[f[2]] - p[f[0]]);
}

// Barycentrics below this count as on the triangle's boundary.
constexpr double kInsideBary = 1e-9;

// The direction along which the distance from y to its closest point q of a
// triangle grows: the triangle's unit normal `n` where q is inside it
// (point-to-plane), else from q towards y (q on an edge or a corner, as at an
// input crease, where the plane of either face would understate the distance).
inline Vec3 distance_direction(const Vec3& y, const Vec3& q, const double bary[3], const Vec3& n) {
  const bool inside = bary[0] > kInsideBary && bary[1] > kInsideBary && bary[2] > kInsideBary;
  if (inside) return n;
  const Vec3 u = unit_or_zero(y - q);
  if (u == Vec3()) return n;
  return dot(u, n) < 0 ? -u : u;  // signed like the normal, so both kinds of residual agree in sign
}

}  // namespace nmc::detail
