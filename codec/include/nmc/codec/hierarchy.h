// nmc/codec/hierarchy.h — the semi-regular hierarchy (canonical numbering of
// vertices, faces and edges on every quadrisection level), the modified
// Butterfly predictor and the coarse-level normal and frame.
//
// Shared by the remesher, the encoder and the decoder: every routine here is
// normative (spec/03-predictor-transform.md) and bit-exact (IEEE-754 binary64,
// fixed evaluation order, compiled with -ffp-contract=off).
//
// Canonical numbering (normative):
//  * Level 0 = base mesh, V0 vertices, faces in the given order. Base edges:
//    scan faces f = 0..F0-1, corners k = 0,1,2, directed edge
//    (f[k], f[(k+1)%3]); an undirected edge is appended when first met and
//    oriented as met, Edge{a, c}. The face listing a→c is the edge's left face,
//    the face listing c→a its right face.
//  * Level j+1: the vertex created on level-j edge e has index V_j + e.
//    Face f = (v0,v1,v2) with midpoints m01, m12, m20 gives faces
//    4f+0 = (v0,m01,m20), 4f+1 = (v1,m12,m01), 4f+2 = (v2,m20,m12),
//    4f+3 = (m01,m12,m20).
//  * Level j+1 edges are numbered from their parents (NOT by a face scan):
//    children of level-j edge e = (a,c) with midpoint m are
//    4e+0 = (a,m), 4e+1 = (m,c), 4e+2 = (m_ab → m_cb) inside the left face
//    (a,c,b), 4e+3 = (m_ad → m_cd) inside the right face (c,a,d).
//    So the zerotree is implicit: children of (j,e) are (j+1, 4e..4e+3).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "nmc/codec/mesh.h"
#include "nmc/format/status.h"

namespace nmc {

// Largest base-mesh vertex valence a hierarchy accepts (decoders reject more).
// The Butterfly weights for K = 5..kMaxValence are tabulated (spec/03).
constexpr int kMaxValence = 32;
// Largest number of quadrisection levels build_hierarchy accepts.
constexpr int kMaxLevels = 12;

struct Edge {
  uint32_t a, c;
};

// One level of the hierarchy: connectivity only, no positions.
struct Level {
  uint32_t vertex_count = 0;
  std::vector<Face> faces;
  std::vector<Edge> edges;
  std::vector<std::array<uint32_t, 2>> edge_faces;     // {left face (lists a→c), right face (lists c→a)}
  std::vector<std::array<uint32_t, 2>> edge_opposite;  // {b: third vertex of left face, d: of right face}
  // face_edges[f][k] = edge joining faces[f][k] and faces[f][(k+1)%3].
  std::vector<std::array<uint32_t, 3>> face_edges;
  // Cyclic 1-ring of every vertex in CSR form: ring[ring_offset[v] .. ring_offset[v+1]).
  // Counter-clockwise seen from outside: (v, r_k, r_{k+1 mod K}) is a face for every k.
  // Where a ring starts is not normative (stencils start at the edge): on the
  // base at the neighbour after v in v's first face; on finer levels an old
  // vertex keeps its order (neighbour r replaced by the midpoint of vr) and the
  // vertex m made on edge (a, c) has ring (a, m_ad, m_cd, c, m_cb, m_ab).
  std::vector<uint32_t> ring_offset;  // vertex_count + 1 entries
  std::vector<uint32_t> ring;
  // edge_ring_pos[e] = {position of c in ring(a), position of a in ring(c)}.
  std::vector<std::array<uint32_t, 2>> edge_ring_pos;

  uint32_t edge_count() const { return static_cast<uint32_t>(edges.size()); }
  uint32_t face_count() const { return static_cast<uint32_t>(faces.size()); }
  uint32_t valence(uint32_t v) const { return ring_offset[v + 1] - ring_offset[v]; }
  const uint32_t* ring_of(uint32_t v) const { return ring.data() + ring_offset[v]; }
};

// levels[0] is the base mesh, levels[L] the finest level.
struct Hierarchy {
  std::vector<Level> levels;

  int depth() const { return static_cast<int>(levels.size()) - 1; }  // L
  const Level& base() const { return levels.front(); }
  const Level& finest() const { return levels.back(); }
};

// Zerotree relation (implicit in the numbering).
constexpr uint32_t child_edge(uint32_t e, int k) { return 4 * e + static_cast<uint32_t>(k); }
constexpr uint32_t parent_edge(uint32_t e) { return e / 4; }
// Index of the vertex created on edge e of `level` (it lives on the next level).
inline uint32_t midpoint_vertex(const Level& level, uint32_t e) { return level.vertex_count + e; }

struct HierarchyLimits {
  int max_levels = kMaxLevels;            // levels accepted by build_hierarchy
  uint64_t max_faces = uint64_t{1} << 24;  // faces on the finest level (4^L · F0)
};

// Builds levels 0..`levels` over the base connectivity. Validates the base:
// indices < base_vertex_count, no degenerate face, closed, edge-manifold,
// vertex-manifold (one cycle per 1-ring), consistently oriented, every vertex
// used with valence 3..kMaxValence. Fails with kCorrupt naming the problem,
// kLimitExceeded if `levels` or the finest face count exceed `limits`, and
// kInvalidArgument for levels < 0.
StatusOr<Hierarchy> build_hierarchy(const std::vector<Face>& base_faces, uint32_t base_vertex_count, int levels,
                                    const HierarchyLimits& limits = {});

// Appends levels to a hierarchy from build_hierarchy until h.depth() ==
// `levels` (no-op if already that deep); the same limits as build_hierarchy.
// A decoder that outputs more levels as bytes arrive keeps what it built.
Status extend_hierarchy(Hierarchy& h, int levels, const HierarchyLimits& limits = {});

// Faces of the level after `level`, in canonical order, without its edges and
// rings: all a decoder needs of its output level (synthesis of level j+1 reads
// only levels 0..j).
void quadrisect_faces(const Level& level, std::vector<Face>& faces);

// Modified Butterfly prediction (Zorin–Schröder–Sweldens 1996) of the vertex
// on `edge` of `level`, from level points (points[0 .. level.vertex_count)).
Vec3 butterfly_predict(const Level& level, const std::vector<Vec3>& points, uint32_t edge);

// Butterfly weight s_j for an extraordinary vertex of valence K (3 ≤ K ≤
// kMaxValence), j in [0, K): the tabulated binary64 value. Centre weight is 0.75.
double butterfly_weight(int valence, int j);

// Coarse-level normal of `edge`: normalize(N(a,c,b) + N(c,a,d)), N the
// unnormalised face cross products; spec-defined fallbacks when degenerate.
// Always a unit vector (to rounding).
Vec3 edge_normal(const Level& level, const std::vector<Vec3>& points, uint32_t edge);

// Orthonormal frame of `edge`: n = edge_normal, t1 = the direction of (c−a)
// projected orthogonal to n, t2 = n × t1; spec-defined fallbacks.
struct Frame {
  Vec3 n, t1, t2;
};
Frame edge_frame(const Level& level, const std::vector<Vec3>& points, uint32_t edge);

}  // namespace nmc
