// Stage 7's re-solve of the patch parameterizations (Guskov et al., "Normal
// Meshes", SIGGRAPH 2000, §3 stage 7; design algorithm.md §8); see
// patch_resolve.h.
#include "patch_resolve.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "floater.h"
#include "parallel_for.h"
#include "piercing.h"

namespace nmc::detail {
namespace {

constexpr double kInsideTol = 1e-12;  // barycentric slack when locating a vertex in a child face
constexpr double kChartTol = 1e-7;    // from_chart tolerance, chart units (as piercing's midpoint)

struct Child {
  bool valid = false;
  Vec2 src[3], dst[3];  // corners in the base face's chart: current and re-solved
  Vec2 lo, hi;          // box of src
};

}  // namespace

std::vector<BaryPoint> overlay_vertex_params(const Overlay& ov) {
  std::vector<BaryPoint> p = ov.param;
  for (uint32_t f = 0; f < ov.patches.size(); ++f) {
    const Patch& pa = ov.patches[f];
    for (size_t i = 0; i < pa.uv.size(); ++i) {
      const uint32_t v = pa.input_vertex[i];
      if (v == UINT32_MAX || pa.on_boundary[i] || v >= p.size()) continue;
      if (auto b = ov.charts->from_chart(f, pa.uv[i], kChartTol)) p[v] = *b;
    }
  }
  return p;
}

namespace {

// The boundary condition by arc length: the points of every base edge's
// curve (shared by the two patches beside it, one key each) are spread along
// the edge by their 3D distance along the curve, each half (corner to the
// point at the edge's midpoint, the new vertex's) onto its half of the edge.
void arc_length_boundary(Overlay& ov, const BaseCharts& charts) {
  const TriMesh& base = charts.base();
  struct Point {
    uint64_t key;
    double t;
    Vec3 pos;
  };
  std::vector<std::vector<Point>> on_edge;  // per (lo, hi) base edge, in first-seen order
  std::vector<std::pair<uint64_t, uint32_t>> edge_index;
  auto edge_of = [&](uint32_t a, uint32_t b) {
    const uint64_t k = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
    auto it = std::lower_bound(edge_index.begin(), edge_index.end(), std::make_pair(k, 0u));
    return (it != edge_index.end() && it->first == k) ? it->second : UINT32_MAX;
  };
  for (const Face& F : base.faces)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = F[k], b = F[(k + 1) % 3];
      if (a < b) edge_index.emplace_back((uint64_t(a) << 32) | b, 0);
    }
  std::sort(edge_index.begin(), edge_index.end());
  for (uint32_t i = 0; i < edge_index.size(); ++i) edge_index[i].second = i;
  on_edge.resize(edge_index.size());
  const auto& R = reference_corners();
  // A boundary point of patch f off the corners lies on the edge opposite its zero barycentric.
  auto edge_point = [&](const Vec2& uv, int* k_out, double* t_out) {
    double b[3];
    barycentric2(uv, R[0], R[1], R[2], b);
    int zero = 0;
    for (int k = 1; k < 3; ++k)
      if (std::fabs(b[k]) < std::fabs(b[zero])) zero = k;
    const int k0 = (zero + 1) % 3, k1 = (zero + 2) % 3;  // the edge (F[k0], F[k1])
    if (!(b[k0] > 1e-12 && b[k1] > 1e-12)) return false;
    *k_out = k0;
    *t_out = b[k1] / (b[k0] + b[k1]);  // from F[k0] to F[k1]
    return true;
  };
  for (uint32_t f = 0; f < ov.patches.size(); ++f) {
    const Patch& pa = ov.patches[f];
    const Face& F = base.faces[f];
    for (size_t i = 0; i < pa.uv.size(); ++i) {
      int k0;
      double t;
      if (!pa.on_boundary[i] || !edge_point(pa.uv[i], &k0, &t)) continue;
      const uint32_t a = F[k0], b = F[(k0 + 1) % 3];
      if (a > b) t = 1 - t;
      on_edge[edge_of(a, b)].push_back({pa.key[i], t, pa.pos[i]});
    }
  }
  // New t per key.
  std::vector<std::pair<uint64_t, double>> new_t;
  for (uint32_t e = 0; e < edge_index.size(); ++e) {
    std::vector<Point>& P = on_edge[e];
    std::sort(P.begin(), P.end(), [](const Point& x, const Point& y) { return x.t < y.t || (x.t == y.t && x.key < y.key); });
    P.erase(std::unique(P.begin(), P.end(), [](const Point& x, const Point& y) { return x.key == y.key; }), P.end());
    if (P.size() < 2) continue;
    // Arc length along the points (first to last).
    std::vector<double> s(P.size(), 0);
    for (size_t i = 1; i < P.size(); ++i) s[i] = s[i - 1] + norm(P[i].pos - P[i - 1].pos);
    // The midpoint's arc length: between the points around t = 1/2.
    size_t m = 0;
    while (m + 1 < P.size() && P[m + 1].t <= 0.5) ++m;
    if (P[m].t > 0.5 || m + 1 >= P.size()) continue;  // the midpoint is not between two cut points
    const double w = (0.5 - P[m].t) / std::max(P[m + 1].t - P[m].t, 1e-300);
    const double sm = s[m] + w * (s[m + 1] - s[m]);
    // Half lengths from the first point to the midpoint and on to the last;
    // the stretches from the corners to the first and last points keep
    // their share of t.
    const double t0 = P.front().t, t1 = P.back().t;
    const double L1 = sm - s.front(), L2 = s.back() - sm;
    if (!(L1 > 0 && L2 > 0) || !(t0 < 0.5 && t1 > 0.5)) continue;
    for (size_t i = 0; i < P.size(); ++i) {
      const double t = s[i] <= sm ? t0 + (0.5 - t0) * (s[i] - s.front()) / L1 : 0.5 + (t1 - 0.5) * (s[i] - sm) / L2;
      new_t.emplace_back(P[i].key, std::clamp(t, 0.0, 1.0));
    }
  }
  std::sort(new_t.begin(), new_t.end());
  for (uint32_t f = 0; f < ov.patches.size(); ++f) {
    Patch& pa = ov.patches[f];
    const Face& F = base.faces[f];
    for (size_t i = 0; i < pa.uv.size(); ++i) {
      int k0;
      double t;
      if (!pa.on_boundary[i] || !edge_point(pa.uv[i], &k0, &t)) continue;
      auto it = std::lower_bound(new_t.begin(), new_t.end(), std::make_pair(pa.key[i], -double(INFINITY)));
      if (it == new_t.end() || it->first != pa.key[i]) continue;
      const int k1 = (k0 + 1) % 3;
      double tn = it->second;
      if (F[k0] > F[k1]) tn = 1 - tn;
      pa.uv[i] = R[k0] * (1 - tn) + R[k1] * tn;
    }
  }
}

}  // namespace

