// Orientation of an input triangle in the parameter domain of a MAPS level
// (Lee et al., "MAPS", SIGGRAPH 1998; stage 1 of Guskov et al., "Normal
// Meshes", SIGGRAPH 2000, §3). One definition serves both the per-collapse
// refusal (maps_module.hh) and the final check (param_check.cpp), so a
// triangle the simplification kept unflipped is counted unflipped:
//   1. all three points in one level face: that face's affine chart;
//   2. in the two faces beside an edge: those faces unfolded isometrically;
//   3. in faces around a common level vertex c: the shortest run of faces
//      around c that holds them, unfolded isometrically (every such c must
//      give a positive area);
//   otherwise no chart (0).
// Each chart depends only on the faces it unfolds, so a collapse elsewhere
// cannot change the result.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "maps_geometry.h"

namespace nmc::maps {

// A point of a level: barycentrics b on the vertex triple tri (a face of the
// level, in its orientation), or a level vertex (tri[0] == tri[1] == tri[2],
// b = {1, 0, 0}).
struct TriplePoint {
  std::array<uint32_t, 3> tri{};
  std::array<double, 3> b{};
  bool is_vertex() const { return tri[0] == tri[1]; }
};

// p's barycentrics on triple F; false unless every vertex of p with a
// non-zero coordinate is a corner of F.
inline bool on_triple(const TriplePoint& p, const std::array<uint32_t, 3>& F, double out[3]) {
  out[0] = out[1] = out[2] = 0;
  for (int j = 0; j < 3; ++j) {
    if (p.b[j] == 0) continue;
    int k = 0;
    while (k < 3 && F[k] != p.tri[j]) ++k;
    if (k == 3) return false;
    out[k] += p.b[j];
  }
  return true;
}

inline bool contains(const uint32_t* a, int n, uint32_t v) {
  for (int i = 0; i < n; ++i)
    if (a[i] == v) return true;
  return false;
}

// Whether on_triple(p, {a, b, c}, ...) succeeds, without the coordinates.
inline bool held_by(const TriplePoint& p, uint32_t a, uint32_t b, uint32_t c) {
  for (int j = 0; j < 3; ++j)
    if (p.b[j] != 0 && p.tri[j] != a && p.tri[j] != b && p.tri[j] != c) return false;
  return true;
}

// The 1-ring of a level vertex c as orientation_in_level reads it: the
// neighbours counter-clockwise (faces (c, nb[k], nb[k+1])) and, measured on
// first use, the edge lengths and the angles between consecutive edges.
// Callers keep these across triangles (a collapse check asks for the same
// few rings many times).
struct LevelRing {
  static double angle_between(const Vec3& e0, const Vec3& e) { return std::atan2(norm(cross(e0, e)), dot(e0, e)); }
  std::vector<uint32_t> nb;
  std::vector<double> radius;  // |nb[k] − c|
  std::vector<double> theta;   // angle between nb[k] − c and nb[k+1] − c, radians
  bool measured = false;
  // Optional: a ring of the same centre (the ring before a collapse, for
  // the ring after it) whose measurements, if it has them, are copied for
  // the neighbours and consecutive pairs it shares: the same values (the
  // same operations on the same positions), computed once.
  const LevelRing* like = nullptr;
  template <class Pos>
  void measure(const Vec3& C, Pos&& pos) {
    const size_t K = nb.size();
    radius.resize(K);
    theta.resize(K);
    const LevelRing* L = like && like->measured ? like : nullptr;
    const size_t KL = L ? L->nb.size() : 0;
    size_t j = 0;  // L's index of nb[k] (guessed: the rings differ in a few places)
    for (size_t k = 0; k < K; ++k) {
      bool in_l = false;
      if (L) {
        if (L->nb[j] != nb[k])
          for (size_t i = 0; i < KL && !in_l; ++i)
            if (L->nb[i] == nb[k]) j = i, in_l = true;
        in_l = L->nb[j] == nb[k];
      }
      if (in_l) {
        radius[k] = L->radius[j];
        const size_t j1 = j + 1 < KL ? j + 1 : 0;
        if (L->nb[j1] == nb[(k + 1) % K]) theta[k] = L->theta[j];
        else theta[k] = angle_between(pos(nb[k]) - C, pos(nb[(k + 1) % K]) - C);
        j = j1;
        continue;
      }
      radius[k] = norm(pos(nb[k]) - C);
      theta[k] = angle_between(pos(nb[k]) - C, pos(nb[(k + 1) % K]) - C);
    }
    unfold_n.assign(K, 0);
    unfold_phi.assign(K, 0.0);
    unfold_at.resize(K * (K + 1));
    measured = true;
  }
  // The faces s, s+1, ... around c unfolded isometrically, c at the origin
  // and nb[s] on +x: at[j] = image of nb[(s + j) % K], j = 0..len (len ≤ K).
  // Kept per start s (a check unfolds the same run for many triangles); the
  // same operations in the same order as computing them afresh.
  const P2* unfolded(size_t s, size_t len) {
    const size_t K = nb.size();
    P2* at = &unfold_at[s * (K + 1)];
    double phi = unfold_phi[s];
    for (size_t j = unfold_n[s]; j <= len; ++j) {
      if (j) phi += theta[(s + j - 1) % K];
      const double r = radius[(s + j) % K];
      at[j] = P2{r * std::cos(phi), r * std::sin(phi)};
    }
    if (len + 1 > unfold_n[s]) unfold_n[s] = uint32_t(len + 1), unfold_phi[s] = phi;
    return at;
  }

