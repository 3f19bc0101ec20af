// Unlifted Butterfly wavelet transform: analysis and synthesis invert each
// other, are interpolating and bit-exactly deterministic; the exact normal
// mesh fixture has zero tangential parts (spec/03-predictor-transform.md §5).
#include <catch2/catch.hpp>

#include <algorithm>

#include <cmath>
#include <cstring>
#include <random>

#include "nmc/codec/transform.h"
#include "normal_mesh_fixture.h"
#include "shapes.h"

using namespace nmc;

namespace {

Hierarchy must_build(const TriMesh& m, int levels) {
  StatusOr<Hierarchy> h = build_hierarchy(m.faces, static_cast<uint32_t>(m.points.size()), levels);
  INFO(h.status().to_string());
  REQUIRE(h.is_ok());
  return std::move(h).value();
}

NormalMesh random_normal_mesh(const TriMesh& base, const Hierarchy& h, uint64_t seed, double scale) {
  NormalMesh nm;
  nm.base = base;
  nm.levels = h.depth();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int j = 0; j < nm.levels; ++j) {
    const double s = scale / (1 << j);  // details shrink with the level, as on a smooth surface
    std::vector<Vec3> d(h.levels[j].edge_count());
    for (Vec3& x : d) x = Vec3(U(rng) * s, U(rng) * s * 0.3, U(rng) * s * 0.3);
    nm.details.push_back(std::move(d));
  }
  return nm;
}

double max_diff(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  REQUIRE(a.size() == b.size());
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, norm(a[i] - b[i]));
  return m;
}

bool bit_equal(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0;
}

}  // namespace

TEST_CASE("transform: analyze inverts synthesize", "[transform]") {
  for (const TriMesh& base : {test::icosahedron(), test::torus(6, 5), test::genus_slab(1, 0, 2)}) {
    const Hierarchy h = must_build(base, 3);
    const NormalMesh nm = random_normal_mesh(base, h, 3, 0.1);
    const std::vector<Vec3> fine = synthesize(nm, h, 3);
    REQUIRE(fine.size() == h.finest().vertex_count);
    const NormalMesh back = analyze(base, fine, h);
    REQUIRE(back.levels == 3);
    REQUIRE(max_diff(back.base.points, base.points) == 0.0);
    for (int j = 0; j < 3; ++j) CHECK(max_diff(back.details[j], nm.details[j]) <= 1e-12);
  }
}

TEST_CASE("transform: synthesize inverts analyze on arbitrary semi-regular points", "[transform]") {
  // Any positions on the semi-regular connectivity (here: a noisy sphere).
  const TriMesh base = test::icosahedron();
  const Hierarchy h = must_build(base, 3);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-0.05, 0.05);
  std::vector<Vec3> points = base.points;
  for (int j = 0; j < 3; ++j) {
    const Level& l = h.levels[j];
    for (uint32_t e = 0; e < l.edge_count(); ++e) {
      const Vec3 m = (points[l.edges[e].a] + points[l.edges[e].c]) * 0.5;
      points.push_back(m / norm(m) + Vec3(U(rng), U(rng), U(rng)));
    }
  }
  const NormalMesh nm = analyze(base, points, h);
  const std::vector<Vec3> again = synthesize(nm, h, 3);
  CHECK(max_diff(again, points) <= 1e-12);
  // Non-normal vertices: tangential parts are really used.
  double tangential = 0;
  for (const Vec3& d : nm.details[2]) tangential = std::max(tangential, std::fabs(d.y) + std::fabs(d.z));
  CHECK(tangential > 1e-3);
}

TEST_CASE("transform: synthesis is interpolating and level by level", "[transform]") {
  const TriMesh base = test::bumpy_sphere(0);
  const Hierarchy h = must_build(base, 3);
  const NormalMesh nm = random_normal_mesh(base, h, 9, 0.05);
  const std::vector<Vec3> fine = synthesize(nm, h, 3);
  for (int l = 0; l <= 3; ++l) {
    const std::vector<Vec3> coarse = synthesize(nm, h, l);
    REQUIRE(coarse.size() == h.levels[l].vertex_count);
    REQUIRE(std::memcmp(coarse.data(), fine.data(), coarse.size() * sizeof(Vec3)) == 0);
    const TriMesh mesh = synthesize_mesh(nm, h, l);
    REQUIRE(bit_equal(mesh.points, coarse));
    REQUIRE(mesh.faces == h.levels[l].faces);
  }
  // The per-level-array variant and synthesize_level give the same bits.
  REQUIRE(bit_equal(synthesize(nm.base.points, nm.details, h, 3), fine));
  std::vector<Vec3> pts = nm.base.points;
  for (int j = 0; j < 3; ++j) synthesize_level(h, j, nm.details[j], pts);
  REQUIRE(bit_equal(pts, fine));
  // Levels beyond the details are clamped to what exists.
  REQUIRE(bit_equal(synthesize(nm, h, 7), fine));
}

