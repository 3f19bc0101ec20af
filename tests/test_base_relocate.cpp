// Base-vertex relocation after stages 1–2 of "Normal Meshes" (Guskov et al.,
// SIGGRAPH 2000, §3; nmc/remesh/base_relocate.h): the relocated base is still
// a valid domain for the global parameterization, its vertices are still
// input vertices, and its faces are better by the measure the pass optimises.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cstdio>

#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/base_flips.h"
#include "nmc/remesh/base_relocate.h"
#include "nmc/remesh/mesh_io.h"
#include "nmc/remesh/normal_remesh.h"
#include "base_pass_checks.h"
#include "shapes.h"

using namespace nmc;

namespace {

using test::sorted_base_qualities;

// Builds the base of `mesh` at `request` vertices (flipped, as the remesher
// does), relocates with the quality objective and checks the result. Returns
// the number of moves.
size_t check_relocation(const TriMesh& mesh, size_t request, const char* name) {
  BaseDomainOptions bo;
  bo.base_vertices = request;
  auto r = build_base_domain(mesh, bo);
  REQUIRE(r.is_ok());
  BaseDomain d = std::move(*r);
  REQUIRE(improve_base_shape(mesh, d, BaseFlipOptions()).is_ok());
  const ParamCheck before = check_parameterization(mesh, d);
  const size_t empty_before = test::empty_base_faces(d);
  const std::vector<double> q_before = sorted_base_qualities(d.base);
  const std::vector<Face> faces_before = d.base.faces;
  const std::vector<Vec3> points_before = d.base.points;
  BaseRelocateOptions o;
  o.enabled = true;
  BaseRelocateStats st;
  REQUIRE(relocate_base_vertices(mesh, d, o, &st).is_ok());
  const ParamCheck after = check_parameterization(mesh, d);
  std::printf("%-16s base=%zu moves=%zu refused=%zu rounds=%d min_q %.3f -> %.3f flipped %zu -> %zu crossings %zu -> %zu\n",
              name, d.base.points.size(), st.moves, st.refused_by_check, st.rounds, q_before.front(),
              sorted_base_qualities(d.base).front(), before.flipped_triangles, after.flipped_triangles,
              before.crossing_curves, after.crossing_curves);
  INFO(name);
  test::check_base_pass_kept_domain(mesh, d, before, after, empty_before);
  // The faces are kept; base vertices are input vertices and both maps agree.
  CHECK(d.base.faces == faces_before);
  size_t moved = 0;
  for (uint32_t b = 0; b < d.base_to_input.size(); ++b) {
    const uint32_t u = d.base_to_input[b];
    REQUIRE(u < mesh.points.size());
    CHECK(d.input_to_base[u] == b);
    CHECK(d.base.points[b] == mesh.points[u]);
    if (!(d.base.points[b] == points_before[b])) ++moved;
  }
  size_t base_marked = 0;
  for (uint32_t x : d.input_to_base) base_marked += x != BaseDomain::kNotBase;
  CHECK(base_marked == d.base.points.size());
  CHECK(moved <= st.moves);  // a vertex can move in several rounds
  CHECK((moved > 0) == (st.moves > 0));
  // The criterion: each move raises its fan's smallest quality, so the
  // sorted quality vector grows lexicographically, strictly if anything moved.
  const std::vector<double> q_after = sorted_base_qualities(d.base);
  if (st.moves) {
    CHECK(std::lexicographical_compare(q_before.begin(), q_before.end(), q_after.begin(), q_after.end()));
  } else {
    CHECK(q_after == q_before);
  }
  return st.moves;
}

}  // namespace

TEST_CASE("base relocation keeps a valid domain on generated shapes", "[base_relocate]") {
  const size_t moves = test::run_on_generated_shapes(check_relocation);
  // The pass does something on these shapes (else the checks above are idle).
  CHECK(moves > 0);
}

TEST_CASE("base relocation is off by default, and a no-op when off", "[base_relocate]") {
  CHECK(!NormalRemeshOptions().base_relocate.enabled);
  test::check_base_pass_off_and_refusal([](const TriMesh& mesh, BaseDomain& d, bool enabled, size_t* moves) {
    BaseRelocateOptions o;
    o.enabled = enabled;
    BaseRelocateStats st;
    const Status s = relocate_base_vertices(mesh, d, o, &st);
    if (moves) *moves = st.moves;
    return s;
  });
}

TEST_CASE("base relocation on a mesh read from a file", "[base_relocate]") {
  auto m = read_mesh(NMC_TEST_DATA_DIR "/demo.off");
  REQUIRE(m.is_ok());
  check_relocation(*m, 40, "demo.off");
}
