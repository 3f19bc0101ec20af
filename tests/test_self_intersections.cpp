// count_self_intersections (nmc/remesh/self_intersections.h), which the
// remesher's report uses for issue 4's "no self-intersections introduced".
#include <catch2/catch.hpp>

#include <algorithm>
#include <iterator>
#include <utility>
#include <vector>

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
