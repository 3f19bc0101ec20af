// Self-intersection count of a triangle mesh, for the remesher's report
// (issue 4: a normal mesh must not introduce self-intersections).
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc {

// Pairs of faces that intersect other than in the edge or vertex they share
// (CGAL's Polygon_mesh_processing::self_intersections, exact predicates).
// `mesh` should be an oriented 2-manifold (validate_closed_manifold): faces
// that would make it non-manifold are left out. Degenerate faces count.
size_t count_self_intersections(const TriMesh& mesh);

// The same pairs as indices into mesh.faces, each (smaller, larger), sorted.
std::vector<std::pair<uint32_t, uint32_t>> self_intersecting_face_pairs(const TriMesh& mesh);

}  // namespace nmc
