// CGAL AABB_tree over the input triangles (see input_tree.h).
#include "input_tree.h"

#include "box_distance.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>

namespace nmc::detail {
namespace {
using K = CGAL::Simple_cartesian<double>;
using Triangle = K::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Traits = CGAL::AABB_traits<K, Primitive>;
using Tree = CGAL::AABB_tree<Traits>;
using Node = CGAL::AABB_node<Traits>;
K::Point_3 P(const Vec3& v) { return {v.x, v.y, v.z}; }

// Squared distance as CGAL's kernel computes it (squared_distanceC3).
double squared_distance(const K::Point_3& p, const K::Point_3& q) {
  const double dx = p.x() - q.x(), dy = p.y() - q.y(), dz = p.z() - q.z();
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace

struct InputTree::Impl {
  std::vector<Triangle> tris;
  Tree tree;
  // Per triangle: its box, and whether it is fat enough that CGAL's
  // projection onto it lands within rounding of the triangle (`skip_ok`).
  std::vector<CGAL::Bbox_3> boxes;
  std::vector<uint8_t> skip_ok;
  double margin = 0;  // far above the projection's rounding, in length units
};

namespace {

// CGAL's closest_point_and_primitive (Projection_traits under
// AABB_tree::traversal, from the kd-tree hint) step for step: the same
// nodes in the same order, the same replacement rule (a projection no
// farther than the best so far and not equal to it replaces it), so the same
// face on ties. What it saves: the squared radius is kept instead of
// recomputed at every node and leaf, and a fat triangle whose box lies
// farther than the best by more than `margin` is not projected (its
// projection cannot be as near; CGAL projects every leaf of a visited node).
class ClosestFace {
 public:
  ClosestFace(const InputTree::Impl& t, const Tree::Point_and_primitive_id& hint, const K::Point_3& q)
      : t_(t), best_(hint.first), id_(hint.second), r2_(squared_distance(q, hint.first)), r_(std::sqrt(r2_)) {}

  bool go_further() const { return true; }

  void intersection(const K::Point_3& q, const Primitive& pr) {
    const size_t i = static_cast<size_t>(pr.id() - t_.tris.cbegin());
    if (t_.skip_ok[i]) {
      const double b2 = box_squared_distance(q, t_.boxes[i]);
      if (b2 > r2_ && std::sqrt(b2) > r_ + t_.margin) return;
    }
    const K::Point_3 c = K::Construct_projected_point_3()(pr.datum(), q);
    const double d2 = squared_distance(q, c);
    if (d2 > r2_ || c == best_) return;
    best_ = c;
    id_ = pr.id();
    r2_ = d2;
    r_ = std::sqrt(d2);
  }

  bool do_intersect(const K::Point_3& q, const Node& node) const { return box_squared_distance(q, node.bbox()) <= r2_; }

  Iterator id() const { return id_; }
  const K::Point_3& point() const { return best_; }

 private:
  const InputTree::Impl& t_;
  K::Point_3 best_;
  Iterator id_;
  double r2_, r_;
};

}  // namespace

InputTree::InputTree(const TriMesh& mesh) : impl_(new Impl) {
  impl_->tris.reserve(mesh.faces.size());
  double scale = 0;
  for (const Face& f : mesh.faces) {
    impl_->tris.emplace_back(P(mesh.points[f[0]]), P(mesh.points[f[1]]), P(mesh.points[f[2]]));
    const Triangle& t = impl_->tris.back();
    impl_->boxes.push_back(t.bbox());
    // Fat: area at least 1e-3 of the squared longest edge (no sliver, whose
    // supporting plane CGAL computes inaccurately).
    const Vec3 &a = mesh.points[f[0]], &b = mesh.points[f[1]], &c = mesh.points[f[2]];
    const double l2 = std::max({squared_norm(b - a), squared_norm(c - b), squared_norm(a - c)});
    const double area2 = squared_norm(cross(b - a, c - a));  // (2·area)²
    impl_->skip_ok.push_back(l2 > 0 && area2 >= 1e-6 * l2 * l2);
    for (const Vec3* p : {&a, &b, &c}) scale = std::max({scale, std::fabs(p->x), std::fabs(p->y), std::fabs(p->z)});
  }
  impl_->margin = 1e-9 * scale;
  impl_->tree.insert(impl_->tris.begin(), impl_->tris.end());
  impl_->tree.build();
  impl_->tree.accelerate_distance_queries();
}

InputTree::~InputTree() = default;

uint32_t InputTree::closest_face(const Vec3& p) const {
  const K::Point_3 q = P(p);
  ClosestFace search(*impl_, impl_->tree.best_hint(q), q);
  impl_->tree.traversal(q, search);
  return static_cast<uint32_t>(search.id() - impl_->tris.cbegin());
}

Vec3 InputTree::closest_point(const Vec3& p) const {
  const K::Point_3 q = P(p);
  ClosestFace search(*impl_, impl_->tree.best_hint(q), q);
  impl_->tree.traversal(q, search);
  return Vec3(search.point().x(), search.point().y(), search.point().z());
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
