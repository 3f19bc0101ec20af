// count_self_intersections (nmc/remesh/self_intersections.h), which the
// remesher's report uses for issue 4's "no self-intersections introduced".
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <utility>
#include <vector>

#include "../remesh/src/manifold_self_intersections.h"
#include "nmc/remesh/mesh_io.h"
#include "nmc/remesh/self_intersections.h"
#include "shapes.h"

using namespace nmc;

TEST_CASE("closed embedded surfaces have no self-intersections") {
  CHECK(count_self_intersections(test::icosphere(3)) == 0);
  CHECK(count_self_intersections(test::torus(24, 12)) == 0);
  CHECK(count_self_intersections(test::genus_slab(3)) == 0);
  CHECK(count_self_intersections(test::two_components(2)) == 0);
}

TEST_CASE("overlapping components and a pushed-through vertex are counted") {
  const TriMesh a = test::icosphere(2);
  const TriMesh overlap = test::merged(a, test::translated(a, {1.0, 0.0, 0.0}));
  REQUIRE(validate_closed_manifold(overlap).is_ok());  // valid topology, but the spheres cross
  CHECK(count_self_intersections(overlap) > 0);
  CHECK(count_self_intersections(test::merged(a, test::translated(a, {2.5, 0.0, 0.0}))) == 0);

  // One vertex of a sphere pushed through to the far side: its fan crosses faces there.
  TriMesh dent = test::icosphere(2);
  dent.points[0] = dent.points[0] * -1.5;
  CHECK(count_self_intersections(dent) > 0);
}

TEST_CASE("self_intersecting_face_pairs names faces of the two crossing spheres") {
  const TriMesh a = test::icosphere(2);
  const TriMesh overlap = test::merged(a, test::translated(a, {1.0, 0.0, 0.0}));
  const auto pairs = self_intersecting_face_pairs(overlap);
  REQUIRE(!pairs.empty());
  CHECK(pairs.size() == count_self_intersections(overlap));
  CHECK(std::is_sorted(pairs.begin(), pairs.end()));
  // merged() puts a's faces first: every crossing pair has one face of each sphere.
  for (const auto& [f, g] : pairs) {
    CHECK(f < g);
    CHECK(f < a.faces.size());
    CHECK(g >= a.faces.size());
  }
}

