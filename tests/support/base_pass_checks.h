// Checks shared by the post-passes on a finished base domain: the base edge
// flips (nmc/remesh/base_flips.h) and the base-vertex relocation
// (nmc/remesh/base_relocate.h). Header-only: test files include it.
#pragma once

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstddef>
#include <vector>

#include "nmc/remesh/base_domain.h"
#include "shapes.h"
#include "../../remesh/src/maps_geometry.h"

namespace nmc::test {

// `pass(mesh, domain, enabled, &changes)` runs the pass with its options'
// `enabled` set and reports how many flips or moves it made (changes may be
// null). Off, the pass must leave the base exactly as it was; on, it must
// refuse a parameterization that does not fit the input (one vertex short).
template <typename Pass>
void check_base_pass_off_and_refusal(Pass pass) {
  const TriMesh mesh = bumpy_sphere(3);
  BaseDomainOptions bo;
  bo.base_vertices = 40;
  auto r = build_base_domain(mesh, bo);
  REQUIRE(r.is_ok());
  BaseDomain d = *r;
  size_t changes = 1;
  REQUIRE(pass(mesh, d, false, &changes).is_ok());
  CHECK(changes == 0);
  CHECK(d.base.points == r->base.points);
  CHECK(d.base.faces == r->base.faces);
  d.input_param.pop_back();
  CHECK(!pass(mesh, d, true, nullptr).is_ok());
}

// The base faces' qualities (4√3·area / Σ edge²), sorted: both passes make
// this vector grow lexicographically.
inline std::vector<double> sorted_base_qualities(const TriMesh& base) {
  std::vector<double> q;
  for (const Face& F : base.faces)
    q.push_back(maps::triangle_quality(base.points[F[0]], base.points[F[1]], base.points[F[2]]));
  std::sort(q.begin(), q.end());
  return q;
}

// Base faces that carry no input vertex (only input triangles passing through).
inline size_t empty_base_faces(const BaseDomain& d) {
  std::vector<size_t> carried(d.base.faces.size(), 0);
  for (const BaryPoint& p : d.input_param) ++carried[p.face];
  return size_t(std::count(carried.begin(), carried.end(), size_t(0)));
}

// After a pass: still a valid domain for the global parameterization, no
// worse than `before` by every count of check_parameterization (`after`),
// and no more base faces without an input vertex than the `empty_before`
// of the domain it started from (a simplification can leave one: the lazy
// heap's base of genus_slab(3) at 100 vertices).
inline void check_base_pass_kept_domain(const TriMesh& mesh, const BaseDomain& d, const ParamCheck& before,
                                        const ParamCheck& after, size_t empty_before) {
  REQUIRE(d.input_param.size() == mesh.points.size());
  CHECK(after.vertices_outside == 0);
  // Base vertices still sit exactly at a corner of their face.
  for (uint32_t b = 0; b < d.base_to_input.size(); ++b) {
    const BaryPoint& p = d.input_param[d.base_to_input[b]];
    int corner = -1;
    for (int k = 0; k < 3; ++k)
      if (d.base.faces[p.face][k] == b) corner = k;
    REQUIRE(corner >= 0);
    CHECK(p.b[corner] == 1.0);
  }
  // No new parameter-domain flips, crossings or failures.
  CHECK(after.flipped_triangles <= before.flipped_triangles);
  CHECK(after.degenerate_triangles <= before.degenerate_triangles);
  CHECK(after.unchecked_triangles <= before.unchecked_triangles);
  CHECK(after.crossing_curves <= before.crossing_curves);
  CHECK(after.base_flipped_faces <= before.base_flipped_faces);
  CHECK(d.curve_failures == 0);
  CHECK(d.curves.size() == 3 * d.base.faces.size() / 2);
  // No base face newly without input vertices.
  CHECK(empty_base_faces(d) <= empty_before);
  // The last snapshot follows the base.
  REQUIRE(!d.snapshots.empty());
  CHECK(d.snapshots.back().mesh.points == d.base.points);
  CHECK(d.snapshots.back().mesh.faces == d.base.faces);
}

// `check(mesh, request, name)` on the generated shapes both passes are
// tested on; returns the summed number of changes it reports.
template <typename Check>
size_t run_on_generated_shapes(Check check) {
  size_t changes = 0;
  changes += check(icosphere(4), 40, "icosphere(4)");
  changes += check(torus(48, 24), 60, "torus");
  changes += check(bumpy_sphere(4), 60, "bumpy_sphere(4)");
  changes += check(genus_slab(3), 100, "genus_slab(3)");
  changes += check(torus(96, 12, 1.0, 0.06), 24, "thin torus");
  return changes;
}

}  // namespace nmc::test
