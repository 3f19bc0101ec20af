// Edge flips of the base mesh after stages 1–2 of "Normal Meshes" (Guskov
// et al., SIGGRAPH 2000, §3; nmc/remesh/base_flips.h): the flipped base is
// still a valid domain for the global parameterization, and its triangle
// shapes are better by the criterion the pass optimises.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cstdio>
#include <set>

#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/base_flips.h"
#include "nmc/remesh/mesh_io.h"
#include "nmc/remesh/normal_remesh.h"
#include "base_pass_checks.h"
#include "shapes.h"

using namespace nmc;

namespace {

int euler(const TriMesh& m) {
  std::set<std::pair<uint32_t, uint32_t>> edges;
  for (const Face& f : m.faces)
    for (int k = 0; k < 3; ++k) edges.insert(std::minmax(f[k], f[(k + 1) % 3]));
  return int(m.points.size()) - int(edges.size()) + int(m.faces.size());
}

using test::sorted_base_qualities;

// Flips the base of `mesh` at `request` vertices; checks the result is a
// valid domain, no worse than before by every count of check_parameterization,
// with a better sorted quality vector. Returns the number of flips.
size_t check_flips(const TriMesh& mesh, size_t request, const char* name) {
  BaseDomainOptions bo;
  bo.base_vertices = request;
  auto r = build_base_domain(mesh, bo);
  REQUIRE(r.is_ok());
  BaseDomain d = std::move(*r);
  const ParamCheck before = check_parameterization(mesh, d);
  const size_t empty_before = test::empty_base_faces(d);
  const std::vector<double> q_before = sorted_base_qualities(d.base);
  const std::vector<Face> faces_before = d.base.faces;
  BaseFlipOptions fo;
  fo.enabled = true;
  BaseFlipStats st;
  REQUIRE(improve_base_shape(mesh, d, fo, &st).is_ok());
  const ParamCheck after = check_parameterization(mesh, d);
  std::printf("%-16s base=%zu flips=%zu refused=%zu rounds=%d min_q %.3f -> %.3f flipped %zu -> %zu crossings %zu -> %zu\n",
              name, d.base.points.size(), st.flips, st.refused_by_check, st.rounds, st.min_quality_before,
              st.min_quality_after, before.flipped_triangles, after.flipped_triangles, before.crossing_curves,
              after.crossing_curves);
  INFO(name);
  test::check_base_pass_kept_domain(mesh, d, before, after, empty_before);
  // Topology kept.
  CHECK(after.base_euler == before.base_euler);
  CHECK(euler(d.base) == euler(mesh));
  const Status ok = validate_closed_manifold(d.base);
  INFO(ok.to_string());
  CHECK(ok.is_ok());
  // The criterion: each flip raises the smaller quality of its pair, so the
  // sorted quality vector grows lexicographically, strictly if anything flipped.
  const std::vector<double> q_after = sorted_base_qualities(d.base);
  CHECK(q_after.size() == q_before.size());
  if (st.flips) {
    CHECK(d.base.faces != faces_before);
    CHECK(std::lexicographical_compare(q_before.begin(), q_before.end(), q_after.begin(), q_after.end()));
  } else {
    CHECK(d.base.faces == faces_before);
  }
  CHECK(st.min_quality_after >= st.min_quality_before);
  return st.flips;
}

}  // namespace

TEST_CASE("base flips keep a valid domain on generated shapes", "[base_flips]") {
  const size_t flips = test::run_on_generated_shapes(check_flips);
  // The pass does something on these shapes (else the checks above are idle).
  CHECK(flips > 0);
}

TEST_CASE("base flips are on by default, and a no-op when off", "[base_flips]") {
  CHECK(NormalRemeshOptions().base_flips.enabled);
  test::check_base_pass_off_and_refusal([](const TriMesh& mesh, BaseDomain& d, bool enabled, size_t* flips) {
    BaseFlipOptions o;
    o.enabled = enabled;
    BaseFlipStats st;
    const Status s = improve_base_shape(mesh, d, o, &st);
    if (flips) *flips = st.flips;
    return s;
  });
}

// demo.off is a bumpy sphere; the dev-set meshes are not in the repository
// (measured on them instead: no new parameter-domain flips or crossings).
TEST_CASE("base flips on a mesh read from a file", "[base_flips]") {
  auto m = read_mesh(NMC_TEST_DATA_DIR "/demo.off");
  REQUIRE(m.is_ok());
  check_flips(*m, 40, "demo.off");
}

// The feature guard (BaseFlipOptions::max_crease_share): on a box the base
// edges whose curves run along the box's edges are found, none on a sphere,
// and the flips keep every one of them.
TEST_CASE("base flips keep the base edges along input creases", "[base_flips]") {
  TriMesh box = test::voxel_surface({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 1, 0}});
  for (int i = 0; i < 3; ++i) box = test::subdivide_midpoint(box);
  BaseDomainOptions bo;
  bo.base_vertices = 40;
  auto r = build_base_domain(box, bo);
  REQUIRE(r.is_ok());
  BaseDomain d = std::move(*r);
  const BaseFlipOptions fo;
  REQUIRE(fo.max_crease_share > 0);  // on by default
  const auto creases = crease_base_edges(box, d, fo);
  std::printf("box: base %zu, %zu edges, %zu on creases\n", d.base.points.size(), d.curves.size(), creases.size());
  CHECK(!creases.empty());
  CHECK(creases.size() < d.curves.size());
  auto kept = [&](const BaseDomain& x) {
    std::set<std::pair<uint32_t, uint32_t>> edges;
    for (const Face& f : x.base.faces)
      for (int k = 0; k < 3; ++k) edges.insert(std::minmax(f[k], f[(k + 1) % 3]));
    size_t n = 0;
    for (const auto& e : creases) n += edges.count(e);
    return n;
  };
  // Without the guard the max–min flips cut some of them.
  BaseDomain unguarded = d;
  BaseFlipOptions off = fo;
  off.max_crease_share = 0;
  BaseFlipStats st;
  REQUIRE(improve_base_shape(box, unguarded, off, &st).is_ok());
  CHECK(st.crease_edges == 0);
  CHECK(kept(unguarded) < creases.size());
  REQUIRE(improve_base_shape(box, d, fo, &st).is_ok());
  CHECK(st.crease_edges == creases.size());
  CHECK(kept(d) == creases.size());

  auto s = build_base_domain(test::icosphere(4), bo);
  REQUIRE(s.is_ok());
  CHECK(crease_base_edges(test::icosphere(4), *s, fo).empty());
}
