// Self-intersection count through CGAL (nmc/remesh/self_intersections.h).
// CGAL stays in this file and metro.cpp.
#include "nmc/remesh/self_intersections.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <iterator>
#include <utility>
#include <vector>

namespace nmc {

std::vector<std::pair<uint32_t, uint32_t>> self_intersecting_face_pairs(const TriMesh& mesh) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using SurfaceMesh = CGAL::Surface_mesh<K::Point_3>;
  using FaceIndex = SurfaceMesh::Face_index;
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> v;
  v.reserve(mesh.points.size());
  for (const Vec3& p : mesh.points) v.push_back(sm.add_vertex(K::Point_3(p.x, p.y, p.z)));
  std::vector<uint32_t> face_of;  // Surface_mesh face index -> mesh.faces index
  for (uint32_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& F = mesh.faces[f];
    const FaceIndex fi = sm.add_face(v[F[0]], v[F[1]], v[F[2]]);  // refused if non-manifold
    if (fi == SurfaceMesh::null_face()) continue;
    if (face_of.size() <= fi.idx()) face_of.resize(fi.idx() + 1);
    face_of[fi.idx()] = f;
  }
  std::vector<std::pair<FaceIndex, FaceIndex>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(sm, std::back_inserter(pairs));
  std::vector<std::pair<uint32_t, uint32_t>> out;
  out.reserve(pairs.size());
  for (const auto& [a, b] : pairs) out.emplace_back(std::minmax(face_of[a.idx()], face_of[b.idx()]));
  std::sort(out.begin(), out.end());
  return out;
}

size_t count_self_intersections(const TriMesh& mesh) { return self_intersecting_face_pairs(mesh).size(); }

}  // namespace nmc
