// The least-squares fit of the finest level (remesh/src/finest_fit.cpp, after
// stage 7 of Guskov et al., "Normal Meshes", SIGGRAPH 2000): on a curved
// shape it lowers the measured distance to the input, it changes only the
// normal parts of the finest details, and the output stays a closed manifold
// of the input's genus, whatever the thread count.
#include <catch2/catch.hpp>

#include <cmath>

#include "nmc/codec/decoder.h"
#include "nmc/remesh.h"
#include "nmc/remesh/encode_mesh.h"
#include "nmc/remesh/normal_remesh.h"
#include "nmc/remesh/self_intersections.h"
#include "shapes.h"

namespace {

using namespace nmc;

NormalRemeshResult remesh(const TriMesh& input, bool fit, int threads = 2, double tolerance = 0, int fit_levels = 1,
                          double coarser_lambda = FinestFitOptions().coarser_lambda, int joint_max_levels = 0) {
  BaseDomainOptions bo;
  bo.base_vertices = 30;
  NormalRemeshOptions opt;
  opt.levels = 3;
  opt.threads = threads;
  opt.adaptive_tolerance = tolerance;
  opt.finest_fit.enabled = fit;
  opt.finest_fit.levels = fit_levels;
  opt.finest_fit.coarser_lambda = coarser_lambda;
  opt.finest_fit.joint_max_levels = joint_max_levels;
  auto r = remesh_to_normal_mesh(input, bo, opt);
  REQUIRE(r.is_ok());
  return std::move(r).value();
}

double rms(const TriMesh& input, const TriMesh& mesh) {
  MetroOptions mo;
  mo.min_samples = 50000;
  return metro(input, mesh, mo).rms;
}
double rms(const TriMesh& input, const NormalRemeshResult& r) { return rms(input, r.finest_mesh()); }

}  // namespace

TEST_CASE("the finest fit lowers the distance to a sphere and keeps the mesh normal", "[finest_fit]") {
  const TriMesh sphere = test::icosphere(5);
  const NormalRemeshResult off = remesh(sphere, false), on = remesh(sphere, true);
  const double e_off = rms(sphere, off), e_on = rms(sphere, on);
  WARN("rms off " << e_off << " on " << e_on << " moved " << on.fit_moved << " clamped " << on.fit_clamped
                  << " reverted " << on.fit_reverted);
  // Interpolating chords sag by about κh²/8 on one side; centred ones halve
  // the RMS or better.
  CHECK(e_on < 0.7 * e_off);
  REQUIRE(on.mesh.levels == 3);
  REQUIRE(off.mesh.base.points == on.mesh.base.points);
  // Coarser levels untouched; finest: tangential parts unchanged, normal parts moved.
  for (int j = 0; j + 1 < on.mesh.levels; ++j) CHECK(on.mesh.details[j] == off.mesh.details[j]);
  const auto& fin_on = on.mesh.details.back();
  const auto& fin_off = off.mesh.details.back();
  REQUIRE(fin_on.size() == fin_off.size());
  size_t changed = 0, tangential_changed = 0;
  for (size_t e = 0; e < fin_on.size(); ++e) {
    changed += fin_on[e].x != fin_off[e].x;
    tangential_changed += fin_on[e].y != fin_off[e].y || fin_on[e].z != fin_off[e].z;
  }
  CHECK(changed == on.fit_moved);
  CHECK(changed > fin_on.size() / 2);
  CHECK(tangential_changed == 0);
  CHECK(on.non_normal == off.non_normal);
  // finest_points are what the decoder synthesizes from the details.
  auto h = build_hierarchy(on.mesh.base.faces, uint32_t(on.mesh.base.points.size()), on.mesh.levels);
  REQUIRE(h.is_ok());
  CHECK(synthesize(on.mesh, *h, on.mesh.levels) == on.finest_points);
  // A closed manifold of the input's genus.
  SurfaceTopology ti, to;
  REQUIRE(validate_closed_manifold(sphere, &ti).is_ok());
  CHECK(validate_closed_manifold(on.finest_mesh(), &to).is_ok());
  CHECK(to.genus == ti.genus);
  CHECK(on.flipped_faces <= off.flipped_faces);
  CHECK(count_self_intersections(on.finest_mesh()) <= count_self_intersections(off.finest_mesh()));
}

