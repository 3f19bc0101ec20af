// The semi-regular hierarchy: base-mesh validation and the canonical numbering
// of vertices, faces and edges on every 1→4 quadrisection level
// (spec/03-predictor-transform.md §2). Connectivity only; no floating point.
//
// Guskov, Vidimce, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000: the
// normal mesh is a semi-regular mesh, a base mesh quadrisected L times.
#include <algorithm>
#include <cstdio>
#include <string>

#include "nmc/codec/hierarchy.h"

namespace nmc {
namespace {

// Corners of every vertex in CSR form, in face-scan order: corner h = 3f + k
// belongs to vertex faces[f][k].
struct Corners {
  std::vector<uint32_t> offset;  // vertex_count + 1
  std::vector<uint32_t> corner;  // 3F entries: 3f + k
};

Corners vertex_corners(const std::vector<Face>& faces, uint32_t vertex_count) {
  Corners cs;
  cs.offset.assign(static_cast<size_t>(vertex_count) + 1, 0);
  for (const Face& f : faces)
    for (int k = 0; k < 3; ++k) ++cs.offset[f[k] + 1];
  for (uint32_t v = 0; v < vertex_count; ++v) cs.offset[v + 1] += cs.offset[v];
  cs.corner.resize(faces.size() * 3);
  std::vector<uint32_t> fill(cs.offset.begin(), cs.offset.end() - 1);
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) cs.corner[fill[faces[f][k]]++] = static_cast<uint32_t>(3 * f + k);
  return cs;
}

inline uint32_t corner_next(const std::vector<Face>& faces, uint32_t h) { return faces[h / 3][(h % 3 + 1) % 3]; }
inline uint32_t corner_prev(const std::vector<Face>& faces, uint32_t h) { return faces[h / 3][(h % 3 + 2) % 3]; }

// Cyclic counter-clockwise 1-rings of the base (Level::ring). Reports a vertex
// whose faces do not form a single closed fan (non-manifold vertex). Expects
// closed, edge-manifold, consistently oriented faces.
Status build_rings(Level& level, const Corners& cs) {
  const std::vector<Face>& faces = level.faces;
  level.ring_offset = cs.offset;
  level.ring.assign(cs.corner.size(), 0);
  for (uint32_t v = 0; v < level.vertex_count; ++v) {
    const uint32_t begin = cs.offset[v], end = cs.offset[v + 1], K = end - begin;
    uint32_t* out = level.ring.data() + begin;
    uint32_t cur = cs.corner[begin];
    out[0] = corner_next(faces, cur);
    for (uint32_t t = 1; t < K; ++t) {
      const uint32_t x = corner_prev(faces, cur);  // face (v, out[t-1], x)
      out[t] = x;
      uint32_t found = UINT32_MAX;
      for (uint32_t i = begin; i < end; ++i)
        if (corner_next(faces, cs.corner[i]) == x) { found = cs.corner[i]; break; }
      if (found == UINT32_MAX || x == out[0])
        return NMC_FAILURE(kCorrupt, "base mesh: the faces around vertex %u do not form a single fan (non-manifold vertex)", v);
      cur = found;
    }
    if (corner_prev(faces, cur) != out[0])
      return NMC_FAILURE(kCorrupt, "base mesh: the faces around vertex %u do not form a single fan (non-manifold vertex)", v);
  }
  return Status::ok();
}

// Position of `u` in the ring of `v` (u must be a neighbour).
inline uint32_t ring_position(const Level& level, uint32_t v, uint32_t u) {
  const uint32_t* r = level.ring_of(v);
  const uint32_t K = level.valence(v);
  for (uint32_t i = 0; i < K; ++i)
    if (r[i] == u) return i;
  return UINT32_MAX;  // unreachable on a valid level
}

void build_edge_ring_pos(Level& level) {
  level.edge_ring_pos.resize(level.edges.size());
  for (size_t e = 0; e < level.edges.size(); ++e) {
    const Edge& ed = level.edges[e];
    level.edge_ring_pos[e] = {ring_position(level, ed.a, ed.c), ring_position(level, ed.c, ed.a)};
  }
}

// Level 0: validate the base and number its edges by the face scan.
StatusOr<Level> build_base(const std::vector<Face>& faces, uint32_t vertex_count) {
  if (faces.empty()) return NMC_FAILURE(kCorrupt, "base mesh: no faces");
  for (size_t f = 0; f < faces.size(); ++f) {
    const Face& t = faces[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] >= vertex_count)
        return NMC_FAILURE(kCorrupt, "base mesh: face %zu refers to vertex %u, but there are only %u vertices", f, t[k],
                           vertex_count);
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0])
      return NMC_FAILURE(kCorrupt, "base mesh: face %zu (%u %u %u) repeats a vertex", f, t[0], t[1], t[2]);
  }
  const Corners cs = vertex_corners(faces, vertex_count);
  // Bound the corner lists before any per-vertex search (each is O(K)).
  for (uint32_t v = 0; v < vertex_count; ++v) {
    const uint32_t n = cs.offset[v + 1] - cs.offset[v];
    if (n == 0) return NMC_FAILURE(kCorrupt, "base mesh: vertex %u is not used by any face", v);
    if (n > static_cast<uint32_t>(kMaxValence))
      return NMC_FAILURE(kCorrupt, "base mesh: vertex %u has valence %u, more than the maximum %d", v, n, kMaxValence);
  }

  Level level;
  level.vertex_count = vertex_count;
  level.faces = faces;
  level.face_edges.assign(faces.size(), {UINT32_MAX, UINT32_MAX, UINT32_MAX});
  level.edges.reserve(faces.size() * 3 / 2);
  level.edge_faces.reserve(faces.size() * 3 / 2);
  level.edge_opposite.reserve(faces.size() * 3 / 2);
  for (uint32_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (level.face_edges[f][k] != UINT32_MAX) continue;  // met before as c→a
      const uint32_t a = faces[f][k], c = faces[f][(k + 1) % 3];
      uint32_t n_ac = 0, n_ca = 0, twin = UINT32_MAX;
      for (uint32_t i = cs.offset[a]; i < cs.offset[a + 1]; ++i) n_ac += corner_next(faces, cs.corner[i]) == c;
      for (uint32_t i = cs.offset[c]; i < cs.offset[c + 1]; ++i)
        if (corner_next(faces, cs.corner[i]) == a) { ++n_ca; twin = cs.corner[i]; }
      if (n_ac + n_ca > 2)
        return NMC_FAILURE(kCorrupt, "base mesh: edge (%u %u) is shared by %u faces (non-manifold edge)", a, c,
                           n_ac + n_ca);
      if (n_ac == 2)
        return NMC_FAILURE(kCorrupt,
                           "base mesh: two faces both list edge %u→%u (inconsistently oriented faces)", a, c);
      if (n_ca == 0)
        return NMC_FAILURE(kCorrupt, "base mesh: edge (%u %u) of face %u has only one face (the mesh is not closed)", a,
                           c, f);
      const uint32_t e = static_cast<uint32_t>(level.edges.size());
      level.edges.push_back({a, c});
      level.edge_faces.push_back({f, twin / 3});
      level.edge_opposite.push_back({faces[f][(k + 2) % 3], corner_prev(faces, twin)});
      level.face_edges[f][k] = e;
      level.face_edges[twin / 3][twin % 3] = e;
    }
  }
  NMC_RETURN_IF_ERROR(build_rings(level, cs));
  for (uint32_t v = 0; v < vertex_count; ++v)
    if (level.valence(v) < 3)
      return NMC_FAILURE(kCorrupt, "base mesh: vertex %u has valence %u, less than 3", v, level.valence(v));
  build_edge_ring_pos(level);
  return level;
}

