// CGAL AABB_tree over the input triangles (see input_tree.h).
#include "input_tree.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

namespace nmc::detail {
namespace {
using K = CGAL::Simple_cartesian<double>;
using Triangle = K::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
K::Point_3 P(const Vec3& v) { return {v.x, v.y, v.z}; }
}  // namespace

struct InputTree::Impl {
  std::vector<Triangle> tris;
  Tree tree;
};

InputTree::InputTree(const TriMesh& mesh) : impl_(new Impl) {
  impl_->tris.reserve(mesh.faces.size());
  for (const Face& f : mesh.faces)
    impl_->tris.emplace_back(P(mesh.points[f[0]]), P(mesh.points[f[1]]), P(mesh.points[f[2]]));
  impl_->tree.insert(impl_->tris.begin(), impl_->tris.end());
  impl_->tree.build();
  impl_->tree.accelerate_distance_queries();
}

InputTree::~InputTree() = default;

uint32_t InputTree::closest_face(const Vec3& p) const {
  auto r = impl_->tree.closest_point_and_primitive(P(p));
  return static_cast<uint32_t>(r.second - impl_->tris.cbegin());
}

Vec3 InputTree::closest_point(const Vec3& p) const {
  auto q = impl_->tree.closest_point(P(p));
  return Vec3(q.x(), q.y(), q.z());
}

std::vector<double> InputTree::line_hits(const Vec3& s, const Vec3& d) const {
  K::Line_3 line(P(s), K::Vector_3(d.x, d.y, d.z));
  std::vector<Tree::Intersection_and_primitive_id<K::Line_3>::Type> out;
  impl_->tree.all_intersections(line, std::back_inserter(out));
  std::vector<double> ts;
  const double dd = d.x * d.x + d.y * d.y + d.z * d.z;
  for (const auto& r : out) {
    if (const K::Point_3* q = boost::get<K::Point_3>(&r.first)) {
      ts.push_back(((q->x() - s.x) * d.x + (q->y() - s.y) * d.y + (q->z() - s.z) * d.z) / dd);
    } else if (const K::Segment_3* g = boost::get<K::Segment_3>(&r.first)) {
      K::Point_3 m = CGAL::midpoint(g->source(), g->target());
      ts.push_back(((m.x() - s.x) * d.x + (m.y() - s.y) * d.y + (m.z() - s.z) * d.z) / dd);
    }
  }
  return ts;
}

}  // namespace nmc::detail
