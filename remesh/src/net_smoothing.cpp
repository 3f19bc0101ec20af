// Stages 3 and 4 of Guskov et al., "Normal Meshes" (SIGGRAPH 2000, §3), see
// net_smoothing.h and design algorithm.md §3.
//
//  * Stage 3 (repositioning): the patches around base vertex v, glued, are
//    mapped to the disk of its 1-ring chart (every face a wedge of angle
//    2π/K, the ring vertices on the unit circle, fixed) with Floater weights
//    and v free. v moves to the input vertex nearest the disk's centre, and
//    the spokes are redrawn as straight lines from it to the ring vertices:
//    the new parameter of a point is its place in the fan around the new
//    centre. One cycle over all base vertices.
//  * Stage 4 (curve smoothing): the two patches beside base edge {i, k} are
//    mapped to the diamond of two reference triangles, outer sides fixed.
//    The component of that map across the diagonal is exactly [NM]'s ρ (the
//    same convex weights, 0 at i and k, ±1 at the opposite vertices, linear
//    along the boundary), so the preimage of the diagonal is the new curve;
//    the map itself is the new parameterization of the diamond.
//
// A region is changed only if the base, through the new parameterization,
// fits its input vertices no worse than before (Σ squared distances): the QEM
// base puts vertices at feature tips, and moving them off costs error. With
// Net::resolve_folded, a diamond whose solve leaves fewer inverted pieces is
// changed regardless.
// Regions sharing no base face are solved together (in parallel), then the
// overlay is rebuilt. A region whose cut gets worse (more inverted pieces in
// or beside it) is put back as it was.
#include "net_smoothing.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "floater.h"
#include "parallel_for.h"

