// Shared machinery of the base-mesh shape passes that run between stages 2
// and 3 of Guskov et al., "Normal Meshes" (SIGGRAPH 2000, §3): the edge flips
// (base_flips.cpp) and the vertex relocation (base_relocate.cpp). Both change
// a few base faces, re-express the input points those faces carry, and keep a
// batch of such edits only if the global parameterization check is no worse.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <utility>
#include <vector>

#include "maps_geometry.h"
#include "nmc/remesh/base_domain.h"

namespace nmc::base_edit {

// An undirected base edge, smaller vertex first.
using EdgeKey = std::pair<uint32_t, uint32_t>;
inline EdgeKey edge_key(uint32_t u, uint32_t v) { return std::minmax(u, v); }

// The faces beside each edge of `mesh`, in face order.
std::map<EdgeKey, std::vector<uint32_t>> faces_by_edge(const TriMesh& mesh);

// Barycentrics of p in the planar triangle (a, b, c); false if it has no
// positive area.
bool barycentric(maps::P2 p, maps::P2 a, maps::P2 b, maps::P2 c, double out[3]);

// Third corner of a triangle placed isometrically on p0 = (0,0), p1 =
// (|P1 - P0|, 0), above the x axis if up, else below (the quad chart of two
// base faces beside an edge).
maps::P2 place(const Vec3& P0, const Vec3& P1, const Vec3& P2v, bool up);

// The counts check_parameterization reports that an edit must not raise.
struct Score {
  size_t outside = 0, flipped = 0, degenerate = 0, unchecked = 0, crossing = 0, base_flipped = 0, failures = 0;
  bool no_worse_than(const Score& s) const;
};

// Re-traces the curves (compute_curves) and checks the parameterization.
Score score(const TriMesh& input, BaseDomain& d);
// The same with maps::HalfEdges(input) given.
Score score(const TriMesh& input, const maps::HalfEdges& input_halfedges, BaseDomain& d);

// Input vertex → incident input faces (CSR).
struct VertexFaces {
  explicit VertexFaces(const TriMesh& input);
  std::vector<uint32_t> first, faces;  // faces of v: faces[first[v] .. first[v + 1])
};

// The local fold test of both passes: every input triangle with all three
// corners among the edit's re-expressed points (`moved`, input vertices)
// that is positively oriented in the old chart stays above min_area in the
// new one. where(v, &before, &after) gives v's two chart positions and
// returns false for a vertex the edit did not re-express.
bool keeps_orientation(const TriMesh& input, const VertexFaces& incidence, const std::vector<uint32_t>& moved,
                       const std::function<bool(uint32_t, maps::P2*, maps::P2*)>& where, double min_area);

// Applies edits 0..n-1 (apply(i, true); apply(i, false) undoes) and keeps
// those whose batch the global check accepts: a batch that scores worse than
// `best` is undone and bisected down to single edits, which are then refused
// (refuse(i)). `best` follows the kept state. Returns the number kept.
size_t keep_checked(const TriMesh& input, BaseDomain& d, size_t n, const std::function<void(size_t, bool)>& apply,
                    const std::function<void(size_t)>& refuse, Score& best);

// After the passes: the curves follow the final base, and so does the last
// snapshot (the base); earlier snapshots are untouched (nothing downstream
// reads them).
void finish(const TriMesh& input, BaseDomain& d);

}  // namespace nmc::base_edit
