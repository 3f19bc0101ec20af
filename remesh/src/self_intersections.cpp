// Self-intersection count through CGAL (nmc/remesh/self_intersections.h).
// CGAL stays in this file and metro.cpp.
#include "nmc/remesh/self_intersections.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <iterator>
#include <utility>
#include <vector>

namespace nmc {

size_t count_self_intersections(const TriMesh& mesh) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using SurfaceMesh = CGAL::Surface_mesh<K::Point_3>;
  using FaceIndex = SurfaceMesh::Face_index;
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> v;
  v.reserve(mesh.points.size());
  for (const Vec3& p : mesh.points) v.push_back(sm.add_vertex(K::Point_3(p.x, p.y, p.z)));
  for (const Face& f : mesh.faces) sm.add_face(v[f[0]], v[f[1]], v[f[2]]);  // refused if non-manifold
  std::vector<std::pair<FaceIndex, FaceIndex>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(sm, std::back_inserter(pairs));
  return pairs.size();
}

}  // namespace nmc
