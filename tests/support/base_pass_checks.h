// Checks shared by the post-passes on a finished base domain: the base edge
// flips (nmc/remesh/base_flips.h) and the base-vertex relocation
// (nmc/remesh/base_relocate.h). Header-only: test files include it.
#pragma once

#include <catch2/catch.hpp>

#include <cstddef>

#include "nmc/remesh/base_domain.h"
#include "shapes.h"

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

}  // namespace nmc::test
