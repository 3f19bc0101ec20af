// Self-intersection count of a triangle mesh, for the remesher's report
// (issue 4: a normal mesh must not introduce self-intersections).
#pragma once

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc {

// Pairs of faces that intersect other than in the edge or vertex they share
// (CGAL's Polygon_mesh_processing::self_intersections, exact predicates).
// `mesh` should be an oriented 2-manifold (validate_closed_manifold): faces
// that would make it non-manifold are left out. Degenerate faces count.
// On a closed oriented 2-manifold the same decisions are made without CGAL's
// Surface_mesh, with cheaper exact tests first, on up to 2 `threads` (the
// result does not depend on them): remesh/src/manifold_self_intersections.h.
size_t count_self_intersections(const TriMesh& mesh, int threads = 1);

// The same pairs as indices into mesh.faces, each (smaller, larger), sorted
// (a degenerate face f as (f, f)).
std::vector<std::pair<uint32_t, uint32_t>> self_intersecting_face_pairs(const TriMesh& mesh, int threads = 1);

// The pairs of self_intersecting_face_pairs(mesh) with both faces in `subset`
// (ascending, no repeats), testing only those faces.
std::vector<std::pair<uint32_t, uint32_t>> self_intersecting_face_pairs_among(const TriMesh& mesh,
                                                                              const std::vector<uint32_t>& subset);

// The face pairs that come to intersect as some vertices of a mesh move,
// without testing the whole mesh. Made from the mesh before the moves and
// after all of them (the same faces; the points differ only at the moved
// vertices); fresh(now), for `now` with every moved vertex at its position
// before or after, gives the pairs of self_intersecting_face_pairs(now) not
// in self_intersecting_face_pairs(before). Only a pair with a face around a
// moved vertex can be new, and its other face's box meets that face's box
// before or after: only such faces are tested. Exact when the mesh is an
// oriented 2-manifold.
class NewIntersections {
 public:
  NewIntersections(const TriMesh& before, const TriMesh& after);
  std::vector<std::pair<uint32_t, uint32_t>> fresh(const TriMesh& now) const;

 private:
  std::vector<uint32_t> near_;  // the faces tested, ascending
  std::vector<std::pair<uint32_t, uint32_t>> had_;
};

// Intersecting pairs near a few faces of a mesh whose vertices move one at a
// time (the remesher's finest-level untangling, remesh/src/finest_untangle.h):
// the faces lying in the grid cells (`cell` wide) within `margin` cells of a
// `focus` face are indexed by the cells their boxes meet; after moving a
// vertex, call moved(f) for each face around it. pairs(faces) gives the pairs
// of self_intersecting_face_pairs(mesh) with a face in `faces` (sorted),
// testing only the faces in the cells of theirs (all faces if one of those
// cells is not covered; on a closed oriented 2-manifold only the pairs with
// one of `faces`, manifold_self_intersections.h). `mesh` is read where it
// stands (it must outlive this; its faces must not change).
class PairsNear {
 public:
  PairsNear(const TriMesh& mesh, double cell, const std::vector<uint32_t>& focus, int margin);
  void moved(uint32_t face);
  std::vector<std::pair<uint32_t, uint32_t>> pairs(const std::vector<uint32_t>& faces) const;

 private:
  const TriMesh& mesh_;
  double h_;
  std::vector<std::pair<uint64_t, uint32_t>> sorted_;  // (cell, face), sorted
  std::unordered_map<uint64_t, std::vector<uint32_t>> added_;  // cell -> faces added by moved()
  std::vector<uint32_t> wide_;                                 // faces in more than 64 cells
  std::unordered_set<uint64_t> covered_;
  bool everywhere_ = false;  // a focus face too wide: every face is tested
  bool manifold_;            // closed_oriented_manifold(mesh)
};

}  // namespace nmc