// Midpoints of the three edges of face f: m[i] on (v_i, v_{i+1}), and whether f
// is the left face (lists a→c) of that edge.
inline void face_midpoints(const Level& p, uint32_t f, uint32_t m[3], bool left[3]) {
  const Face& v = p.faces[f];
  const std::array<uint32_t, 3>& Ei = p.face_edges[f];
  for (int i = 0; i < 3; ++i) {
    m[i] = p.vertex_count + Ei[i];
    left[i] = p.edges[Ei[i]].a == v[i];
  }
}

// Faces 4f..4f+3 of the next level (numbering in hierarchy.h).
inline void child_faces(const Face& v, const uint32_t m[3], Face* out) {
  out[0] = {v[0], m[0], m[2]};
  out[1] = {v[1], m[1], m[0]};
  out[2] = {v[2], m[2], m[1]};
  out[3] = {m[0], m[1], m[2]};
}

// Level j+1 from level j (numbering in hierarchy.h). Trusted input. Every
// array is written once, in order where possible: on a fresh level the cost
// is mostly first touches of memory.
Level quadrisect(const Level& p) {
  const uint32_t V = p.vertex_count, F = p.face_count(), E = p.edge_count();
  Level l;
  l.vertex_count = V + E;
  l.faces.resize(static_cast<size_t>(4) * F);
  l.face_edges.resize(static_cast<size_t>(4) * F);
  for (uint32_t f = 0; f < F; ++f) {
    const std::array<uint32_t, 3>& Ei = p.face_edges[f];
    uint32_t m[3];
    bool left[3];
    face_midpoints(p, f, m, left);
    child_faces(p.faces[f], m, &l.faces[4 * f]);
    for (int i = 0; i < 3; ++i) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
      l.face_edges[4 * f + i] = {
          4 * Ei[i] + (left[i] ? 0u : 1u),     // (v_i, m_i): half of E_i at v_i
          4 * Ei[i1] + (left[i1] ? 2u : 3u),   // (m_i, m_{i+2}): parallel to E_{i+1}
          4 * Ei[i2] + (left[i2] ? 1u : 0u)};  // (m_{i+2}, v_i): half of E_{i+2} at v_i
    }
    l.face_edges[4 * f + 3] = {4 * Ei[2] + (left[2] ? 2u : 3u), 4 * Ei[0] + (left[0] ? 2u : 3u),
                               4 * Ei[1] + (left[1] ? 2u : 3u)};
  }
  l.edges.resize(static_cast<size_t>(4) * E);
  l.edge_faces.resize(l.edges.size());
  l.edge_opposite.resize(l.edges.size());
  // Rings (no search needed): an old vertex keeps its ring order with each
  // neighbour r replaced by m(v, r); the new vertex m on e = (a, c) has the
  // counter-clockwise ring (a, m_ad, m_cd, c, m_cb, m_ab).
  const uint32_t old_ring = static_cast<uint32_t>(p.ring.size());
  l.ring_offset.resize(static_cast<size_t>(l.vertex_count) + 1);
  std::copy(p.ring_offset.begin(), p.ring_offset.end(), l.ring_offset.begin());
  for (uint32_t e = 0; e <= E; ++e) l.ring_offset[V + e] = old_ring + 6 * e;
  l.ring.resize(static_cast<size_t>(old_ring) + 6 * static_cast<size_t>(E));
  l.edge_ring_pos.resize(l.edges.size());
  for (uint32_t e = 0; e < E; ++e) {
    const Edge ed = p.edges[e];
    const uint32_t fl = p.edge_faces[e][0], fr = p.edge_faces[e][1];
    const Face& L = p.faces[fl];
    const Face& R = p.faces[fr];
    const uint32_t k = L[0] == ed.a ? 0 : (L[1] == ed.a ? 1 : 2);  // L = (a, c, b) from corner k
    const uint32_t q = R[0] == ed.c ? 0 : (R[1] == ed.c ? 1 : 2);  // R = (c, a, d) from corner q
    const uint32_t k1 = (k + 1) % 3, k2 = (k + 2) % 3, q1 = (q + 1) % 3, q2 = (q + 2) % 3;
    const uint32_t m = V + e;
    const uint32_t m_cb = V + p.face_edges[fl][k1], m_ab = V + p.face_edges[fl][k2];
    const uint32_t m_ad = V + p.face_edges[fr][q1], m_cd = V + p.face_edges[fr][q2];
    l.edges[4 * e + 0] = {ed.a, m};
    l.edges[4 * e + 1] = {m, ed.c};
    l.edges[4 * e + 2] = {m_ab, m_cb};
    l.edges[4 * e + 3] = {m_ad, m_cd};
    // Faces on either side of the children, read off child_faces: the
    // corner faces 4f+i = (v_i, m_i, m_{i+2}) and the centre faces 4f+3.
    l.edge_faces[4 * e + 0] = {4 * fl + k, 4 * fr + q1};   // (a, m, m_ab), (a, m_ad, m)
    l.edge_opposite[4 * e + 0] = {m_ab, m_ad};
    l.edge_faces[4 * e + 1] = {4 * fl + k1, 4 * fr + q};   // (c, m_cb, m), (c, m, m_cd)
    l.edge_opposite[4 * e + 1] = {m_cb, m_cd};
    l.edge_faces[4 * e + 2] = {4 * fl + k2, 4 * fl + 3};   // (b, m_ab, m_cb), centre of L
    l.edge_opposite[4 * e + 2] = {L[k2], m};
    l.edge_faces[4 * e + 3] = {4 * fr + 3, 4 * fr + q2};   // centre of R, (d, m_cd, m_ad)
    l.edge_opposite[4 * e + 3] = {m, R[q2]};
    const std::array<uint32_t, 2> pos = p.edge_ring_pos[e];
    l.ring[p.ring_offset[ed.a] + pos[0]] = m;
    l.ring[p.ring_offset[ed.c] + pos[1]] = m;
    uint32_t* rm = l.ring.data() + old_ring + 6 * static_cast<size_t>(e);
    rm[0] = ed.a;
    rm[1] = m_ad;
    rm[2] = m_cd;
    rm[3] = ed.c;
    rm[4] = m_cb;
    rm[5] = m_ab;
    l.edge_ring_pos[4 * e + 0] = {pos[0], 0};
    l.edge_ring_pos[4 * e + 1] = {3, pos[1]};
  }
  // Interior children join two new vertices: find them in the 6-rings.
  for (uint32_t e = 0; e < E; ++e)
    for (uint32_t k = 2; k < 4; ++k) {
      const Edge ed = l.edges[4 * e + k];
      l.edge_ring_pos[4 * e + k] = {ring_position(l, ed.a, ed.c), ring_position(l, ed.c, ed.a)};
    }
  return l;
}

