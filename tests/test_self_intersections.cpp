// count_self_intersections (nmc/remesh/self_intersections.h), which the
// remesher's report uses for issue 4's "no self-intersections introduced".
#include <catch2/catch.hpp>

#include <algorithm>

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