namespace {

// The faces of `mesh` with a corner in `vertices`.
std::vector<uint32_t> faces_around(const TriMesh& mesh, const std::vector<uint32_t>& vertices) {
  std::vector<uint32_t> out;
  for (uint32_t f = 0; f < mesh.faces.size(); ++f)
    for (uint32_t v : mesh.faces[f])
      if (std::find(vertices.begin(), vertices.end(), v) != vertices.end()) {
        out.push_back(f);
        break;
      }
  return out;
}

using Pairs = std::vector<std::pair<uint32_t, uint32_t>>;

// The whole-mesh pairs with both faces in `faces`.
Pairs whole_mesh_pairs_among(const TriMesh& mesh, const std::vector<uint32_t>& faces) {
  Pairs out;
  for (const auto& p : self_intersecting_face_pairs(mesh)) {
    const bool in = std::find(faces.begin(), faces.end(), p.first) != faces.end() &&
                    std::find(faces.begin(), faces.end(), p.second) != faces.end();
    if (in) out.push_back(p);
  }
  return out;
}

Pairs minus(const Pairs& a, const Pairs& b) {
  Pairs out;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

}  // namespace

TEST_CASE("NewIntersections finds the pairs the whole mesh gains as vertices move") {
  // Two crossing spheres (pairs far from the moved vertices stay) whose
  // second sphere has vertices pushed through to its far side and one moved
  // onto a neighbour (degenerate faces): the moved vertices' fans cross faces
  // that are neither theirs nor near them before the move. The pairs new
  // after the move, as the finest-level line fallback's guard asks for them,
  // must be those the whole mesh gives, with all moves made or only some.
  const TriMesh a = test::icosphere(2);
  const TriMesh before = test::merged(a, test::translated(a, {1.0, 0.0, 0.0}));
  TriMesh after = before;
  const uint32_t n = uint32_t(a.points.size());
  const std::vector<uint32_t> moved = {n + 0, n + 7, n + 40, n + 41};
  const Vec3 centre(1.0, 0.0, 0.0);
  for (uint32_t v : moved) after.points[v] = centre + (after.points[v] - centre) * -1.5;
  // One more vertex onto a neighbour: its faces become degenerate.
  const uint32_t flat = faces_around(after, {n + 100}).front();
  const Face& F = after.faces[flat];
  after.points[n + 100] = after.points[F[0] == n + 100 ? F[1] : F[0]];
  std::vector<uint32_t> all_moved = moved;
  all_moved.push_back(n + 100);
  const std::vector<uint32_t> faces = faces_around(after, all_moved);

  const NewIntersections guard(before, after);
  const Pairs whole_fresh = minus(self_intersecting_face_pairs(after), self_intersecting_face_pairs(before));
  REQUIRE(!whole_fresh.empty());
  CHECK(guard.fresh(after) == whole_fresh);
  // Among them pairs with a face not around a moved vertex, and the degenerate face alone.
  CHECK(std::count(whole_fresh.begin(), whole_fresh.end(), std::make_pair(flat, flat)) == 1);
  size_t far = 0;
  for (const auto& [f, g] : whole_fresh)
    far += std::find(faces.begin(), faces.end(), f) == faces.end() ||
           std::find(faces.begin(), faces.end(), g) == faces.end();
  CHECK(far > 0);
  // Two of the moves put back.
  TriMesh some = after;
  for (uint32_t v : {n + 7, n + 100}) some.points[v] = before.points[v];
  const Pairs some_fresh = minus(self_intersecting_face_pairs(some), self_intersecting_face_pairs(before));
  REQUIRE(!some_fresh.empty());
  CHECK(some_fresh != whole_fresh);
  CHECK(guard.fresh(some) == some_fresh);
  CHECK(guard.fresh(before).empty());
}

TEST_CASE("self_intersecting_face_pairs_among keeps the whole mesh's pairs within the subset") {
  const TriMesh a = test::icosphere(2);
  const TriMesh overlap = test::merged(a, test::translated(a, {1.0, 0.0, 0.0}));
  std::vector<uint32_t> subset;
  for (uint32_t f = 0; f < overlap.faces.size(); f += 3) subset.push_back(f);
  const Pairs among = self_intersecting_face_pairs_among(overlap, subset);
  REQUIRE(!among.empty());
  CHECK(among == whole_mesh_pairs_among(overlap, subset));
  CHECK(self_intersecting_face_pairs_among(overlap, {}).empty());
}

namespace {

// A mesh whose faces cross in every way the test tells apart: an icosphere
// with its vertices pushed in and out by a fixed pseudo-random amount (faces
// sharing a corner fold through each other, distant ones cross), one vertex
// moved onto a neighbour (two degenerate faces) and one pushed through the
// sphere, beside a second sphere crossing it.
TriMesh crumpled() {
  TriMesh m = test::icosphere(2);
  uint32_t state = 12345;
  for (Vec3& p : m.points) {
    state = state * 1103515245u + 12345u;
    const double t = double((state >> 8) & 0xffff) / 65535.0;  // [0, 1]
    p = p * (0.55 + 0.9 * t);
  }
  const Face F = m.faces[10];
  m.points[F[0]] = m.points[F[1]];
  m.points[F[2] == 0 ? 1 : 0] = m.points[F[2] == 0 ? 1 : 0] * -1.2;
  return test::merged(m, test::translated(test::icosphere(1), {0.8, 0.0, 0.0}));
}

// An octahedron whose -z corner is moved into the plane of face (+x, +y, +z),
// on its side of edge (+x, +y): the two faces on that edge overlap in a plane.
TriMesh folded_octahedron() {
  TriMesh m;
  m.points = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  m.faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  m.points[5] = {0.2, 0.2, 0.6};  // x + y + z = 1
  return m;
}

}  // namespace

TEST_CASE("the manifold path gives CGAL's Surface_mesh pairs and the all-pairs pairs") {
  const TriMesh a = test::icosphere(2);
  TriMesh dent = a;
  dent.points[0] = dent.points[0] * -1.5;
  const TriMesh meshes[] = {crumpled(), folded_octahedron(), test::merged(a, test::translated(a, {1.0, 0.0, 0.0})),
                            dent, test::torus(24, 12)};
  for (const TriMesh& m : meshes) {
    REQUIRE(validate_closed_manifold(m).is_ok());
    REQUIRE(detail::closed_oriented_manifold(m));
    const Pairs brute = detail::all_pairs_self_intersections(m);
    CHECK(detail::surface_mesh_self_intersections(m) == brute);
    CHECK(detail::manifold_self_intersections(m, 1) == brute);
    CHECK(detail::manifold_self_intersections(m, 2) == brute);
    CHECK(self_intersecting_face_pairs(m, 2) == brute);
  }
  // The crumpled sphere has pairs of every kind: two degenerate faces, faces
  // sharing an edge (coplanar folds are rare there), faces sharing a corner,
  // and faces apart.
  const TriMesh c = crumpled();
  const Pairs pairs = detail::manifold_self_intersections(c, 2);
  size_t degenerate = 0, corner = 0, apart = 0;
  for (const auto& [f, g] : pairs) {
    int shared = 0;
    for (uint32_t u : c.faces[f])
      for (uint32_t v : c.faces[g]) shared += u == v;
    degenerate += f == g;
    corner += f != g && shared == 1;
    apart += shared == 0;
  }
  CHECK(degenerate == 2);
  CHECK(corner > 0);
  CHECK(apart > 0);
  // The fold: faces 0 and 4 share edge (+x, +y) and overlap; the torus none.
  const Pairs fold = detail::manifold_self_intersections(folded_octahedron(), 1);
  CHECK(std::count(fold.begin(), fold.end(), std::make_pair(0u, 4u)) == 1);
  CHECK(detail::manifold_self_intersections(test::torus(24, 12), 2).empty());
}

TEST_CASE("meshes that are not closed oriented manifolds take CGAL's Surface_mesh path") {
  TriMesh open = test::icosphere(1);
  open.faces.pop_back();
  CHECK(!detail::closed_oriented_manifold(open));
  // Two spheres sharing a vertex (a pinch): the faces around it form two cycles.
  const TriMesh a = test::icosphere(1);
  TriMesh pinch = test::merged(a, test::translated(a, {2.0, 0.0, 0.0}));
  const uint32_t n = uint32_t(a.points.size());
  for (Face& F : pinch.faces)
    for (uint32_t& v : F)
      if (v == n) v = 0;
  CHECK(!detail::closed_oriented_manifold(pinch));
  CHECK(self_intersecting_face_pairs(pinch) == detail::surface_mesh_self_intersections(pinch));
  TriMesh reversed = test::icosphere(1);
  std::swap(reversed.faces[0][1], reversed.faces[0][2]);  // an edge twice in one direction
  CHECK(!detail::closed_oriented_manifold(reversed));
  CHECK(detail::closed_oriented_manifold(test::genus_slab(2)));
}

TEST_CASE("PairsNear gives the whole mesh's pairs with one of the faces asked about") {
  // On a closed oriented manifold PairsNear tests only the faces asked about
  // against those near them (manifold_pairs_with): the pairs must be the
  // whole mesh's with one of those faces, before and after a vertex moves.
  TriMesh m = crumpled();
  double edge = 0;
  for (const Face& F : m.faces) edge += norm(m.points[F[1]] - m.points[F[0]]);
  const Pairs all = self_intersecting_face_pairs(m);
  REQUIRE(all.size() > 20);
  std::vector<uint32_t> focus;
  for (size_t k = 0; k < all.size(); k += 10) focus.push_back(all[k].second);
  PairsNear near(m, 2 * edge / double(m.faces.size()), focus, 3);
  auto whole_with = [&m](const std::vector<uint32_t>& faces) {
    Pairs out;
    for (const auto& p : self_intersecting_face_pairs(m))
      if (std::find(faces.begin(), faces.end(), p.first) != faces.end() ||
          std::find(faces.begin(), faces.end(), p.second) != faces.end())
        out.push_back(p);
    return out;
  };
  const Pairs first = whole_with(focus);
  REQUIRE(!first.empty());
  CHECK(near.pairs(focus) == first);
  // A corner of a focus face pushed through to the far side of the sphere.
  const uint32_t v = m.faces[focus[0]][0];
  m.points[v] = m.points[v] * -1.3;
  const std::vector<uint32_t> around = faces_around(m, {v});
  for (uint32_t f : around) near.moved(f);
  const Pairs after = whole_with(around);
  REQUIRE(!after.empty());
  CHECK(near.pairs(around) == after);
}

namespace {

// A crumpled icosphere with its corners snapped to a grid `step` wide
// (coplanar, collinear and coincident corners: degenerate faces, folds onto
// a neighbour's plane, touching at a corner or an edge), beside a copy moved
// by one step (faces touching the copy's in a plane).
TriMesh snapped(int subdivisions, uint32_t seed, double step) {
  TriMesh m = test::icosphere(subdivisions);
  uint32_t state = seed;
  auto next = [&state] {
    state = state * 1103515245u + 12345u;
    return double((state >> 8) & 0xffff) / 65535.0;  // [0, 1]
  };
  for (Vec3& p : m.points) {
    p = p * (0.4 + 1.2 * next());
    p = {std::round((p.x + 0.3 * (next() - 0.5)) / step) * step, std::round((p.y + 0.3 * (next() - 0.5)) / step) * step,
         std::round((p.z + 0.3 * (next() - 0.5)) / step) * step};
  }
  return test::merged(m, test::translated(m, {step, 0.0, 0.0}));
}

}  // namespace

TEST_CASE("the manifold path gives CGAL's Surface_mesh pairs on meshes snapped to a grid") {
  size_t kinds[4] = {0, 0, 0, 0};  // degenerate, shared edge, shared corner, apart
  for (uint32_t seed = 1; seed <= 24; ++seed) {
    const TriMesh m = snapped(1, seed, seed % 2 ? 0.25 : 0.5);
    REQUIRE(detail::closed_oriented_manifold(m));
    const Pairs cgal = detail::surface_mesh_self_intersections(m);
    CHECK(detail::all_pairs_self_intersections(m) == cgal);
    CHECK(detail::manifold_self_intersections(m, 1) == cgal);
    CHECK(detail::manifold_self_intersections(m, 2) == cgal);
    for (const auto& [f, g] : cgal) {
      int shared = 0;
      for (uint32_t u : m.faces[f])
        for (uint32_t v : m.faces[g]) shared += u == v;
      ++kinds[f == g ? 0 : shared == 2 ? 1 : shared == 1 ? 2 : 3];
    }
  }
  for (size_t k : kinds) CHECK(k > 0);
}

// The two threads each sort and partition their own boxes (CGAL's box
// intersection reorders its ranges in place): on a mesh with many boxes
// across the median, repeated runs on 2 threads give the 1-thread pairs.
TEST_CASE("manifold_self_intersections on 2 threads gives the 1-thread pairs") {
  const TriMesh m = snapped(3, 7, 0.125);
  REQUIRE(detail::closed_oriented_manifold(m));
  const Pairs one = detail::manifold_self_intersections(m, 1);
  REQUIRE(one.size() > 1000);
  for (int run = 0; run < 30; ++run) CHECK(detail::manifold_self_intersections(m, 2) == one);
}