Status check_level_request(uint64_t base_count, int levels, const HierarchyLimits& limits) {
  if (levels < 0) return NMC_FAILURE(kInvalidArgument, "hierarchy: negative level count %d", levels);
  if (levels > limits.max_levels || levels > kMaxLevels)
    return NMC_FAILURE(kLimitExceeded, "hierarchy: %d levels, more than the limit %d", levels,
                       limits.max_levels < kMaxLevels ? limits.max_levels : kMaxLevels);
  // Finest face count 4^L·F0; also keep every index (V_L < 4^L·F0 for closed
  // meshes, E_L = 1.5·F_L) well inside uint32_t.
  const uint64_t hard_max_faces = uint64_t{1} << 31;
  const uint64_t max_faces = limits.max_faces < hard_max_faces ? limits.max_faces : hard_max_faces;
  // base_count ≤ 2^31 before the shift by ≤ 24, so no overflow.
  const uint64_t finest_faces = base_count > max_faces ? base_count : base_count << (2 * levels);
  if (finest_faces > max_faces)
    return NMC_FAILURE(kLimitExceeded, "hierarchy: %llu base faces and %d levels give %llu faces, more than the limit %llu",
                       static_cast<unsigned long long>(base_count), levels, static_cast<unsigned long long>(finest_faces),
                       static_cast<unsigned long long>(max_faces));
  return Status::ok();
}

}  // namespace

