// Parameter point -> input surface point: a uniform grid over every patch's
// reference triangle, and the nearest piece when a point falls in no piece
// (see param_overlay.h).
#include <algorithm>
#include <cmath>

#include "param_overlay.h"

namespace nmc::detail {

void build_grids(Overlay& ov) {
  ov.inverted_pieces = 0;
  const double H = std::sqrt(3.0) / 2;
  for (Patch& pa : ov.patches) {
    size_t n = pa.tris.size();
    int g = std::max(1, static_cast<int>(std::sqrt(double(n) / 2.0)));
    pa.gw = g;
    pa.gh = std::max(1, static_cast<int>(std::ceil(g * H)));
    pa.cell = 1.0 / g;
    std::vector<std::vector<uint32_t>> cells(size_t(pa.gw) * pa.gh);
    pa.piece_cell.resize(n);
    for (uint32_t t = 0; t < n; ++t) {
      const auto& T = pa.tris[t];
      Vec2 a = pa.uv[T[0]], b = pa.uv[T[1]], c = pa.uv[T[2]];
      if (signed_area2(a, b, c) <= 0) ++ov.inverted_pieces;
      double x0 = std::min({a.x, b.x, c.x}), x1 = std::max({a.x, b.x, c.x});
      double y0 = std::min({a.y, b.y, c.y}), y1 = std::max({a.y, b.y, c.y});
      int i0 = std::clamp(int(std::floor(x0 / pa.cell)), 0, pa.gw - 1);
      int i1 = std::clamp(int(std::floor(x1 / pa.cell)), 0, pa.gw - 1);
      int j0 = std::clamp(int(std::floor(y0 / pa.cell)), 0, pa.gh - 1);
      int j1 = std::clamp(int(std::floor(y1 / pa.cell)), 0, pa.gh - 1);
      pa.piece_cell[t] = {i0, j0};
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) cells[size_t(j) * pa.gw + i].push_back(t);
    }
    pa.cell_start.assign(cells.size() + 1, 0);
    pa.cell_items.clear();
    for (size_t k = 0; k < cells.size(); ++k) {
      pa.cell_start[k] = static_cast<uint32_t>(pa.cell_items.size());
      pa.cell_items.insert(pa.cell_items.end(), cells[k].begin(), cells[k].end());
    }
    pa.cell_start[cells.size()] = static_cast<uint32_t>(pa.cell_items.size());
  }
}

namespace {

// Closest point of triangle (a, b, c) to p, as barycentrics; returns distance².
double closest_bary(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c, double bary[3]) {
  double l[3];
  if (barycentric2(p, a, b, c, l) && l[0] >= 0 && l[1] >= 0 && l[2] >= 0) {
    for (int i = 0; i < 3; ++i) bary[i] = l[i];
    return 0;
  }
  const Vec2 v[3] = {a, b, c};
  double best = INFINITY;
  for (int i = 0; i < 3; ++i) {
    const Vec2 &s = v[i], &e = v[(i + 1) % 3];
    Vec2 d = e - s;
    double L = dot2(d, d);
    double t = L > 0 ? std::clamp(dot2(p - s, d) / L, 0.0, 1.0) : 0.0;
    Vec2 q = s + d * t;
    double dd = dot2(p - q, p - q);
    if (dd < best) {
      best = dd;
      bary[0] = bary[1] = bary[2] = 0;
      bary[i] = 1 - t;
      bary[(i + 1) % 3] = t;
    }
  }
  return best;
}

}  // namespace

SurfaceHit locate(const Overlay& ov, uint32_t f, const Vec2& uv) {
  const Patch& pa = ov.patches[f];
  SurfaceHit hit;
  hit.face = f;
  if (pa.tris.empty()) {
    // No input piece inside the face (a base face of no input area): the
    // point of the base triangle itself (the base domain's positions, before
    // stage 3 moves any vertex), not the origin.
    const TriMesh& base = ov.charts->base();
    const Face& B = base.faces[f];
    double b[3];
    const auto& R = reference_corners();
    barycentric2(uv, R[0], R[1], R[2], b);
    hit.point = base.points[B[0]] * b[0] + base.points[B[1]] * b[1] + base.points[B[2]] * b[2];
    return hit;
  }
  int ci = std::clamp(int(std::floor(uv.x / pa.cell)), 0, pa.gw - 1);
  int cj = std::clamp(int(std::floor(uv.y / pa.cell)), 0, pa.gh - 1);
  double best = INFINITY;
  double bary[3];
  auto scan = [&](uint32_t t) {
    const auto& T = pa.tris[t];
    double d = closest_bary(uv, pa.uv[T[0]], pa.uv[T[1]], pa.uv[T[2]], bary);
    if (d < best) {
      best = d;
      hit.tri = t;
      for (int i = 0; i < 3; ++i) hit.bary[i] = bary[i];
    }
  };
  const int rmax = std::max(pa.gw, pa.gh);
  for (int r = 0; r <= rmax && !(best <= 1e-24); ++r) {
    for (int j = cj - r; j <= cj + r; ++j)
      for (int i = ci - r; i <= ci + r; ++i) {
        if (i < 0 || j < 0 || i >= pa.gw || j >= pa.gh) continue;
        if (std::max(std::abs(i - ci), std::abs(j - cj)) != r) continue;
        size_t k = size_t(j) * pa.gw + i;
        for (uint32_t m = pa.cell_start[k]; m < pa.cell_start[k + 1]; ++m) scan(pa.cell_items[m]);
      }
    // A candidate at distance d may be beaten by one r+1 cells away only if d > r·cell.
    if (best < INFINITY && std::sqrt(best) <= r * pa.cell) break;
  }
  hit.inside = best <= 1e-24;
  const auto& T = pa.tris[hit.tri];
  hit.point = pa.pos[T[0]] * hit.bary[0] + pa.pos[T[1]] * hit.bary[1] + pa.pos[T[2]] * hit.bary[2];
  return hit;
}

SurfaceHit surface_point(const Overlay& ov, const BaryPoint& p) {
  const auto& R = reference_corners();
  Vec2 uv = R[0] * p.b[0] + R[1] * p.b[1] + R[2] * p.b[2];
  return locate(ov, p.face, uv);
}

}  // namespace nmc::detail
