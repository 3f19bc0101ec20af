// The whole-mesh self-intersection test of nmc/remesh/self_intersections.h on
// a closed oriented 2-manifold, without CGAL's Surface_mesh (issue 4: the
// remesher's finest-level untangling tests the whole level). Internal to
// nmc_remesh.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc::detail {

// Whether `mesh` passes validate_closed_manifold (nmc/remesh/mesh_io.h: at
// least one face, finite coordinates, every edge in two faces of opposite
// directions, the faces around every vertex one fan). CGAL's Surface_mesh
// takes every face of such a mesh in any order, and two faces share an edge
// there exactly when they share two corners.
bool closed_oriented_manifold(const TriMesh& mesh);

// self_intersecting_face_pairs(mesh) (the CGAL test: sorted (smaller, larger),
// (f, f) for a degenerate face) for a mesh closed_oriented_manifold accepts.
// The same decisions as CGAL::Polygon_mesh_processing::self_intersections
// (do_faces_intersect): faces sharing an edge intersect when coplanar and on
// the same side of it; faces sharing one corner when a triangle meets the
// other's opposite side; others when the closed triangles meet; each by
// CGAL's exact predicates (Epick), after cheaper exact tests that settle
// most pairs: a triangle whose other corners all lie strictly on one side of
// the other's plane cannot meet it. The pairs of faces whose closed boxes meet
// are found by CGAL::box_self_intersection_d, on `threads` (1 or 2) threads
// over two halves of the boxes split along their widest axis; the result does
// not depend on `threads`.
std::vector<std::pair<uint32_t, uint32_t>> manifold_self_intersections(const TriMesh& mesh, int threads);

// The pairs of manifold_self_intersections(mesh) with a face in `faces`,
// testing each of them against `candidates` (which must hold every face whose
// box meets one of theirs; repeats cost only time).
std::vector<std::pair<uint32_t, uint32_t>> manifold_pairs_with(const TriMesh& mesh, const std::vector<uint32_t>& faces,
                                                               const std::vector<uint32_t>& candidates);

// CGAL::Polygon_mesh_processing::self_intersections on a Surface_mesh of all
// the faces (those it refuses left out), sorted as above: what
// self_intersecting_face_pairs gives on a mesh closed_oriented_manifold does
// not accept (in self_intersections.cpp).
std::vector<std::pair<uint32_t, uint32_t>> surface_mesh_self_intersections(const TriMesh& mesh);

// The same decisions for every pair of faces, without boxes or the cheaper
// tests (quadratic: for tests on small meshes).
std::vector<std::pair<uint32_t, uint32_t>> all_pairs_self_intersections(const TriMesh& mesh);

}  // namespace nmc::detail