namespace nmc::detail {
namespace {

// Base vertices carrying weight in a patch point (reference coordinates of face f).
int point_support(const TriMesh& base, uint32_t f, const Vec2& uv, uint32_t out[3], double bary[3]) {
  const auto& R = reference_corners();
  barycentric2(uv, R[0], R[1], R[2], bary);
  int n = 0;
  for (int i = 0; i < 3; ++i)
    if (bary[i] > 1e-12) out[n++] = base.faces[f][i];
  return n;
}

bool on_region_boundary(const Region& r, const uint32_t* s, int n) {
  if (n == 1) return std::find(r.boundary_vertices.begin(), r.boundary_vertices.end(), s[0]) != r.boundary_vertices.end();
  if (n == 2) {
    std::pair<uint32_t, uint32_t> e(std::min(s[0], s[1]), std::max(s[0], s[1]));
    return std::find(r.boundary_edges.begin(), r.boundary_edges.end(), e) != r.boundary_edges.end();
  }
  return false;
}

// Inverted (or zero-area) pieces in patch f.
size_t inverted_in(const Patch& pa) {
  size_t n = 0;
  for (const auto& T : pa.tris)
    if (!(signed_area2(pa.uv[T[0]], pa.uv[T[1]], pa.uv[T[2]]) > 0)) ++n;
  return n;
}

// Σ over `verts` of the squared distance from the input vertex to the point of
// the base mesh its parameter names (base vertex v taken at v_pos): how well
// the base, through the parameterization, approximates the region.
double base_fit(const TriMesh& input, const TriMesh& base, uint32_t v, const Vec3& v_pos,
                const std::vector<std::pair<uint32_t, BaryPoint>>& verts) {
  double sum = 0;
  for (const auto& pv : verts) {
    const Face& F = base.faces[pv.second.face];
    Vec3 x;
    for (int i = 0; i < 3; ++i) x = x + (F[i] == v ? v_pos : base.points[F[i]]) * pv.second.b[i];
    sum += squared_norm(input.points[pv.first] - x);
  }
  return sum;
}

// Whether the region's new parameterization fits the base no worse than the old
// one: stage 3 and 4 serve normality, but a vertex at a feature's tip must stay
// there ([NM]'s Table 1 error depends on it).
bool fits_no_worse(const TriMesh& input, const TriMesh& base, const std::vector<BaryPoint>& P, uint32_t v,
                   const Vec3& v_new, const std::vector<std::pair<uint32_t, BaryPoint>>& updated) {
  std::vector<std::pair<uint32_t, BaryPoint>> old;
  old.reserve(updated.size());
  for (const auto& pv : updated) old.emplace_back(pv.first, P[pv.first]);
  const Vec3 v_old = v < base.points.size() ? base.points[v] : Vec3();
  return base_fit(input, base, v, v_new, updated) <= base_fit(input, base, v, v_old, old);
}

// A solved region: new parameters for the input vertices inside it.
struct Update {
  bool ok = false;
  std::vector<std::pair<uint32_t, BaryPoint>> param;  // input vertex -> new parameter
  uint32_t new_centre = UINT32_MAX;                    // stage 3: the input vertex v moves to
};

Region disk_region(const BaseCharts& ch, uint32_t v) {
  Region r;
  std::vector<uint32_t> ring;
  ch.vertex_ring(v, &r.faces, &ring);
  const size_t K = r.faces.size();
  for (size_t k = 0; k < K; ++k) {
    const uint32_t f = r.faces[k], w0 = ring[k], w1 = ring[(k + 1) % K];
    const double a0 = 2 * M_PI * double(k) / double(K), a1 = 2 * M_PI * double(k + 1) / double(K);
    std::array<Vec2, 3> t;
    t[ch.corner(f, v)] = Vec2(0, 0);
    t[ch.corner(f, w0)] = Vec2(std::cos(a0), std::sin(a0));
    t[ch.corner(f, w1)] = Vec2(std::cos(a1), std::sin(a1));
    r.tri.push_back(t);
    r.boundary_vertices.push_back(w0);
    r.boundary_edges.emplace_back(std::min(w0, w1), std::max(w0, w1));
  }
  return r;
}

// Stage 3 for base vertex v.
Update reposition(const TriMesh& input, const BaseCharts& ch, const Overlay& ov, const TriMesh& base,
                  const std::vector<BaryPoint>& P, uint32_t v, const NetSmoothingOptions& o) {
  Update up;
  Region r = disk_region(ch, v);
  const size_t K = r.faces.size();
  if (K < 3) return up;
  // A ring vertex seen twice (tiny bases) has no single place on the circle.
  std::vector<uint32_t> bv = r.boundary_vertices;
  std::sort(bv.begin(), bv.end());
  if (std::unique(bv.begin(), bv.end()) != bv.end() || std::binary_search(bv.begin(), bv.end(), v)) return up;
  Patch disk = glue_region(ov, ch, r);
  FloaterOptions fo;
  floater_solve(disk, fo, nullptr);
  // The new centre: the input vertex nearest the origin whose fan stays fat.
  const double wedge = 0.5 * std::sin(2 * M_PI / double(K));
  uint32_t best = UINT32_MAX;
  double best_d = INFINITY;
  Vec2 c;
  for (size_t i = 0; i < disk.uv.size(); ++i) {
    if (disk.on_boundary[i] || disk.input_vertex[i] == UINT32_MAX) continue;
    const Vec2 x = disk.uv[i];
    const double d = dot2(x, x);
    if (!(d < best_d)) continue;
    bool fat = true;
    for (size_t k = 0; k < K && fat; ++k) {
      const auto& t = r.tri[k];
      const uint32_t f = r.faces[k];
      const Vec2 p = t[(ch.corner(f, v) + 1) % 3], q = t[(ch.corner(f, v) + 2) % 3];
      fat = signed_area2(x, p, q) > o.min_fan_area_fraction * wedge;
    }
    if (!fat) continue;
    best = static_cast<uint32_t>(i);
    best_d = d;
    c = x;
  }
  if (best == UINT32_MAX) return up;
  const uint32_t w = disk.input_vertex[best];
  // The base faces around v must keep their orientation with v at w.
  for (uint32_t f : r.faces) {
    const Face& F = base.faces[f];
    Vec3 p[3], q[3];
    for (int i = 0; i < 3; ++i) p[i] = q[i] = base.points[F[i]];
    q[ch.corner(f, v)] = input.points[w];
    if (dot(cross(p[1] - p[0], p[2] - p[0]), cross(q[1] - q[0], q[2] - q[0])) <= 0) return up;
  }
  std::vector<std::array<Vec2, 3>> fan = r.tri;
  for (size_t k = 0; k < K; ++k) fan[k][ch.corner(r.faces[k], v)] = c;
  for (size_t i = 0; i < disk.uv.size(); ++i) {
    if (disk.on_boundary[i] || disk.input_vertex[i] == UINT32_MAX) continue;
    up.param.emplace_back(disk.input_vertex[i], chart_to_param(r.faces, fan, disk.uv[i]));
  }
  // The new centre exactly at v's corner of its first face.
  for (auto& pv : up.param)
    if (pv.first == w) {
      pv.second = BaryPoint{r.faces[0], {0, 0, 0}};
      pv.second.b[ch.corner(r.faces[0], v)] = 1;
    }
  up.new_centre = w;
  up.ok = fits_no_worse(input, base, P, v, input.points[w], up.param);
  return up;
}

// Stage 4 for base edge (face f, side i).
Update smooth_curve(const TriMesh& input, const BaseCharts& ch, const Overlay& ov, const TriMesh& base_mesh,
                    const std::vector<BaryPoint>& P, uint32_t f, int side, const NetSmoothingOptions& o) {
  Update up;
  const uint32_t g = ch.neighbor(f, side);
  const TriMesh& base = ch.base();
  const uint32_t i = base.faces[f][side], k = base.faces[f][(side + 1) % 3], l = base.faces[f][(side + 2) % 3];
  const int gk = ch.corner(g, k), gi = ch.corner(g, i);
  if (g == f || gk < 0 || gi < 0) return up;
  const uint32_t m = base.faces[g][3 - gk - gi];
  if (m == l || m == i || m == k) return up;
  Region r;
  r.faces = {f, g};
  const double h = std::sqrt(3.0) / 2;
  std::array<Vec2, 3> tf, tg;
  tf[side] = Vec2(0, 0);
  tf[(side + 1) % 3] = Vec2(1, 0);
  tf[(side + 2) % 3] = Vec2(0.5, h);
  tg[gi] = Vec2(0, 0);
  tg[gk] = Vec2(1, 0);
  tg[3 - gk - gi] = Vec2(0.5, -h);
  r.tri = {tf, tg};
  r.boundary_vertices = {i, k, l, m};
  for (auto e : {std::make_pair(i, l), std::make_pair(l, k), std::make_pair(k, m), std::make_pair(m, i)})
    r.boundary_edges.emplace_back(std::min(e.first, e.second), std::max(e.first, e.second));
  Patch dia = glue_region(ov, ch, r);
  const size_t folded = o.resolve_folded ? inverted_in(dia) : 0;  // counted only when it can decide
  FloaterOptions fo;
  floater_solve(dia, fo, nullptr);
  for (size_t p = 0; p < dia.uv.size(); ++p) {
    if (dia.on_boundary[p] || dia.input_vertex[p] == UINT32_MAX) continue;
    up.param.emplace_back(dia.input_vertex[p], chart_to_param(r.faces, r.tri, dia.uv[p]));
  }
  // Folds left after the solve have two or three corners on the fixed outer
  // sides (measured on femur): they straddle a neighbouring curve.
  up.ok = (o.resolve_folded && inverted_in(dia) < folded) ||
          fits_no_worse(input, base_mesh, P, UINT32_MAX, Vec3(), up.param);
  return up;
}

}  // namespace

Patch glue_region(const Overlay& ov, const BaseCharts& ch, const Region& r) {
  Patch out;
  std::unordered_map<uint64_t, uint32_t> index;
  const TriMesh& base = ch.base();
  for (size_t k = 0; k < r.faces.size(); ++k) {
    const Patch& pa = ov.patches[r.faces[k]];
    std::vector<uint32_t> local(pa.uv.size());
    for (size_t i = 0; i < pa.uv.size(); ++i) {
      auto it = index.find(pa.key[i]);
      if (it != index.end()) {
        local[i] = it->second;
        continue;
      }
      uint32_t s[3];
      double b[3];
      const int n = point_support(base, r.faces[k], pa.uv[i], s, b);
      const auto& t = r.tri[k];
      const uint32_t id = static_cast<uint32_t>(out.uv.size());
      index.emplace(pa.key[i], id);
      local[i] = id;
      out.uv.push_back(t[0] * b[0] + t[1] * b[1] + t[2] * b[2]);
      out.pos.push_back(pa.pos[i]);
      out.input_vertex.push_back(pa.input_vertex[i]);
      out.on_boundary.push_back(on_region_boundary(r, s, n) ? 1 : 0);
      out.key.push_back(pa.key[i]);
    }
    for (size_t t = 0; t < pa.tris.size(); ++t) {
      const auto& T = pa.tris[t];
      out.tris.push_back({local[T[0]], local[T[1]], local[T[2]]});
      out.tri_input.push_back(pa.tri_input[t]);
    }
  }
  return out;
}

BaryPoint chart_to_param(const std::vector<uint32_t>& faces, const std::vector<std::array<Vec2, 3>>& tri,
                         const Vec2& x) {
  size_t best = 0;
  double best_min = -INFINITY, best_b[3] = {1, 0, 0};
  for (size_t k = 0; k < faces.size(); ++k) {
    double b[3];
    if (!barycentric2(x, tri[k][0], tri[k][1], tri[k][2], b)) continue;
    const double lo = std::min({b[0], b[1], b[2]});
    if (lo > best_min) {
      best_min = lo;
      best = k;
      std::copy(b, b + 3, best_b);
    }
  }
  return normalized(BaryPoint{faces[best], {best_b[0], best_b[1], best_b[2]}});
}

NetSmoothingStats smooth_net(const TriMesh& input, const BaseCharts& ch, TriMesh& base,
                             std::vector<uint32_t>& base_to_input, std::vector<BaryPoint>& P,
                             const NetSmoothingOptions& o, int threads, Overlay* overlay) {
  NetSmoothingStats st;
  const size_t nF = base.faces.size(), nV = base.points.size();
  ++st.rebuilds;
  Overlay ov = build_overlay(input, ch, P, threads);
  // Rounds of regions with no base face in common: each region is a list of faces.
  auto run_rounds = [&](std::vector<std::vector<uint32_t>> regions, auto solve, auto commit) {
    std::vector<uint8_t> done(regions.size(), 0);
    size_t left = regions.size();
    while (left > 0) {
      std::vector<uint8_t> used(nF, 0);
      std::vector<size_t> round;
      for (size_t r = 0; r < regions.size(); ++r) {
        if (done[r]) continue;
        bool free = true;
        for (uint32_t f : regions[r]) free &= !used[f];
        if (!free) continue;
        for (uint32_t f : regions[r]) used[f] = 1;
        round.push_back(r);
        done[r] = 1;
        --left;
      }
      // Pieces flipped before, around each region (its faces and their neighbours).
      auto around = [&](const Overlay& x, size_t r) {
        size_t n = 0;
        std::vector<uint32_t> fs = regions[r];
        for (uint32_t f : regions[r])
          for (int s = 0; s < 3; ++s) fs.push_back(ch.neighbor(f, s));
        std::sort(fs.begin(), fs.end());
        fs.erase(std::unique(fs.begin(), fs.end()), fs.end());
        for (uint32_t f : fs) n += inverted_in(x.patches[f]);
        return n;
      };
      std::vector<Update> ups(round.size());
      std::vector<size_t> before(round.size());
      parallel_for(
          round.size(), threads,
          [&](size_t q) {
            before[q] = around(ov, round[q]);
            ups[q] = solve(ov, round[q]);
          },
          1);
      const std::vector<BaryPoint> saved = P;
      for (const Update& u : ups)
        if (u.ok)
          for (const auto& pv : u.param) P[pv.first] = pv.second;
      Overlay next = ov;  // re-cut only where P changed
      update_overlay(next, P, threads);
      ++st.rebuilds;
      bool reverted = false;
      std::vector<uint8_t> keep(round.size(), 1);
      for (size_t q = 0; q < round.size(); ++q) {
        if (!ups[q].ok) continue;
        if (around(next, round[q]) > before[q]) {
          keep[q] = 0;
          reverted = true;
          ++st.reverted;
          for (const auto& pv : ups[q].param) P[pv.first] = saved[pv.first];
        }
      }
      if (next.dropped_triangles > ov.dropped_triangles || next.broken_edges > ov.broken_edges) {
        // Not attributable to one region: put the whole round back.
        P = saved;
        continue;
      }
      if (reverted) {
        update_overlay(next, P, threads);
        ++st.rebuilds;
      }
      for (size_t q = 0; q < round.size(); ++q)
        if (ups[q].ok && keep[q]) commit(round[q], ups[q]);
      ov = std::move(next);
    }
  };

  if (o.reposition) {
    std::vector<std::vector<uint32_t>> regions(nV);
    for (uint32_t v = 0; v < nV; ++v) regions[v] = ch.vertex_faces(v);
    run_rounds(
        regions,
        [&](const Overlay& x, size_t v) {
          return reposition(input, ch, x, base, P, uint32_t(v), o);
        },
        [&](size_t v, const Update& u) {
          ++st.resolved_disks;
          if (u.new_centre != base_to_input[v]) ++st.moved_vertices;
          base_to_input[v] = u.new_centre;
          base.points[v] = input.points[u.new_centre];
        });
  }
  if (o.smooth_curves) {
    std::vector<std::vector<uint32_t>> regions;
    std::vector<std::pair<uint32_t, int>> edge;
    for (uint32_t f = 0; f < nF; ++f)
      for (int s = 0; s < 3; ++s) {
        const uint32_t g = ch.neighbor(f, s);
        if (base.faces[f][s] < base.faces[f][(s + 1) % 3]) {
          regions.push_back({f, g});
          edge.emplace_back(f, s);
        }
      }
    run_rounds(
        regions,
        [&](const Overlay& x, size_t e) { return smooth_curve(input, ch, x, base, P, edge[e].first, edge[e].second, o); },
        [&](size_t, const Update&) { ++st.resolved_diamonds; });
  }
  if (overlay) *overlay = std::move(ov);
  return st;
}

}  // namespace nmc::detail
