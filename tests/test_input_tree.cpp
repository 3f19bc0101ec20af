// InputTree (remesh/src/input_tree.cpp): its closest-face search replays
// CGAL's AABB_tree::closest_point_and_primitive with fewer projections, and
// must give the same face and point bit for bit, ties included (the remesher's
// facing checks and flip count read that face, and its output must not move).
#include <catch2/catch.hpp>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <cstring>
#include <random>

#include "shapes.h"

#include "../remesh/src/input_tree.h"

using namespace nmc;

namespace {

using K = CGAL::Simple_cartesian<double>;
using Triangles = std::vector<K::Triangle_3>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>>>;

// CGAL's own answer, built as InputTree builds its tree.
struct Reference {
  Triangles tris;
  Tree tree;
  explicit Reference(const TriMesh& m) {
    for (const Face& f : m.faces) {
      const Vec3 &a = m.points[f[0]], &b = m.points[f[1]], &c = m.points[f[2]];
      tris.emplace_back(K::Point_3(a.x, a.y, a.z), K::Point_3(b.x, b.y, b.z), K::Point_3(c.x, c.y, c.z));
    }
    tree.insert(tris.begin(), tris.end());
    tree.build();
    tree.accelerate_distance_queries();
  }
  std::pair<uint32_t, Vec3> closest(const Vec3& p) const {
    const auto r = tree.closest_point_and_primitive(K::Point_3(p.x, p.y, p.z));
    return {static_cast<uint32_t>(r.second - tris.cbegin()), Vec3(r.first.x(), r.first.y(), r.first.z())};
  }
};

bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Queries near the surface (random offsets along the vertex normals' rough
// direction), above vertices and above edge midpoints: the last two put the
// answer on a vertex or an edge shared by several faces, an exact tie.
std::vector<Vec3> queries(const TriMesh& m, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> q;
  for (size_t i = 0; i < m.points.size(); ++i) {
    const Vec3& p = m.points[i];
    q.push_back(p * 1.05);                                         // above a vertex (convex: it is the answer)
    q.push_back(p + Vec3(u(rng), u(rng), u(rng)) * 0.05);          // near the surface
  }
  for (const Face& f : m.faces) {
    q.push_back((m.points[f[0]] + m.points[f[1]]) * 0.5 * 1.02);    // above an edge
    q.push_back((m.points[f[0]] + m.points[f[1]] + m.points[f[2]]) / 3.0);  // a face's centroid
  }
  return q;
}

void check_against_cgal(const TriMesh& m, uint64_t seed) {
  const detail::InputTree tree(m);
  const Reference ref(m);
  size_t checked = 0, mismatched_face = 0, mismatched_point = 0;
  for (const Vec3& p : queries(m, seed)) {
    const auto want = ref.closest(p);
    mismatched_face += tree.closest_face(p) != want.first;
    mismatched_point += !same_bits(tree.closest_point(p), want.second);
    ++checked;
  }
  CHECK(checked > m.faces.size());
  CHECK(mismatched_face == 0);
  CHECK(mismatched_point == 0);
}

}  // namespace

TEST_CASE("closest_face and closest_point are CGAL's answers, bit for bit, ties included") {
  SECTION("icosphere") { check_against_cgal(test::icosphere(3), 1); }
  SECTION("bumpy sphere") { check_against_cgal(test::bumpy_sphere(3), 2); }
  SECTION("torus, far from the origin") {
    TriMesh t = test::torus(48, 16);
    for (Vec3& p : t.points) p = p + Vec3(1000, -500, 250);  // a large coordinate scale
    check_against_cgal(t, 3);
  }
}

TEST_CASE("closest_face on a query far off the surface is still the nearest face") {
  const TriMesh m = test::icosphere(2);
  const detail::InputTree tree(m);
  const Reference ref(m);
  for (const Vec3& p : {Vec3(10, 0, 0), Vec3(0, -7, 3), Vec3(0.01, 0.02, 0.03)}) CHECK(tree.closest_face(p) == ref.closest(p).first);
}
