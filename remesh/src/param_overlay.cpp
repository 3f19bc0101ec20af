// Cutting the input along the net of curves (see param_overlay.h).
//
// Where an input edge leaves a base face, its crossing with the base edges is
// computed once per input edge in the 1-ring chart of a base vertex shared by
// the faces of both ends (every base face an affine wedge of angle 2π/K), so
// the two triangles beside the edge agree on the cut points whatever chart
// each uses, and every piece is straight in its own face's coordinates. The
// piece of an input triangle inside base face F is the cyclic subsequence of
// its boundary points (corners and cut points) that lie in F's closure; base
// vertices are input vertices, so no base vertex is inside a triangle.
#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <unordered_map>

#include "param_overlay.h"
#include "parallel_for.h"

namespace nmc::detail {

struct OverlayTopology {
  std::vector<std::array<uint32_t, 2>> edges;      // (lo, hi)
  std::vector<std::array<uint32_t, 3>> tri_edges;  // edge (T[k], T[k+1]) of each triangle
  std::vector<uint32_t> vt_start, vt_items;        // triangles around each vertex
};

namespace {

constexpr double kZero = 1e-12;

BaryPoint clean(BaryPoint p) {
  for (double& b : p.b)
    if (b < kZero) b = 0;
  return normalized(p);
}

Support support(const TriMesh& base, const BaryPoint& p) {
  Support s;
  for (int i = 0; i < 3; ++i)
    if (p.b[i] > 0) s.v[s.n++] = base.faces[p.face][i];
  for (int i = 1; i < s.n; ++i)  // insertion sort of at most 3
    for (int k = i; k > 0 && s.v[k - 1] > s.v[k]; --k) std::swap(s.v[k - 1], s.v[k]);
  return s;
}
bool face_holds(const BaseCharts& ch, uint32_t f, const Support& s) {
  for (int i = 0; i < s.n; ++i)
    if (ch.corner(f, s.v[i]) < 0) return false;
  return true;
}

// Position of p in the 1-ring chart of v; false if p is not in v's ring.
bool ring_position(const BaseCharts& ch, uint32_t v, const std::vector<uint32_t>& faces,
                   const std::vector<uint32_t>& ring, const BaryPoint& p, Vec2* out) {
  const size_t K = faces.size();
  for (size_t k = 0; k < K; ++k) {
    auto q = ch.in_face(faces[k], p);
    if (!q) continue;
    double a0 = 2 * M_PI * double(k) / double(K), a1 = 2 * M_PI * double(k + 1) / double(K);
    double bw0 = q->b[ch.corner(faces[k], ring[k])];
    double bw1 = q->b[ch.corner(faces[k], ring[(k + 1) % K])];
    *out = Vec2(std::cos(a0), std::sin(a0)) * bw0 + Vec2(std::cos(a1), std::sin(a1)) * bw1;
    return true;
  }
  return false;
}

// Cut points of the segment from p (t = 0) to q (t = 1); false if no ring
// chart holds both.
bool edge_crossings(const BaseCharts& ch, const BaryPoint& p, const BaryPoint& q, std::vector<Crossing>* out) {
  out->clear();
  const TriMesh& base = ch.base();
  std::vector<uint32_t> cands;
  for (int i = 0; i < 3; ++i) {
    cands.push_back(base.faces[p.face][i]);
    cands.push_back(base.faces[q.face][i]);
  }
  std::sort(cands.begin(), cands.end());
  cands.erase(std::unique(cands.begin(), cands.end()), cands.end());
  std::vector<uint32_t> faces, ring;
  for (uint32_t v : cands) {
    ch.vertex_ring(v, &faces, &ring);
    Vec2 A, B;
    if (!ring_position(ch, v, faces, ring, p, &A) || !ring_position(ch, v, faces, ring, q, &B)) continue;
    const size_t K = faces.size();
    Vec2 D = B - A;
    for (size_t k = 0; k < K; ++k) {
      double a = 2 * M_PI * double(k) / double(K);
      Vec2 W(std::cos(a), std::sin(a));
      double den = cross2(D, W);
      if (std::fabs(den) < 1e-300) continue;
      double t = cross2(W, A) / den;
      if (!(t > kZero && t < 1 - kZero)) continue;
      double r = dot2(A + D * t, W);
      if (r < -kZero) continue;  // the opposite ray
      r = std::min(std::max(r, 0.0), 1.0);
      // Face k = (v, w_k, w_{k+1}) holds edge (v, w_k).
      BaryPoint c{faces[k], {0, 0, 0}};
      c.b[ch.corner(faces[k], v)] = 1 - r;
      c.b[ch.corner(faces[k], ring[k])] = r;
      out->push_back({t, clean(c)});
    }
    std::sort(out->begin(), out->end(), [](const Crossing& x, const Crossing& y) { return x.t < y.t; });
    return true;
  }
  return false;
}

struct BoundaryPoint {
  uint64_t key;
  BaryPoint p;
  Vec3 pos;
  uint32_t input_vertex;
  Support s;
};

// Point keys: an input vertex's index; the idx-th cut point of edge e below.
uint64_t cut_key(uint32_t e, size_t idx) {
  if (idx >= (size_t(1) << 24)) throw std::logic_error("overlay: too many cut points on one edge");
  return (uint64_t(1) << 63) | (uint64_t(e) << 24) | idx;
}

// Edge state: 0 both ends in one closed base face, 1 cut, 2 broken (no ring
// chart holds both ends).
uint8_t cut_edge(const Overlay& ov, uint32_t lo, uint32_t hi, std::vector<Crossing>* out) {
  const BaseCharts& ch = *ov.charts;
  const auto& S = ov.support;
  out->clear();
  Support u = S[lo];
  for (int k = 0; k < S[hi].n; ++k)
    if (!u.contains(S[hi].v[k]) && u.n < 3) u.v[u.n++] = S[hi].v[k];
  bool too_many = false;
  for (int k = 0; k < S[hi].n; ++k)
    if (!u.contains(S[hi].v[k])) too_many = true;
  if (!too_many)
    for (uint32_t f : ch.vertex_faces(S[lo].v[0]))
      if (face_holds(ch, f, u)) return 0;
  return edge_crossings(ch, ov.clean_param[lo], ov.clean_param[hi], out) ? 1 : 2;
}

// The boundary of input triangle t: corners and cut points in order; false
// if one of its edges is broken.
bool triangle_boundary(const Overlay& ov, uint32_t t, std::vector<BoundaryPoint>& bnd) {
  const TriMesh& input = *ov.input;
  const TriMesh& base = ov.charts->base();
  const Face& T = input.faces[t];
  bnd.clear();
  bool ok = true;
  for (int k = 0; k < 3; ++k) {
    const uint32_t i = T[k], j = T[(k + 1) % 3];
    bnd.push_back({i, ov.clean_param[i], input.points[i], i, ov.support[i]});
    const uint32_t e = ov.topology->tri_edges[t][k];
    if (ov.edge_state[e] == 2) ok = false;
    const auto& cr = ov.crossings[e];
    const bool forward = i < j;
    for (size_t m = 0; m < cr.size(); ++m) {
      const size_t idx = forward ? m : cr.size() - 1 - m;
      const double tt = forward ? cr[idx].t : 1 - cr[idx].t;
      const Vec3 pos = input.points[i] * (1 - tt) + input.points[j] * tt;
      bnd.push_back({cut_key(e, idx), cr[idx].p, pos, UINT32_MAX, support(base, cr[idx].p)});
    }
  }
  return ok;
}

// Base faces holding some boundary point's support, sorted.
void faces_reached(const BaseCharts& ch, const std::vector<BoundaryPoint>& bnd, std::vector<uint32_t>& cand) {
  cand.clear();
  for (const auto& b : bnd) {
    if (b.s.n == 3) {
      cand.push_back(b.p.face);
    } else {
      for (uint32_t f : ch.vertex_faces(b.s.v[0]))
        if (face_holds(ch, f, b.s)) cand.push_back(f);
    }
  }
  std::sort(cand.begin(), cand.end());
  cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
}

// Patch f from its member triangles, in triangle order: the piece of a
// triangle is the cyclic run of its boundary points in f's closure, fanned.
void cut_patch(const Overlay& ov, uint32_t f, Patch& pa, std::vector<uint8_t>& made) {
  const BaseCharts& ch = *ov.charts;
  const auto& members = ov.members[f];
  pa = Patch();
  made.assign(members.size(), 0);
  std::unordered_map<uint64_t, uint32_t> local;
  std::vector<BoundaryPoint> bnd;
  std::vector<uint32_t> poly;
  for (size_t mi = 0; mi < members.size(); ++mi) {
    const uint32_t t = members[mi];
    triangle_boundary(ov, t, bnd);  // a member has no broken edge
    poly.clear();
    for (const auto& b : bnd) {
      if (!face_holds(ch, f, b.s)) continue;
      auto it = local.find(b.key);
      uint32_t li;
      if (it == local.end()) {
        li = static_cast<uint32_t>(pa.uv.size());
        local.emplace(b.key, li);
        auto q = ch.in_face(f, b.p);
        const auto& R = reference_corners();
        Vec2 uv = R[0] * q->b[0] + R[1] * q->b[1] + R[2] * q->b[2];
        pa.uv.push_back(uv);
        pa.pos.push_back(b.pos);
        pa.input_vertex.push_back(b.input_vertex);
        pa.on_boundary.push_back(b.s.n < 3 ? 1 : 0);
        pa.key.push_back(b.key);
      } else {
        li = it->second;
      }
      if (poly.empty() || poly.back() != li) poly.push_back(li);
    }
    while (poly.size() > 1 && poly.back() == poly.front()) poly.pop_back();
    if (poly.size() < 3) continue;
    // Fan from an interior vertex if there is one (no sliver along an edge).
    size_t apex = 0;
    for (size_t m = 0; m < poly.size(); ++m)
      if (!pa.on_boundary[poly[m]]) {
        apex = m;
        break;
      }
    const size_t n = poly.size();
    for (size_t m = 1; m + 1 < n; ++m) {
      uint32_t a = poly[apex], b = poly[(apex + m) % n], c = poly[(apex + m + 1) % n];
      // Drop a piece lying on one edge of the face (zero area forever).
      if (pa.on_boundary[a] && pa.on_boundary[b] && pa.on_boundary[c]) {
        double ar = signed_area2(pa.uv[a], pa.uv[b], pa.uv[c]);
        if (std::fabs(ar) < 1e-14) continue;
      }
      pa.tris.push_back({a, b, c});
      pa.tri_input.push_back(t);
      made[mi] = 1;
    }
  }
}

// Re-cuts the input edges and triangles around `vertices` (all when null)
// after their parameters changed, then the patches those triangles reach
// before or after.
void recut(Overlay& ov, const std::vector<uint32_t>* vertices, int threads) {
  const OverlayTopology& topo = *ov.topology;
  const size_t nE = topo.edges.size(), nT = ov.input->faces.size(), nF = ov.patches.size();
  std::vector<uint32_t> edges, tris;
  if (!vertices) {
    edges.resize(nE);
    tris.resize(nT);
    for (size_t e = 0; e < nE; ++e) edges[e] = uint32_t(e);
    for (size_t t = 0; t < nT; ++t) tris[t] = uint32_t(t);
  } else {
    for (uint32_t v : *vertices)
      for (uint32_t i = topo.vt_start[v]; i < topo.vt_start[v + 1]; ++i) {
        const uint32_t t = topo.vt_items[i];
        tris.push_back(t);
        for (uint32_t e : topo.tri_edges[t]) edges.push_back(e);
      }
    for (auto* list : {&edges, &tris}) {
      std::sort(list->begin(), list->end());
      list->erase(std::unique(list->begin(), list->end()), list->end());
    }
  }
  // Edges.
  std::vector<uint8_t> state(edges.size());
  parallel_for(edges.size(), threads, [&](size_t i) {
    const uint32_t e = edges[i];
    state[i] = cut_edge(ov, topo.edges[e][0], topo.edges[e][1], &ov.crossings[e]);
  });
  for (size_t i = 0; i < edges.size(); ++i) {
    uint8_t& old = ov.edge_state[edges[i]];
    ov.cut_edges -= old == 1;
    ov.broken_edges -= old == 2;
    old = state[i];
    ov.cut_edges += old == 1;
    ov.broken_edges += old == 2;
  }
  // Triangles: the faces each reaches (none if broken).
  std::vector<std::vector<uint32_t>> reach(tris.size());
  std::vector<uint8_t> ok(tris.size());
  parallel_for(tris.size(), threads, [&](size_t i) {
    std::vector<BoundaryPoint> bnd;
    ok[i] = triangle_boundary(ov, tris[i], bnd);
    if (ok[i]) faces_reached(*ov.charts, bnd, reach[i]);
  });
  std::vector<uint8_t> touched(nF, 0), moved(nT, 0);
  std::vector<std::vector<uint32_t>> joins(nF);
  for (size_t i = 0; i < tris.size(); ++i) {
    const uint32_t t = tris[i];
    moved[t] = 1;
    for (uint32_t f : ov.reach[t]) touched[f] = 1;
    for (uint32_t f : reach[i]) {
      touched[f] = 1;
      joins[f].push_back(t);
    }
    ov.reach[t] = std::move(reach[i]);
  }
  std::vector<uint32_t> faces;
  for (uint32_t f = 0; f < nF; ++f)
    if (touched[f]) faces.push_back(f);
  for (uint32_t f : faces) {
    std::vector<uint32_t> kept;
    for (uint32_t t : ov.members[f])
      if (!moved[t]) kept.push_back(t);
    ov.members[f].clear();
    std::merge(kept.begin(), kept.end(), joins[f].begin(), joins[f].end(), std::back_inserter(ov.members[f]));
  }
  // A patch is costly (hundreds of pieces) and there are only a few hundred:
  // one thread more per patch (grain 1), not per 256.
  parallel_for(
      faces.size(), threads, [&](size_t i) { cut_patch(ov, faces[i], ov.patches[faces[i]], ov.made_piece[faces[i]]); },
      1);
  // A triangle is dropped if broken or if it left no piece in any face.
  for (size_t i = 0; i < tris.size(); ++i) {
    const uint32_t t = tris[i];
    bool any = false;
    for (uint32_t f : ov.reach[t]) {
      const auto& m = ov.members[f];
      any |= ov.made_piece[f][std::lower_bound(m.begin(), m.end(), t) - m.begin()] != 0;
    }
    const uint8_t drop = !ok[i] || !any;
    ov.dropped_triangles += size_t(drop) - size_t(ov.dropped[t]);
    ov.dropped[t] = drop;
  }
}

std::shared_ptr<const OverlayTopology> make_topology(const TriMesh& input) {
  auto topo = std::make_shared<OverlayTopology>();
  const size_t nT = input.faces.size(), nV = input.points.size();
  std::vector<std::pair<uint64_t, uint32_t>> half(3 * nT);  // (lo, hi) key, slot 3t + k
  for (uint32_t t = 0; t < nT; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = input.faces[t][k], j = input.faces[t][(k + 1) % 3];
      half[3 * t + k] = {(uint64_t(std::min(i, j)) << 32) | std::max(i, j), 3 * t + k};
    }
  std::sort(half.begin(), half.end());
  topo->tri_edges.resize(nT);
  for (size_t h = 0; h < half.size(); ++h) {
    if (h == 0 || half[h].first != half[h - 1].first)
      topo->edges.push_back({uint32_t(half[h].first >> 32), uint32_t(half[h].first)});
    topo->tri_edges[half[h].second / 3][half[h].second % 3] = uint32_t(topo->edges.size() - 1);
  }
  topo->vt_start.assign(nV + 1, 0);
  for (const Face& T : input.faces)
    for (uint32_t v : T) ++topo->vt_start[v + 1];
  for (size_t v = 0; v < nV; ++v) topo->vt_start[v + 1] += topo->vt_start[v];
  topo->vt_items.resize(topo->vt_start[nV]);
  std::vector<uint32_t> fill(topo->vt_start.begin(), topo->vt_start.end() - 1);
  for (uint32_t t = 0; t < nT; ++t)
    for (uint32_t v : input.faces[t]) topo->vt_items[fill[v]++] = t;
  return topo;
}

}  // namespace

Overlay build_overlay(const TriMesh& input, const BaseCharts& ch, const std::vector<BaryPoint>& param, int threads) {
  const TriMesh& base = ch.base();
  const size_t nV = input.points.size();
  Overlay ov;
  ov.input = &input;
  ov.charts = &ch;
  ov.topology = make_topology(input);
  ov.patches.resize(base.faces.size());
  ov.param = param;
  ov.clean_param.resize(nV);
  ov.support.resize(nV);
  for (size_t i = 0; i < nV; ++i) {
    ov.clean_param[i] = clean(param[i]);
    ov.support[i] = support(base, ov.clean_param[i]);
  }
  ov.edge_state.assign(ov.topology->edges.size(), 0);
  ov.crossings.resize(ov.topology->edges.size());
  ov.reach.resize(input.faces.size());
  ov.dropped.assign(input.faces.size(), 0);
  ov.members.resize(base.faces.size());
  ov.made_piece.resize(base.faces.size());
  recut(ov, nullptr, threads);
  return ov;
}

void update_overlay(Overlay& ov, const std::vector<BaryPoint>& param, int threads) {
  if (param.size() != ov.param.size()) throw std::invalid_argument("update_overlay: parameter count changed");
  const TriMesh& base = ov.charts->base();
  std::vector<uint32_t> changed;
  for (uint32_t i = 0; i < param.size(); ++i) {
    const BaryPoint &a = param[i], &b = ov.param[i];
    if (a.face == b.face && a.b[0] == b.b[0] && a.b[1] == b.b[1] && a.b[2] == b.b[2]) continue;
    changed.push_back(i);
    ov.param[i] = a;
    ov.clean_param[i] = clean(a);
    ov.support[i] = support(base, ov.clean_param[i]);
  }
  if (!changed.empty()) recut(ov, &changed, threads);
}

}  // namespace nmc::detail