TEST_CASE("transform: in-place synthesis and one level past the hierarchy give the same bits", "[transform]") {
  const TriMesh base = test::bumpy_sphere(0);
  const Hierarchy h = must_build(base, 3);
  const Hierarchy h2 = must_build(base, 2);  // no edges for level 3
  const NormalMesh nm = random_normal_mesh(base, h, 4, 0.05);
  const std::vector<Vec3> fine = synthesize(nm, h, 3);
  std::vector<Vec3> into;
  synthesize_into(nm.base.points, nm.details, h2, 3, into);
  REQUIRE(bit_equal(into, fine));
  // Details placed at the index of the vertex their edge creates.
  std::vector<Vec3> pts(fine.size());
  std::copy(nm.base.points.begin(), nm.base.points.end(), pts.begin());
  for (int j = 0; j < 3; ++j)
    std::copy(nm.details[j].begin(), nm.details[j].end(), pts.begin() + h.levels[j].vertex_count);
  synthesize_in_place(h2, 3, pts);
  REQUIRE(bit_equal(pts, fine));
}

TEST_CASE("transform: missing details count as zero, bit-exactly", "[transform]") {
  const TriMesh base = test::icosahedron();
  const Hierarchy h = must_build(base, 2);
  NormalMesh nm = random_normal_mesh(base, h, 1, 0.1);
  NormalMesh zeroed = nm;
  for (Vec3& d : zeroed.details[1]) d = Vec3();
  std::vector<std::vector<Vec3>> truncated = {nm.details[0]};
  REQUIRE(bit_equal(synthesize(base.points, truncated, h, 2), synthesize(zeroed, h, 2)));
  // ... and with zero details a new vertex is its Butterfly prediction.
  const std::vector<Vec3> p = synthesize(zeroed, h, 2);
  const Level& l1 = h.levels[1];
  for (uint32_t e = 0; e < l1.edge_count(); ++e) REQUIRE(p[l1.vertex_count + e] == butterfly_predict(l1, p, e));
}

TEST_CASE("transform: bit-exact determinism", "[transform]") {
  const TriMesh base = test::genus_slab(2, 0, 2);
  const Hierarchy h1 = must_build(base, 3), h2 = must_build(base, 3);
  const NormalMesh nm = random_normal_mesh(base, h1, 21, 0.08);
  const std::vector<Vec3> a = synthesize(nm, h1, 3), b = synthesize(nm, h2, 3);
  REQUIRE(bit_equal(a, b));
  const NormalMesh x = analyze(base, a, h1), y = analyze(base, a, h2);
  for (int j = 0; j < 3; ++j) REQUIRE(bit_equal(x.details[j], y.details[j]));
}

TEST_CASE("fixture: exact normal mesh has zero tangential parts and reproduces the offsets", "[transform]") {
  for (const TriMesh& base : {test::icosahedron(), test::torus(6, 5), test::genus_slab(2, 0, 2)}) {
    const auto offset = test::smooth_offset(0.03, 2.5);
    const test::ExactNormalMesh ex = test::make_exact_normal_mesh(base, 3, offset);
    const Hierarchy& h = ex.hierarchy;
    REQUIRE(ex.finest_points.size() == h.finest().vertex_count);
    REQUIRE(bit_equal(synthesize(ex.mesh, h, 3), ex.finest_points));
    const NormalMesh back = analyze(base, ex.finest_points, h);
    size_t nonzero = 0;
    for (int j = 0; j < 3; ++j) {
      const Level& l = h.levels[j];
      for (uint32_t e = 0; e < l.edge_count(); ++e) {
        const Vec3& d = back.details[j][e];
        REQUIRE(ex.mesh.details[j][e].y == 0.0);
        REQUIRE(ex.mesh.details[j][e].z == 0.0);
        // The offset is a function of the prediction, which analysis recomputes.
        const double expect = offset(butterfly_predict(l, ex.finest_points, e));
        REQUIRE(ex.mesh.details[j][e].x == expect);
        CHECK(std::fabs(d.x - expect) <= 1e-14);
        CHECK(std::fabs(d.y) <= 1e-14);
        CHECK(std::fabs(d.z) <= 1e-14);
        nonzero += std::fabs(expect) > 1e-4;
      }
    }
    REQUIRE(nonzero > 10);  // the offsets are not trivially zero
  }
}