 private:
  std::vector<uint32_t> unfold_n;   // per start: entries of unfold_at computed
  std::vector<double> unfold_phi;   // per start: the angle of the last one
  std::vector<P2> unfold_at;        // K + 1 entries per start
};

// Rules 1–2 of orientation_in_level: their answer, or 0 if neither applies
// (they see only the points and the positions, no rings).
template <class Pos>
int orientation_in_faces(const TriplePoint P[3], Pos&& pos) {
  auto sign = [](double area) { return area > 0 ? 1 : -1; };
  // 1. One face.
  for (int f = 0; f < 3; ++f) {
    if (P[f].is_vertex()) continue;
    const auto& F = P[f].tri;
    if (!held_by(P[0], F[0], F[1], F[2]) || !held_by(P[1], F[0], F[1], F[2]) || !held_by(P[2], F[0], F[1], F[2]))
      continue;
    double c[3][3];
    for (int i = 0; i < 3; ++i) on_triple(P[i], F, c[i]);
    return sign(orient2(P2{c[0][1], c[0][2]}, P2{c[1][1], c[1][2]}, P2{c[2][1], c[2][2]}));
  }
  // 2. Two faces beside an edge: F = (u, w, x), G = (w, u, y).
  for (int f = 0; f < 3; ++f)
    for (int g = 0; g < 3; ++g) {
      const auto& F = P[f].tri;
      const auto& G = P[g].tri;
      if (P[f].is_vertex() || P[g].is_vertex()) continue;
      // A pair without an edge of F reversed in G is passed over below:
      // skipped at once if fewer than two of F's corners are in G, or if G
      // is F with three distinct corners (no edge of a triangle is reversed
      // in itself).
      if (int(contains(G.data(), 3, F[0])) + int(contains(G.data(), 3, F[1])) + int(contains(G.data(), 3, F[2])) < 2)
        continue;
      if (F == G && F[0] != F[1] && F[1] != F[2] && F[0] != F[2]) continue;
      for (int e = 0; e < 3; ++e) {
        const uint32_t u = F[e], w = F[(e + 1) % 3], x = F[(e + 2) % 3];
        int ge = -1;
        for (int k = 0; k < 3; ++k)
          if (G[k] == w && G[(k + 1) % 3] == u) ge = k;
        if (ge < 0) continue;
        const uint32_t y = G[(ge + 2) % 3];
        const Vec3 U = pos(u), uw = pos(w) - U;
        const double l2 = squared_norm(uw);
        if (!(l2 > 0)) return -1;
        // Every point in F or G (checked before the chart is computed).
        bool all = true;
        for (int i = 0; i < 3 && all; ++i) all = held_by(P[i], u, w, x) || held_by(P[i], u, w, y);
        if (!all) continue;
        const Vec3 ux = pos(x) - U, uy = pos(y) - U;
        const P2 Z[4] = {P2{0, 0}, P2{1, 0}, P2{dot(ux, uw) / l2, norm(cross(uw, ux)) / l2},
                         P2{dot(uy, uw) / l2, -norm(cross(uw, uy)) / l2}};
        const std::array<uint32_t, 3> Fq = {u, w, x}, Gq = {u, w, y};
        P2 z[3];
        bool ok = true;
        for (int i = 0; i < 3 && ok; ++i) {
          double c[3];
          if (on_triple(P[i], Fq, c)) z[i] = c[0] * Z[0] + c[1] * Z[1] + c[2] * Z[2];
          else if (on_triple(P[i], Gq, c)) z[i] = c[0] * Z[0] + c[1] * Z[1] + c[2] * Z[3];
          else ok = false;
        }
        if (ok) return sign(orient2(z[0], z[1], z[2]));
      }
    }
  return 0;
}

// Rule 3's candidates: the corners of the points, each once, in order of
// first mention; returns how many (at most 9).
inline int vertex_chart_candidates(const TriplePoint P[3], uint32_t cand[9]) {
  int nc = 0;
  for (int i = 0; i < 3; ++i)
    for (uint32_t c : P[i].tri)
      if (!contains(cand, nc, c)) cand[nc++] = c;
  return nc;
}

// Whether the points can lie in faces around c: a point inside a face (no
// zero coordinate) does only if c is one of its corners.
inline bool vertex_chart_possible(const TriplePoint P[3], uint32_t c) {
  for (int i = 0; i < 3; ++i)
    if (P[i].b[0] > 0 && P[i].b[1] > 0 && P[i].b[2] > 0 && P[i].tri[0] != c && P[i].tri[1] != c && P[i].tri[2] != c)
      return false;
  return true;
}

// Rule 3 around one candidate c with ring R (nullptr: unknown): −1 flipped
// or degenerate, +1 counter-clockwise, 0 if c does not chart the points.
// Depends only on the points, c's ring and the positions, so callers may
// keep it while those do not change (maps_module.hh's flips_ok).
template <class Pos>
int orientation_at_vertex(const TriplePoint P[3], uint32_t c, LevelRing* R, Pos&& pos, bool id_ties = true) {
  auto sign = [](double area) { return area > 0 ? 1 : -1; };
  if (!R || R->nb.size() < 3) return 0;
  const std::vector<uint32_t>& nb = R->nb;
  const size_t K = nb.size();
  // Faces around c that hold each point (an edge point: two; c itself: all),
  // increasing: holds[i][0 .. nh[i]).
  static thread_local std::vector<uint32_t> hold_buf[3];
  const uint32_t* holds[3];
  size_t nh[3];
  for (int i = 0; i < 3; ++i) {
    if (hold_buf[i].size() < K) hold_buf[i].resize(K);
    uint32_t* H = hold_buf[i].data();
    size_t n = 0;
    // held_by(P[i], c, nb[k], nb[k+1]): its vertices other than c (with a
    // non-zero coordinate) are among nb[k], nb[k+1].
    uint32_t x[3];
    int nx = 0;
    for (int j = 0; j < 3; ++j)
      if (P[i].b[j] != 0 && P[i].tri[j] != c && !contains(x, nx, P[i].tri[j])) x[nx++] = P[i].tri[j];
    if (nx == 0) {
      for (size_t k = 0; k < K; ++k) H[n++] = uint32_t(k);
    } else if (nx == 1) {
      for (size_t k = 0; k < K; ++k)
        if (nb[k] == x[0] || nb[k + 1 < K ? k + 1 : 0] == x[0]) H[n++] = uint32_t(k);
    } else if (nx == 2) {
      for (size_t k = 0; k < K; ++k) {
        const uint32_t a = nb[k], b = nb[k + 1 < K ? k + 1 : 0];
        if ((a == x[0] && b == x[1]) || (a == x[1] && b == x[0])) H[n++] = uint32_t(k);
      }
    }
    holds[i] = H;
    nh[i] = n;
    if (n == 0) return 0;
  }
  // Shortest run of faces s, s+1, ..., s+len-1 meeting every point's faces.
  // holds[i] is increasing, so the nearest face at or after s (cyclically)
  // is the first one ≥ s, else the first one: next[i] walks along with s.
  // Only a start in some point's faces can be shortest: from any other
  // start the run one face later is shorter by one (with at least one
  // point not c itself; otherwise every start is). So the starts asked are
  // those, in increasing order: the same shortest runs, the same ties.
  uint32_t starts[24];
  size_t n_starts = 0;
  bool every = nh[0] == K && nh[1] == K && nh[2] == K;
  for (int i = 0; i < 3 && !every; ++i) {
    if (nh[i] == K) continue;
    if (n_starts + nh[i] > 24) {  // many faces per point: ask every start
      every = true;
      break;
    }
    for (size_t j = 0; j < nh[i]; ++j) {  // insert holds[i][j], kept increasing and distinct
      const uint32_t k = holds[i][j];
      size_t at = n_starts;
      while (at > 0 && starts[at - 1] > k) --at;
      if (at > 0 && starts[at - 1] == k) continue;
      for (size_t m = n_starts; m > at; --m) starts[m] = starts[m - 1];
      starts[at] = k;
      ++n_starts;
    }
  }
  const size_t n_asked = every ? K : n_starts;
  size_t best_s = 0, best_len = K + 1;
  size_t next[3] = {0, 0, 0};
  for (size_t a = 0; a < n_asked; ++a) {
    const size_t s = every ? a : starts[a];
    size_t len = 1;
    for (int i = 0; i < 3; ++i) {
      const uint32_t* H = holds[i];
      const size_t n = nh[i];
      if (n == K) continue;  // c itself
      while (next[i] < n && H[next[i]] < s) ++next[i];
      const size_t reach = next[i] < n ? H[next[i]] - s : H[0] + K - s;
      len = std::max(len, reach + 1);
    }
    // Ties go to the run starting at the least vertex id, not the first
    // in ring order: the level (OpenMesh) and the base (param_check) start
    // their rings at different neighbours, and ids keep their order there.
    if (len < best_len || (id_ties && len == best_len && nb[s] < nb[best_s])) best_len = len, best_s = s;
  }
  best_len = std::max<size_t>(best_len, 1);
  // Unfold faces best_s .. best_s+len-1 around c: c at the origin, the
  // true edge lengths and angles.
  if (!R->measured) R->measure(pos(c), pos);
  for (size_t j = 0; j <= best_len; ++j)
    if (!(R->radius[(best_s + j) % K] > 0)) return -1;
  const P2* at = R->unfolded(best_s, best_len);
  P2 z[3];
  for (int i = 0; i < 3; ++i) {
    bool found = false;
    for (size_t j = 0; j < best_len && !found; ++j) {
      double b[3];
      const size_t k = (best_s + j) % K;
      if (!on_triple(P[i], {c, nb[k], nb[(k + 1) % K]}, b)) continue;
      z[i] = b[1] * at[j] + b[2] * at[j + 1];
      found = true;
    }
    if (!found) return 0;
  }
  return sign(orient2(z[0], z[1], z[2]));
}

// Rule 3 of orientation_in_level (for points rules 1–2 do not chart): −1 if
// any candidate gives −1, else +1 if any gives +1, else 0 (so the answer
// does not depend on the order the candidates are asked in).
template <class Pos, class Ring>
int orientation_around_vertex(const TriplePoint P[3], Pos&& pos, Ring&& ring, bool id_ties = true) {
  uint32_t cand[9];
  const int nc = vertex_chart_candidates(P, cand);
  int result = 0;
  for (int ic = 0; ic < nc; ++ic) {
    const uint32_t c = cand[ic];
    if (!vertex_chart_possible(P, c)) continue;
    const int o = orientation_at_vertex(P, c, ring(c), pos, id_ties);
    if (o < 0) return -1;
    if (o > 0) result = 1;
  }
  return result;
}

// +1 counter-clockwise, −1 flipped or degenerate, 0 no chart. pos(v): 3D
// position of level vertex v. ring(c): the LevelRing of level vertex c, or
// nullptr if c is unknown. id_ties: equally short runs are told apart by
// the least vertex id at their start (the same for every ring start);
// false: the first in ring order (what the simplification used up to
// session 5, BaseDomainOptions::id_ties).
template <class Pos, class Ring>
int orientation_in_level(const TriplePoint P[3], Pos&& pos, Ring&& ring, bool id_ties = true) {
  const int o = orientation_in_faces(P, pos);
  return o != 0 ? o : orientation_around_vertex(P, pos, ring, id_ties);
}

}  // namespace nmc::maps
