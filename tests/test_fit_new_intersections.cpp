// FitNewIntersections (remesh/src/fit_new_intersections.h), the finest fit's
// no_new_intersections guard: each call's pairs must be those the two
// whole-mesh tests give (self_intersecting_face_pairs of now minus those of
// before), as every vertex moves at the first call and a few at each later
// one, on a closed oriented manifold and on a mesh that is not one.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <utility>
#include <vector>

#include "../remesh/src/fit_new_intersections.h"
#include "nmc/remesh/mesh_io.h"
#include "nmc/remesh/self_intersections.h"
#include "shapes.h"

using namespace nmc;

namespace {

using Pairs = std::vector<std::pair<uint32_t, uint32_t>>;

Pairs whole_fresh(const TriMesh& now, const TriMesh& before) {
  const Pairs a = self_intersecting_face_pairs(now), b = self_intersecting_face_pairs(before);
  Pairs out;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

// Two crossing spheres (pairs before the moves) with every vertex of the
// second moved a little off its sphere and a few pushed through it.
void moves(const TriMesh& before, uint32_t first, TriMesh& after, std::vector<uint32_t>& pushed) {
  after = before;
  const Vec3 centre(1.0, 0.0, 0.0);
  for (uint32_t v = first; v < after.points.size(); ++v)
    after.points[v] = centre + (after.points[v] - centre) * (1.0 + 0.02 * std::sin(7.0 * v));
  pushed = {first + 0, first + 7, first + 40, first + 41};
  for (uint32_t v : pushed) after.points[v] = centre + (before.points[v] - centre) * -1.5;
}

}  // namespace

TEST_CASE("FitNewIntersections gives the whole-mesh tests' new pairs call after call", "[finest_fit]") {
  const TriMesh a = test::icosphere(2);
  const TriMesh before = test::merged(a, test::translated(a, {1.0, 0.0, 0.0}));
  REQUIRE(validate_closed_manifold(before).is_ok());
  REQUIRE(!self_intersecting_face_pairs(before).empty());
  const uint32_t n = uint32_t(a.points.size());
  TriMesh now;
  std::vector<uint32_t> pushed;
  moves(before, n, now, pushed);

  for (int threads : {1, 2}) {
    detail::FitNewIntersections guard(before, threads);
    const Pairs first = whole_fresh(now, before);
    REQUIRE(!first.empty());
    CHECK(guard.fresh(now) == first);
    // Some moves put back, one at a time (as the fit reverts offsets).
    TriMesh some = now;
    for (uint32_t v : {pushed[1], pushed[3]}) {
      some.points[v] = before.points[v];
      const Pairs expect = whole_fresh(some, before);
      CHECK(expect != first);
      CHECK(guard.fresh(some) == expect);
    }
    // A vertex onto a neighbour (degenerate faces), then no move at all.
    some.points[n + 100] = some.points[n + 101];
    const Pairs degenerate = whole_fresh(some, before);
    CHECK(guard.fresh(some) == degenerate);
    CHECK(guard.fresh(some) == degenerate);
    CHECK(std::any_of(degenerate.begin(), degenerate.end(), [](const auto& p) { return p.first == p.second; }));
    // Every move put back.
    CHECK(guard.fresh(before).empty());
  }
}

TEST_CASE("FitNewIntersections tests whole meshes that are not closed oriented manifolds", "[finest_fit]") {
  // The crossing spheres with one face of the second removed (an open surface).
  const TriMesh a = test::icosphere(2);
  TriMesh before = test::merged(a, test::translated(a, {1.0, 0.0, 0.0}));
  before.faces.pop_back();
  REQUIRE(!validate_closed_manifold(before).is_ok());
  const uint32_t n = uint32_t(a.points.size());
  TriMesh now;
  std::vector<uint32_t> pushed;
  moves(before, n, now, pushed);
  detail::FitNewIntersections guard(before, 2);
  const Pairs first = whole_fresh(now, before);
  REQUIRE(!first.empty());
  CHECK(guard.fresh(now) == first);
  now.points[pushed[0]] = before.points[pushed[0]];
  CHECK(guard.fresh(now) == whole_fresh(now, before));
}