TEST_CASE("the finest fit lowers the distance on a torus and keeps genus 1", "[finest_fit]") {
  const TriMesh torus = test::torus(96, 40);
  const NormalRemeshResult off = remesh(torus, false), on = remesh(torus, true);
  const double e_off = rms(torus, off), e_on = rms(torus, on);
  WARN("torus rms off " << e_off << " on " << e_on);
  CHECK(e_on < 0.8 * e_off);
  SurfaceTopology to;
  CHECK(validate_closed_manifold(on.finest_mesh(), &to).is_ok());
  CHECK(to.genus == 1);
}

TEST_CASE("the finest fit leaves stopped vertices at their Butterfly point", "[finest_fit]") {
  const TriMesh sphere = test::icosphere(5);
  const NormalRemeshResult on = remesh(sphere, true, 2, 2e-3);
  REQUIRE(on.stopped_vertices > 0);
  auto h = build_hierarchy(on.mesh.base.faces, uint32_t(on.mesh.base.points.size()), on.mesh.levels);
  REQUIRE(h.is_ok());
  // The same remesh without the fit: its zero finest details stay zero.
  const NormalRemeshResult off = remesh(sphere, false, 2, 2e-3);
  size_t zeros = 0, kept = 0;
  for (size_t e = 0; e < off.mesh.details.back().size(); ++e)
    if (off.mesh.details.back()[e] == Vec3()) {
      ++zeros;
      kept += on.mesh.details.back()[e] == Vec3();
    }
  CHECK(zeros > 0);
  CHECK(kept == zeros);
}

TEST_CASE("the finest fit does not depend on the thread count", "[finest_fit]") {
  const TriMesh sphere = test::bumpy_sphere(4);
  const NormalRemeshResult one = remesh(sphere, true, 1), two = remesh(sphere, true, 2);
  CHECK(one.fit_moved > 0);
  CHECK(one.finest_points == two.finest_points);
  CHECK(one.mesh.details == two.mesh.details);
}

TEST_CASE("the encoder fits the finest level by default", "[finest_fit]") {
  const TriMesh sphere = test::icosphere(5);
  EncodeMeshOptions o;
  o.levels = 3;
  o.domain.base_vertices = 30;
  o.rd_table = o.trim_planes = false;
  auto on = encode_mesh(sphere, o);
  o.remesh.finest_fit.enabled = false;
  auto off = encode_mesh(sphere, o);
  REQUIRE(on.is_ok());
  REQUIRE(off.is_ok());
  const double remesh_on = rms(sphere, on->normal_mesh), remesh_off = rms(sphere, off->normal_mesh);
  auto d_on = decode_buffer(on->file.data(), on->file.size());
  auto d_off = decode_buffer(off->file.data(), off->file.size());
  REQUIRE(d_on.is_ok());
  REQUIRE(d_off.is_ok());
  const double decoded_on = rms(sphere, d_on->mesh), decoded_off = rms(sphere, d_off->mesh);
  WARN("encoder remesh rms off " << remesh_off << " on " << remesh_on << ", decoded off " << decoded_off << " on "
                                 << decoded_on);
  CHECK(remesh_on < 0.7 * remesh_off);
  CHECK(decoded_on < 0.8 * decoded_off);
  // Two levels jointly: the finest-but-one level's normal parts move too.
  REQUIRE(o.remesh.finest_fit.levels == 2);
  o.remesh.finest_fit.enabled = true;
  o.remesh.finest_fit.levels = 1;
  auto finest_only = encode_mesh(sphere, o);
  REQUIRE(finest_only.is_ok());
  const double remesh_finest_only = rms(sphere, finest_only->normal_mesh);
  WARN("encoder remesh rms finest only " << remesh_finest_only << ", two levels " << remesh_on);
  CHECK(remesh_on < remesh_finest_only);
}

