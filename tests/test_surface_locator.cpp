// Surface point of a parameter point (remesh/src/surface_locator.cpp): the
// map the piercing stage uses for its parametric midpoints.
#include <catch2/catch.hpp>
#include <cmath>

#include "nmc/remesh/base_domain.h"
#include "shapes.h"

#include "../remesh/src/param_charts.h"
#include "../remesh/src/param_overlay.h"

using namespace nmc;

TEST_CASE("a parameter point in a patch without input pieces lands on its base triangle, not the origin") {
  // A base face can end up with no input piece (femur at 216 base vertices
  // had 3; their parametric midpoints were the origin, 0.38 of the diagonal
  // away, and the remesh error went 12x up). Simulated here by emptying one
  // patch of a sound overlay.
  const TriMesh input = test::icosphere(2);
  BaseDomainOptions bo;
  bo.base_vertices = 12;
  const StatusOr<BaseDomain> dom = build_base_domain(input, bo);
  REQUIRE(dom.is_ok());
  detail::BaseCharts charts(dom->base);
  detail::Overlay ov = detail::build_overlay(input, charts, dom->input_param, 1);
  detail::build_grids(ov);
  const uint32_t f = 0;
  REQUIRE(!ov.patches[f].tris.empty());
  const Face& B = dom->base.faces[f];
  const Vec3 &a = dom->base.points[B[0]], &b = dom->base.points[B[1]], &c = dom->base.points[B[2]];
  const double size = norm(b - a) + norm(c - b) + norm(a - c);
  const BaryPoint centre{f, {1.0 / 3, 1.0 / 3, 1.0 / 3}};
  const Vec3 centroid = (a + b + c) / 3.0;
  // With its pieces, the surface point is near the base triangle's centre
  // (the sphere bulges a little over its chord), far from the origin.
  const Vec3 with = detail::surface_point(ov, centre).point;
  CHECK(norm(with - centroid) < 0.1 * size);
  CHECK(norm(with) > 0.9);
  ov.patches[f].tris.clear();
  ov.patches[f].tri_input.clear();
  detail::build_grids(ov);
  const Vec3 without = detail::surface_point(ov, centre).point;
  CHECK(std::isfinite(without.x));
  CHECK(norm(without - centroid) < 1e-9 * size);
}
