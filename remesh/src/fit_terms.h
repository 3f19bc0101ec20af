// Pieces of the least-squares fit of a normal mesh's finest levels
// (multilevel_fit.cpp): where an output face is sampled and
// along which direction a sample's distance to a triangle grows. Internal to
// nmc_remesh.
#pragma once

#include <array>

#include "nmc/codec/mesh.h"

namespace nmc::detail {

// Sample points of an output face (barycentrics): its centroid and one point
// towards each corner, each standing for a quarter of the face. The centroid
// alone was measured (session 20): nmc remesh --finest-fit RMS÷diag lower on
// all 16 development mesh/level pairs (1-6 %) and the fit on bear_loop at 5
// levels 4.3 -> 3.3 s, but the coder lost at high rates: full nmc bench,
// homer (5 levels) 15.37 -> 17.21 bpv at 75 dB, no longer smaller than
// draco-cl7 from 74.5 dB (5 -> 4 of 8 meshes smaller from 50 to 75 dB),
// though the average BD-rate went -60.7 -> -60.9 %. A centroid does not see
// offsets that cancel over a face's corners, so only the Tikhonov term and
// the input samples hold those patterns down, and they cost the finest
// coefficients bits (presumably; not traced). The three corner-ward points
// without the centroid (same benchmark, draco-cl7 only): average -60.8 %,
// homer 15.40 bpv at 75 dB, floors 0.03-0.15 dB lower on every mesh, encode
// CPU 2-4 % lower: not worth a change either.
constexpr std::array<std::array<double, 3>, 4> kFitFaceSamples = {{
    {1.0 / 3, 1.0 / 3, 1.0 / 3}, {4.0 / 6, 1.0 / 6, 1.0 / 6}, {1.0 / 6, 4.0 / 6, 1.0 / 6}, {1.0 / 6, 1.0 / 6, 4.0 / 6}}};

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