StatusOr<Hierarchy> build_hierarchy(const std::vector<Face>& base_faces, uint32_t base_vertex_count, int levels,
                                    const HierarchyLimits& limits) {
  NMC_RETURN_IF_ERROR(check_level_request(base_faces.size(), levels, limits));
  Hierarchy h;
  h.levels.reserve(static_cast<size_t>(levels) + 1);
  NMC_ASSIGN_OR_RETURN(Level base, build_base(base_faces, base_vertex_count));
  h.levels.push_back(std::move(base));
  for (int j = 0; j < levels; ++j) h.levels.push_back(quadrisect(h.levels.back()));
  return h;
}

Status extend_hierarchy(Hierarchy& h, int levels, const HierarchyLimits& limits) {
  if (h.levels.empty()) return NMC_FAILURE(kInvalidArgument, "hierarchy: no base level to extend");
  NMC_RETURN_IF_ERROR(check_level_request(h.base().face_count(), levels, limits));
  while (h.depth() < levels) h.levels.push_back(quadrisect(h.levels.back()));
  return Status::ok();
}

void quadrisect_faces(const Level& level, std::vector<Face>& faces) {
  const uint32_t F = level.face_count();
  faces.resize(static_cast<size_t>(4) * F);
  for (uint32_t f = 0; f < F; ++f) {
    uint32_t m[3];
    bool left[3];
    face_midpoints(level, f, m, left);
    child_faces(level.faces[f], m, &faces[4 * f]);
  }
}

}  // namespace nmc
