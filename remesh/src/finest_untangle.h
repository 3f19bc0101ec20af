// After stage 7 of the normal remesher (Guskov, Vidimče, Sweldens, Schröder,
// "Normal Meshes", SIGGRAPH 2000, §3): an untangling pass over the finest
// level and, with FinestUntangleOptions::coarse_levels, over the levels
// before it (each right after its stage 7, before the next level is pierced,
// so the finer Butterfly points and normals follow the moved vertices). The paper allows "a small number of cases where the new points do
// not lie in the normal direction" (§3) and names the failure to avoid —
// meshes that "start folding over itself" — but gives no repair; this pass is
// ours. Internal to nmc_remesh.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "input_tree.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/remesh/normal_remesh.h"
#include "piercing.h"

namespace nmc::detail {

// The child faces (of `next`) around each vertex made on a level edge:
// those of edge e are items[start[e]] .. items[start[e + 1] - 1].
struct NewVertexFaces {
  std::vector<uint32_t> start, items;
};

inline NewVertexFaces new_vertex_faces(const Level& next, uint32_t Vj, uint32_t E) {
  const uint32_t nF = next.face_count();
  NewVertexFaces r;
  r.start.assign(E + 1, 0);
  for (uint32_t cf = 0; cf < nF; ++cf)
    for (uint32_t v : next.faces[cf])
      if (v >= Vj) ++r.start[v - Vj + 1];
  for (uint32_t e = 0; e < E; ++e) r.start[e + 1] += r.start[e];
  r.items.resize(r.start[E]);
  std::vector<uint32_t> fill(r.start.begin(), r.start.end() - 1);
  for (uint32_t cf = 0; cf < nF; ++cf)
    for (uint32_t v : next.faces[cf])
      if (v >= Vj) r.items[fill[v - Vj]++] = cf;
  return r;
}

struct FinestUntangleStats {
  size_t against_before = 0;         // finest faces facing against the input before the pass
  size_t against_parent_against = 0;  // ... of them whose level-(L−1) parent faces against it too
  size_t pairs_before = 0;           // intersecting finest face pairs before (with intersections on)
  size_t moved = 0;                  // new vertices moved (non-normal unless on their normal line)
  size_t line_moves = 0;             // of them on their normal line (normal: line_hits, normal_bound)
  size_t planar_moves = 0;           // clusters re-placed by the planar solve (options.planar_rings)
  size_t zero_detail_moves = 0;      // clusters moved along their normal lines (options.normal_bound)
  size_t normal_line_moves = 0;      // single moves to s, half the offset or the line's point nearest the input (normal_bound)
  size_t normalized = 0;             // vertices made normal beside no flip (options.normalize_rest)
  size_t against_after = 0, pairs_after = 0;
};

// Whether triangle (a, b, c) faces against `input` at the input face closest
// to its centroid (count_flipped_faces' test; false if degenerate). `tree` is
// the input's.
bool faces_against_input(const TriMesh& input, const InputTree& tree, const Vec3& a, const Vec3& b, const Vec3& c);

// Whether the pass runs after level j's stage 7 (the vertices of level j + 1)
// in an L-level remesh.
inline bool untangles_level(const FinestUntangleOptions& options, int j, int L) {
  return options.sweeps > 0 && j <= L - 1 && j >= L - 1 - options.coarse_levels;
}

// Level j + 1 (`next`) is quadrisected level `lev` (its points `points`, V_j
// of them); new vertex V_j + e stands at pr[e].q if normal[e], else at
// place[e]; against[f] says whether face f of `next` faces against the input
// now (the caller's memo knows); `around` is new_vertex_faces(next, V_j, E).
// ("Finest" below: the new vertices and the faces of `next`; the finest level
// when j = L − 1.) In `options.sweeps` sweeps:
//  * every finest vertex beside a face facing against the input (the measure
//    of count_flipped_faces) or, with options.intersections, beside a face of
//    an intersecting pair (one CGAL test of the whole level first), in index
//    order, tries points of the input (tree): the closest point to its
//    1-ring's centroid (a step of tangential Laplacian smoothing projected
//    onto the input; the sweeps iterate it), the parametric midpoint's
//    surface point pr[e].mid, the closest points to the Butterfly point
//    pr[e].s and to the edge midpoint, each within options.max_shift·|a − c|
//    of where stage 7 put it. It takes the one leaving the fewest faces
//    around it facing against the input, then the fewest intersecting pairs,
//    if that lowers one and raises neither and no pair around it is new
//    (PairsNear: only the faces near it are tested); with options.line_hits
//    also the other hits of its own normal line pr[e].s + t·pr[e].n (taking
//    one, it stays normal: pr[e].q and q_offset follow);
//  * then the finest vertices around the faces still facing against the input
//    and their finest neighbours are smoothed jointly (options.cluster_rounds
//    Jacobi rounds of the same step), and each connected cluster keeps that if
//    fewer faces around it face against the input and no pair is new;
//  * with options.planar_rings, the new vertices of the faces still facing
//    against the input and those within planar_rings − 1 rings of them, each
//    connected cluster re-placed by a convex-combination solve (uniform
//    weights, Tutte) in the plane normal to the input's mean normal there,
//    the other vertices fixed at their projections, lifted back along that
//    normal to the input hit nearest each vertex's old height; kept as the
//    clusters above.
// With options.normal_bound (D > 0) the sweeps then run a second round, the
// vertices and clusters that found nothing skipping what they tried, with
// moves that keep a vertex normal (its normal line s + t·n; no move ends
// farther than D·|a − c| from the input): first in each sweep the new
// vertices of the faces still facing against the input, grown by r rings
// for r = 0 .. options.zero_detail_rings, each connected cluster jointly to its
// Butterfly points pr[e].s (zero detail: the Butterfly subdivision of the
// coarser level there), else to half its offsets; and each single vertex
// also tries s, half its offset and its line's point nearest the input.
// Kept as the moves above. Every kept move lowers the faces against the
// input or the pairs around it and adds no pair, so the second round leaves
// no more of either than the first. With options.normalize_rest then each
// vertex still non-normal beside no face facing against the input tries its
// line's point nearest the input and s, taking the first that turns no face
// against the input and adds no pair (it becomes normal).
// A vertex or cluster is tried again only after something around it moved.
// The result does not depend on `threads`. A moved vertex gets normal[e] = 0
// (a 3-vector detail) and place[e] = its new point; its parameter point is
// not changed (as repair_flips: the next level's parametric midpoints stay
// where they were, its Butterfly points and normals follow the moved point).
// A vertex moved onto its normal line (line hits, normal_bound) is normal:
// normal[e] = 1, pr[e].q = its point, pr[e].q_offset its offset.
FinestUntangleStats untangle_level(const TriMesh& input, const InputTree& tree, const Level& lev,
                                   const Level& next, const std::vector<Vec3>& points,
                                   std::vector<PierceResult>& pr, const NewVertexFaces& around,
                                   std::vector<uint8_t>& normal, std::vector<Vec3>& place,
                                   std::vector<uint8_t> against, const FinestUntangleOptions& options, int threads);

}  // namespace nmc::detail
