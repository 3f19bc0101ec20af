// Inline kernels of the modified Butterfly predictor and the edge normal and
// frame (internal; normative in spec/03-predictor-transform.md §3–§4), so the
// synthesis loop (transform.cpp) compiles them into one pass per edge. The
// public butterfly_predict / edge_normal / edge_frame (butterfly.cpp) call the
// same kernels: one definition of the arithmetic, bit-identical everywhere.
// Binary64, the evaluation order written here, -ffp-contract=off.
#pragma once

#include <cfloat>
#include <cmath>

#include "nmc/codec/hierarchy.h"

namespace nmc {
namespace detail {

// 3/4·v + Σ s_j·r_j around an extraordinary end (butterfly.cpp: the weight table).
Vec3 extraordinary_end(const Level& level, const Vec3* P, uint32_t v, uint32_t pos);

inline Vec3 predict(const Level& level, const Vec3* P, uint32_t edge) {
  const Edge ed = level.edges[edge];
  const uint32_t Ka = level.valence(ed.a), Kc = level.valence(ed.c);
  const std::array<uint32_t, 2> pos = level.edge_ring_pos[edge];
  if (Ka == 6 && Kc == 6) {
    // ring(a) = (.., d, c, b, ..) around a, ring(c) = (.., b, a, d, ..) around c.
    const uint32_t* ra = level.ring_of(ed.a);
    const uint32_t* rc = level.ring_of(ed.c);
    const uint32_t i = pos[0], k = pos[1];
    const Vec3& A = P[ed.a];
    const Vec3& C = P[ed.c];
    const Vec3& B = P[ra[(i + 1) % 6]];
    const Vec3& D = P[ra[(i + 5) % 6]];
    const Vec3& w_ab = P[ra[(i + 2) % 6]];  // across ab
    const Vec3& w_bc = P[rc[(k + 4) % 6]];  // across bc
    const Vec3& w_cd = P[rc[(k + 2) % 6]];  // across cd
    const Vec3& w_da = P[ra[(i + 4) % 6]];  // across da
    return ((A + C) * 0.5 + (B + D) * 0.125) - ((w_ab + w_bc) + (w_cd + w_da)) * 0.0625;
  }
  if (Kc == 6) return extraordinary_end(level, P, ed.a, pos[0]);
  if (Ka == 6) return extraordinary_end(level, P, ed.c, pos[1]);
  return (extraordinary_end(level, P, ed.a, pos[0]) + extraordinary_end(level, P, ed.c, pos[1])) * 0.5;
}

inline bool usable(double squared_length) { return squared_length > 0 && squared_length <= DBL_MAX; }

// v / |v| if |v|² is positive and finite, else false.
inline bool normalized(const Vec3& v, Vec3& out) {
  const double l2 = dot(v, v);
  if (!usable(l2)) return false;
  out = v / std::sqrt(l2);
  return true;
}

// u minus its component along unit n, twice (the second pass restores
// orthogonality lost to cancellation when u is nearly parallel to n).
inline Vec3 project_out(Vec3 u, const Vec3& n) {
  u = u - n * dot(u, n);
  u = u - n * dot(u, n);
  return u;
}

inline Vec3 normal(const Level& level, const Vec3* P, uint32_t edge) {
  const Edge ed = level.edges[edge];
  const Vec3& A = P[ed.a];
  const Vec3& C = P[ed.c];
  const Vec3& B = P[level.edge_opposite[edge][0]];
  const Vec3& D = P[level.edge_opposite[edge][1]];
  const Vec3 n1 = cross(C - A, B - A);  // left face (a, c, b)
  const Vec3 n2 = cross(A - C, D - C);  // right face (c, a, d)
  Vec3 n;
  if (normalized(n1 + n2, n)) return n;
  if (normalized(n1, n)) return n;  // the two faces fold onto each other
  if (normalized(n2, n)) return n;
  return Vec3(0, 0, 1);  // both faces degenerate
}

// (c − a) zero or parallel to n: t1 from the coordinate axis least aligned
// with n (smallest |n_k|, lowest k on ties).
inline Vec3 fallback_tangent(const Vec3& n) {
  int k = 0;
  if (std::fabs(n.y) < std::fabs(n[k])) k = 1;
  if (std::fabs(n.z) < std::fabs(n[k])) k = 2;
  Vec3 axis;
  axis[k] = 1.0;
  Vec3 t1;
  if (!normalized(project_out(axis, n), t1)) t1 = Vec3(1, 0, 0);  // unreachable for unit n
  return t1;
}

inline Frame frame(const Level& level, const Vec3* P, uint32_t edge) {
  Frame fr;
  fr.n = normal(level, P, edge);
  const Edge ed = level.edges[edge];
  if (!normalized(project_out(P[ed.c] - P[ed.a], fr.n), fr.t1)) fr.t1 = fallback_tangent(fr.n);
  fr.t2 = cross(fr.n, fr.t1);
  return fr;
}

}  // namespace detail
}  // namespace nmc
