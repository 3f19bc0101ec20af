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
#include <unordered_map>

#include "param_overlay.h"

namespace nmc::detail {
namespace {

constexpr double kZero = 1e-12;

BaryPoint clean(BaryPoint p) {
  for (double& b : p.b)
    if (b < kZero) b = 0;
  return normalized(p);
}

// Base vertices carrying weight, sorted.
struct Support {
  uint32_t v[3];
  int n = 0;
  bool contains(uint32_t x) const { return (n > 0 && v[0] == x) || (n > 1 && v[1] == x) || (n > 2 && v[2] == x); }
};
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

struct Crossing {
  double t;     // along the edge from its lower-numbered end
  BaryPoint p;  // on a base edge
};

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

}  // namespace

Overlay build_overlay(const TriMesh& input, const BaseCharts& ch, const std::vector<BaryPoint>& param) {
  const TriMesh& base = ch.base();
  const size_t nV = input.points.size();
  Overlay ov;
  ov.patches.resize(base.faces.size());
  std::vector<BaryPoint> P(nV);
  std::vector<Support> S(nV);
  for (size_t i = 0; i < nV; ++i) {
    P[i] = clean(param[i]);
    S[i] = support(base, P[i]);
  }

  // Crossings per undirected input edge.
  std::unordered_map<uint64_t, uint32_t> edge_id;
  edge_id.reserve(input.faces.size() * 2);
  std::vector<std::vector<Crossing>> crossings;
  std::vector<uint8_t> broken;
  std::vector<uint64_t> crossing_base;  // first global key of each edge's cut points
  uint64_t next_key = nV;
  auto edge_of = [&](uint32_t i, uint32_t j) -> uint32_t {
    uint32_t lo = std::min(i, j), hi = std::max(i, j);
    uint64_t key = (uint64_t(lo) << 32) | hi;
    auto it = edge_id.find(key);
    if (it != edge_id.end()) return it->second;
    uint32_t id = static_cast<uint32_t>(crossings.size());
    edge_id.emplace(key, id);
    crossings.emplace_back();
    broken.push_back(0);
    crossing_base.push_back(next_key);
    // Both ends in one closed base face: no cut.
    Support u = S[lo];
    for (int k = 0; k < S[hi].n; ++k)
      if (!u.contains(S[hi].v[k]) && u.n < 3) u.v[u.n++] = S[hi].v[k];
    bool common = false;
    bool too_many = false;
    for (int k = 0; k < S[hi].n; ++k)
      if (!u.contains(S[hi].v[k])) too_many = true;
    if (!too_many)
      for (uint32_t f : ch.vertex_faces(S[lo].v[0]))
        if (face_holds(ch, f, u)) {
          common = true;
          break;
        }
    if (!common) {
      if (edge_crossings(ch, P[lo], P[hi], &crossings[id])) {
        ++ov.cut_edges;
      } else {
        broken[id] = 1;
        ++ov.broken_edges;
      }
      next_key += crossings[id].size();
    }
    return id;
  };

  std::vector<BoundaryPoint> bnd;
  std::vector<uint32_t> cand;
  std::vector<std::unordered_map<uint64_t, uint32_t>> local(base.faces.size());
  std::vector<uint32_t> poly;
  for (uint32_t t = 0; t < input.faces.size(); ++t) {
    const Face& T = input.faces[t];
    bnd.clear();
    bool bad = false;
    for (int k = 0; k < 3; ++k) {
      uint32_t i = T[k], j = T[(k + 1) % 3];
      bnd.push_back({i, P[i], input.points[i], i, S[i]});
      uint32_t e = edge_of(i, j);
      if (broken[e]) bad = true;
      const auto& cr = crossings[e];
      bool forward = i < j;
      for (size_t m = 0; m < cr.size(); ++m) {
        size_t idx = forward ? m : cr.size() - 1 - m;
        double tt = forward ? cr[idx].t : 1 - cr[idx].t;
        Vec3 pos = input.points[i] * (1 - tt) + input.points[j] * tt;
        bnd.push_back({crossing_base[e] + idx, cr[idx].p, pos, UINT32_MAX, support(base, cr[idx].p)});
      }
    }
    if (bad) {
      ++ov.dropped_triangles;
      continue;
    }
    // Candidate faces: those holding some point's support.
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
    bool any = false;
    for (uint32_t f : cand) {
      Patch& pa = ov.patches[f];
      poly.clear();
      for (const auto& b : bnd) {
        if (!face_holds(ch, f, b.s)) continue;
        auto it = local[f].find(b.key);
        uint32_t li;
        if (it == local[f].end()) {
          li = static_cast<uint32_t>(pa.uv.size());
          local[f].emplace(b.key, li);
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
        any = true;
      }
    }
    if (!any) ++ov.dropped_triangles;
  }
  return ov;
}

}  // namespace nmc::detail