TEST_CASE("fitting the two finest levels jointly beats the finest-only fit on a faceted shape", "[finest_fit]") {
  // 162 vertices: the output (3 levels over 30 base vertices) is finer than
  // the input's flat facets, as on the low-poly corpus meshes.
  // The coarser level as stiff as the finest (2): with the default 0.5 the
  // joint fit here is 2 % above the finest-only RMS (1.387e-3 against
  // 1.358e-3), its larger coarse moves turning the finest frames further
  // than the frozen-frame linearisation sees.
  const TriMesh facets = test::icosphere(2);
  const NormalRemeshResult off = remesh(facets, false), one = remesh(facets, true, 2, 0, 1),
                           two = remesh(facets, true, 2, 0, 2, 2.0);
  const double e_off = rms(facets, off), e_one = rms(facets, one), e_two = rms(facets, two);
  WARN("faceted rms off " << e_off << " finest only " << e_one << " two levels " << e_two << " moved " << two.fit_moved
                          << " reverted " << two.fit_reverted);
  CHECK(e_one < e_off);
  CHECK(e_two < e_one);
  // Both fitted levels moved, along their normals only: tangential parts and
  // the non-normal set as without the fit, so normal vertices stay exactly normal.
  REQUIRE(two.mesh.levels == 3);
  for (int j = 0; j < 3; ++j) {
    const auto& d2 = two.mesh.details[j];
    const auto& d0 = off.mesh.details[j];
    REQUIRE(d2.size() == d0.size());
    size_t moved = 0, tangential_changed = 0;
    for (size_t e = 0; e < d2.size(); ++e) {
      moved += d2[e].x != d0[e].x;
      tangential_changed += d2[e].y != d0[e].y || d2[e].z != d0[e].z;
    }
    CHECK(tangential_changed == 0);
    if (j == 0)
      CHECK(moved == 0);
    else
      CHECK(moved > d2.size() / 4);
  }
  CHECK(two.non_normal == off.non_normal);
  auto h = build_hierarchy(two.mesh.base.faces, uint32_t(two.mesh.base.points.size()), two.mesh.levels);
  REQUIRE(h.is_ok());
  CHECK(synthesize(two.mesh, *h, two.mesh.levels) == two.finest_points);
  SurfaceTopology to;
  CHECK(validate_closed_manifold(two.finest_mesh(), &to).is_ok());
  CHECK(to.genus == 0);
  CHECK(count_self_intersections(two.finest_mesh()) <= count_self_intersections(off.finest_mesh()));
}

TEST_CASE("the joint fit leaves stopped coarser vertices alone and does not depend on the thread count",
          "[finest_fit]") {
  const TriMesh sphere = test::bumpy_sphere(4);
  const NormalRemeshResult one = remesh(sphere, true, 1, 1e-3, 2), two = remesh(sphere, true, 2, 1e-3, 2);
  CHECK(one.fit_moved > 0);
  CHECK(one.finest_points == two.finest_points);
  CHECK(one.mesh.details == two.mesh.details);
  const NormalRemeshResult off = remesh(sphere, false, 2, 1e-3);
  size_t zeros = 0, kept = 0;
  for (int j = 1; j < 3; ++j)
    for (size_t e = 0; e < off.mesh.details[j].size(); ++e)
      if (off.mesh.details[j][e] == Vec3()) {
        ++zeros;
        kept += one.mesh.details[j][e] == Vec3();
      }
  CHECK(zeros > 0);
  CHECK(kept == zeros);
}

TEST_CASE("joint_max_levels fits several levels only on normal meshes that shallow", "[finest_fit]") {
  // These remeshes have 3 levels: a limit of 3 keeps the joint fit, a limit
  // of 2 makes it the finest-only fit, bit for bit.
  const TriMesh facets = test::icosphere(2);
  const double lambda = 2.0;
  const NormalRemeshResult one = remesh(facets, true, 2, 0, 1), two = remesh(facets, true, 2, 0, 2, lambda),
                           within = remesh(facets, true, 2, 0, 2, lambda, 3),
                           deeper = remesh(facets, true, 2, 0, 2, lambda, 2);
  REQUIRE(one.mesh.levels == 3);
  CHECK(one.finest_points != two.finest_points);
  CHECK(within.finest_points == two.finest_points);
  CHECK(within.mesh.details == two.mesh.details);
  CHECK(deeper.finest_points == one.finest_points);
  CHECK(deeper.mesh.details == one.mesh.details);
}