PatchResolveStats resolve_patches(const TriMesh& input, const BaseCharts& charts, const Level& lev, const Level& next,
                                  int j, std::vector<BaryPoint>& params, const std::vector<uint32_t>& base_to_input,
                                  Overlay& ov, int threads, bool arc_length) {
  PatchResolveStats st;
  st.inverted_before = ov.inverted_pieces;
  const uint32_t Vj = lev.vertex_count, E = lev.edge_count();
  const int shift = 2 * (j + 1);  // next-level faces of base face F: [F << shift, (F + 1) << shift)
  // Targets: the old vertices stay, the new ones go to their parametric midpoints.
  std::vector<BaryPoint> target(params.begin(), params.begin() + Vj);
  target.resize(size_t(Vj) + E);
  for (uint32_t e = 0; e < E; ++e) {
    const uint32_t Fl = lev.edge_faces[e][0] >> (2 * j);
    const Vec2 ua = chart_point(charts, Fl, params[lev.edges[e].a]), uc = chart_point(charts, Fl, params[lev.edges[e].c]);
    auto m = charts.from_chart(Fl, (ua + uc) * 0.5, kChartTol);
    target[Vj + e] = m ? *m : params[Vj + e];
  }
  std::vector<Child> child(next.face_count());
  parallel_for(next.face_count(), threads, [&](size_t cf) {
    const uint32_t F = uint32_t(cf >> shift);
    Child& c = child[cf];
    for (int k = 0; k < 3; ++k) {
      auto s = charts.to_chart(F, params[next.faces[cf][k]]);
      auto d = charts.to_chart(F, target[next.faces[cf][k]]);
      if (!s || !d) return;
      c.src[k] = *s;
      c.dst[k] = *d;
    }
    c.valid = signed_area2(c.src[0], c.src[1], c.src[2]) > 0 && signed_area2(c.dst[0], c.dst[1], c.dst[2]) > 0;
    c.lo = Vec2(std::min({c.src[0].x, c.src[1].x, c.src[2].x}), std::min({c.src[0].y, c.src[1].y, c.src[2].y}));
    c.hi = Vec2(std::max({c.src[0].x, c.src[1].x, c.src[2].x}), std::max({c.src[0].y, c.src[1].y, c.src[2].y}));
  });

  // Piecewise linear map of every input vertex: the child face holding it
  // (of its base face or a neighbour's, the one it is most inside of).
  // After level 0 the parameters the patches were cut from: the re-cut with
  // nothing moved is the stage-5 cut again and the patches are re-solved
  // whole below (from the Floater-solved uv instead, a re-cut moves the
  // curves stages 3-4 chose: femur 10.96 % non-normal vs 10.75 %).
  const std::vector<BaryPoint> cur = j == 0 ? ov.param : overlay_vertex_params(ov);
  const size_t n = input.points.size();
  std::vector<BaryPoint> next_param(cur);
  std::vector<uint32_t> region(n, UINT32_MAX);  // level-j face (index into lev.faces)
  std::vector<uint8_t> pinned(n, 0), unlocated(n, 0);
  parallel_for(n, threads, [&](size_t v) {
    const uint32_t g = cur[v].face;
    const uint32_t gs[4] = {g, charts.neighbor(g, 0), charts.neighbor(g, 1), charts.neighbor(g, 2)};
    double best = -INFINITY, best_b[3] = {1, 0, 0};
    uint32_t best_cf = UINT32_MAX;
    // First the children whose box holds the point (within 1e-9), then, for
    // a point in none (a gap of rounding), every child.
    for (int pass = 0; pass < 2 && best_cf == UINT32_MAX; ++pass)
      for (int gi = 0; gi < 4 && best < -kInsideTol; ++gi) {
        const uint32_t F = gs[gi];
        if (std::find(gs, gs + gi, F) != gs + gi) continue;
        auto uv = charts.to_chart(F, cur[v]);
        if (!uv) continue;
        const uint32_t c0 = F << shift, c1 = (F + 1) << shift;
        for (uint32_t cf = c0; cf < c1; ++cf) {
          const Child& c = child[cf];
          if (!c.valid) continue;
          if (pass == 0 && std::max({c.lo.x - uv->x, uv->x - c.hi.x, c.lo.y - uv->y, uv->y - c.hi.y}) > 1e-9) continue;
          double b[3];
          barycentric2(*uv, c.src[0], c.src[1], c.src[2], b);
          const double score = std::min({b[0], b[1], b[2]});
          if (score > best) {
            best = score;
            best_cf = cf;
            std::copy(b, b + 3, best_b);
            if (best >= -kInsideTol) break;
          }
        }
      }
    if (best_cf == UINT32_MAX) {
      pinned[v] = unlocated[v] = 1;
      return;
    }
    if (best < -kInsideTol) {
      unlocated[v] = 1;
      double sum = 0;
      for (double& x : best_b) sum += x = std::max(x, 0.0);
      for (double& x : best_b) x /= sum;
    }
    const Child& c = child[best_cf];
    const Vec2 uv = c.dst[0] * best_b[0] + c.dst[1] * best_b[1] + c.dst[2] * best_b[2];
    const uint32_t F = best_cf >> shift;
    if (auto p = charts.from_chart(F, uv, kChartTol)) {
      next_param[v] = *p;
      region[v] = best_cf >> 2;
    } else {
      pinned[v] = unlocated[v] = 1;
    }
  });
  for (uint32_t b : base_to_input) pinned[b] = 1;
  // The corners of the input triangle under every level-(j+1) vertex keep
  // their image, so the vertex's point stays near where its parameter goes.
  // (Tried: moving them by one translation so that it sits there exactly;
  // on the test shape the mean offset fell 0.016 -> 0.012 of |a − c| but a
  // piece folded.)
  for (uint32_t v = 0; v < next.vertex_count && j > 0; ++v) {
    const SurfaceHit hit = surface_point(ov, params[v]);
    const Patch& pa = ov.patches[hit.face];
    if (hit.tri >= pa.tri_input.size()) continue;
    for (uint32_t x : input.faces[pa.tri_input[hit.tri]]) pinned[x] = 1;
  }
  // Free: not pinned and every triangle around it inside its level-j face.
  std::vector<uint8_t> free(n, 1);
  for (const Face& f : input.faces)
    if (region[f[0]] == UINT32_MAX || region[f[0]] != region[f[1]] || region[f[0]] != region[f[2]])
      for (uint32_t x : f) free[x] = 0;
  for (size_t v = 0; v < n; ++v) free[v] &= !pinned[v];

  // Floater per base face (its level-j faces are disjoint blocks of one solve),
  // warm-started from the piecewise linear image.
  const size_t nF = charts.face_count();
  std::vector<std::vector<uint32_t>> face_tris(nF);
  for (uint32_t t = 0; t < input.faces.size() && j > 0; ++t) {
    const Face& f = input.faces[t];
    const uint32_t r = region[f[0]];
    if (r == UINT32_MAX || region[f[1]] != r || region[f[2]] != r) continue;
    if (!free[f[0]] && !free[f[1]] && !free[f[2]]) continue;
    face_tris[r >> (2 * j)].push_back(t);
  }
  std::vector<std::vector<std::pair<uint32_t, Vec2>>> solved(nF);
  parallel_for(
      nF, threads,
      [&](size_t F) {
        if (face_tris[F].empty()) return;
        Patch pa;
        std::vector<uint32_t> order;
        auto index = [&](uint32_t v) {
          auto it = std::lower_bound(order.begin(), order.end(), v);
          return uint32_t(it - order.begin());
        };
        for (uint32_t t : face_tris[F])
          for (uint32_t x : input.faces[t]) order.push_back(x);
        std::sort(order.begin(), order.end());
        order.erase(std::unique(order.begin(), order.end()), order.end());
        for (uint32_t v : order) {
          auto uv = charts.to_chart(uint32_t(F), next_param[v]);
          if (!uv) return;  // cannot happen: the targets lie in F
          pa.uv.push_back(*uv);
          pa.pos.push_back(input.points[v]);
          pa.input_vertex.push_back(v);
          pa.on_boundary.push_back(!free[v]);
        }
        for (uint32_t t : face_tris[F]) {
          const Face& f = input.faces[t];
          pa.tris.push_back({index(f[0]), index(f[1]), index(f[2])});
        }
        FloaterStats fs;
        floater_solve(pa, FloaterOptions{}, &fs);
        for (size_t i = 0; i < order.size(); ++i)
          if (!pa.on_boundary[i]) solved[F].emplace_back(order[i], pa.uv[i]);
      },
      1);
  for (uint32_t F = 0; F < nF; ++F)
    for (const auto& [v, uv] : solved[F])
      if (auto p = charts.from_chart(F, uv, kChartTol)) next_param[v] = *p;
  for (uint32_t b = 0; b < base_to_input.size(); ++b) next_param[base_to_input[b]] = charts.vertex_param(b);
  for (size_t v = 0; v < n; ++v) {
    st.free += j > 0 && free[v];
    st.pinned += j > 0 && !free[v];
    st.unlocated += unlocated[v];
  }
  for (uint32_t e = 0; e < E; ++e) params[Vj + e] = target[Vj + e];
  update_overlay(ov, next_param, threads);
  if (j == 0) {
    if (arc_length) arc_length_boundary(ov, charts);
    // Level 0's faces are the base faces: the patches themselves, re-cut
    // along the new curves, re-solved as in stage 5 (boundary fixed).
    std::vector<FloaterStats> fs(ov.patches.size());
    parallel_for(
        ov.patches.size(), threads, [&](size_t f) { floater_solve(ov.patches[f], FloaterOptions{}, &fs[f]); }, 1);
    for (const Patch& pa : ov.patches)
      for (size_t i = 0; i < pa.uv.size(); ++i) st.free += !pa.on_boundary[i] && pa.input_vertex[i] != UINT32_MAX;
  }
  build_grids(ov);
  st.inverted_after = ov.inverted_pieces;
  return st;
}

}  // namespace nmc::detail
