// Stage 7's re-solve of the patches (remesh/src/patch_resolve.cpp; Guskov et
// al., "Normal Meshes", SIGGRAPH 2000, §3 stage 7): after a level's piercing
// the new vertices' parameters go to their sides' parametric midpoints and the
// input follows, so a hit's surface point sits at the midpoint of the
// re-solved chart; no input vertex leaves the level face it was in; the
// remesh stays a closed manifold of the input's genus, thread-independent.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "../remesh/src/floater.h"
#include "../remesh/src/param_charts.h"
#include "../remesh/src/param_overlay.h"
#include "../remesh/src/patch_resolve.h"
#include "../remesh/src/piercing.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/remesh.h"
#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/normal_remesh.h"
#include "shapes.h"

using namespace nmc;
using namespace nmc::detail;

namespace {

// A bumpy sphere and its base domain, as the remesher gets them.
struct Setup {
  TriMesh input;
  BaseDomain domain;
};

Setup make_setup() {
  Setup s;
  s.input = test::bumpy_sphere(4, 0.1, 4.0);
  BaseDomainOptions bo;
  bo.base_vertices = 40;
  auto d = build_base_domain(s.input, bo);
  REQUIRE(d.is_ok());
  s.domain = std::move(*d);
  return s;
}

// Stages 5 and 6 of level 0 as remesh_normal runs them (no net smoothing):
// the overlay with Floater-solved patches, and the level-1 parameters with
// every new vertex at its accepted hit (κ = 0.5) or its parametric midpoint.
struct Level0 {
  std::vector<BaryPoint> params;
  std::vector<PierceResult> pr;
};

Level0 pierce_level0(const Setup& s, const BaseCharts& charts, const Overlay& ov, const Level& lev) {
  Level0 r;
  const uint32_t V0 = lev.vertex_count;
  for (uint32_t v = 0; v < V0; ++v) r.params.push_back(charts.vertex_param(v));
  std::vector<Vec3> points = s.domain.base.points;
  PierceContext ctx{&charts, &ov, &lev, 0, &points, &r.params};
  r.pr.resize(lev.edge_count());
  for (uint32_t e = 0; e < lev.edge_count(); ++e) r.pr[e] = pierce_edge(ctx, e, 0.5);
  r.params.resize(V0 + lev.edge_count());
  for (uint32_t e = 0; e < lev.edge_count(); ++e) r.params[V0 + e] = r.pr[e].accepted ? r.pr[e].q_param : r.pr[e].mid_param;
  return r;
}

bool same_params(const std::vector<BaryPoint>& a, const std::vector<BaryPoint>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].face != b[i].face || std::memcmp(a[i].b, b[i].b, sizeof a[i].b) != 0) return false;
  return true;
}

}  // namespace

TEST_CASE("the re-solve puts every hit at its side's midpoint and keeps the input in its patches", "[patch_resolve]") {
  const Setup s = make_setup();
  const BaseCharts charts(s.domain.base);
  std::vector<BaryPoint> P = s.domain.input_param;
  put_base_at_corners(charts, s.domain.base_to_input, P);
  Overlay ov = build_overlay(s.input, charts, P, 2);
  for (Patch& pa : ov.patches) floater_solve(pa, FloaterOptions{}, nullptr);
  build_grids(ov);
  const size_t inverted_before = ov.inverted_pieces;

  auto h = build_hierarchy(s.domain.base.faces, uint32_t(s.domain.base.points.size()), 1);
  REQUIRE(h.is_ok());
  const Level &lev = h->levels[0], &next = h->levels[1];
  const uint32_t V0 = lev.vertex_count, E = lev.edge_count();
  Level0 l0 = pierce_level0(s, charts, ov, lev);
  // Every child face is a valid quadrisection in the current chart (what
  // stage 7's fold check ensures in the remesher).
  for (uint32_t cf = 0; cf < next.face_count(); ++cf) {
    const uint32_t F = cf >> 2;
    Vec2 c[3];
    for (int k = 0; k < 3; ++k) c[k] = chart_point(charts, F, l0.params[next.faces[cf][k]]);
    REQUIRE(signed_area2(c[0], c[1], c[2]) > 0);
  }
  // The level-0 face (base face) every input vertex is in: the child face
  // holding its parameter as cut (after level 0 the patches are re-solved
  // whole, so the re-solve maps the parameters the patches were cut from),
  // whose parent is that base face.
  const std::vector<BaryPoint> before = ov.param;
  std::vector<uint32_t> home(s.input.points.size(), UINT32_MAX);
  for (size_t v = 0; v < before.size(); ++v) {
    double best = -INFINITY;
    for (uint32_t cf = 0; cf < next.face_count(); ++cf) {
      auto uv = charts.to_chart(cf >> 2, before[v]);
      if (!uv) continue;
      Vec2 c[3];
      for (int k = 0; k < 3; ++k) c[k] = chart_point(charts, cf >> 2, l0.params[next.faces[cf][k]]);
      double b[3];
      barycentric2(*uv, c[0], c[1], c[2], b);
      const double score = std::min({b[0], b[1], b[2]});
      if (score > best) best = score, home[v] = cf >> 2;
    }
    REQUIRE(best > -1e-9);
  }
  // Without the re-solve the hits stand off the parametric midpoints' points.
  double worst_before = 0, sum_before = 0;
  size_t hits = 0, moved_off = 0;
  for (uint32_t e = 0; e < E; ++e) {
    if (!l0.pr[e].accepted) continue;
    ++hits;
    const double len = norm(s.domain.base.points[lev.edges[e].a] - s.domain.base.points[lev.edges[e].c]);
    const double d = norm(surface_point(ov, l0.pr[e].mid_param).point - l0.pr[e].q) / len;
    worst_before = std::max(worst_before, d);
    sum_before += d;
    moved_off += d > 0.05;
  }
  REQUIRE(hits > E / 2);
  CHECK(moved_off > 0);

  Overlay ov1 = ov;  // the same re-solve on one thread
  std::vector<BaryPoint> params1 = l0.params;
  resolve_patches(s.input, charts, lev, next, 0, params1, s.domain.base_to_input, ov1, 1);
  const PatchResolveStats st = resolve_patches(s.input, charts, lev, next, 0, l0.params, s.domain.base_to_input, ov, 2);
  CHECK(same_params(ov1.param, ov.param));
  CHECK(same_params(params1, l0.params));
  CHECK(st.free > 0);
  CHECK(st.unlocated == 0);

  // The new vertices' parameters are the midpoints, and a hit's surface point
  // in the re-solved chart is the hit (up to the map inside one input triangle).
  double worst_after = 0, sum_after = 0;
  for (uint32_t e = 0; e < E; ++e) {
    const uint32_t F = lev.edge_faces[e][0];
    const Vec2 m = (chart_point(charts, F, l0.params[lev.edges[e].a]) + chart_point(charts, F, l0.params[lev.edges[e].c])) * 0.5;
    CHECK(norm2(chart_point(charts, F, l0.params[V0 + e]) - m) < 1e-9);
    if (!l0.pr[e].accepted) continue;
    const double len = norm(s.domain.base.points[lev.edges[e].a] - s.domain.base.points[lev.edges[e].c]);
    const double da = norm(surface_point(ov, l0.params[V0 + e]).point - l0.pr[e].q) / len;
    sum_after += da;
    worst_after = std::max(worst_after, da);
  }
  WARN("hit to the midpoint's surface point over |a - c|, worst " << worst_before << " -> " << worst_after << ", mean "
                                                                  << sum_before / hits << " -> " << sum_after / hits);
  // Measured: worst 0.34 -> 0.075, mean 0.072 -> 0.016 of |a - c|.
  CHECK(worst_after < worst_before / 3);
  CHECK(sum_after < sum_before / 3);
  // No input vertex leaves its level-0 face (its new parameter lies in that
  // base face, edges and corners included), and no piece folds that did not.
  for (size_t v = 0; v < ov.param.size(); ++v) {
    const BaryPoint& p = ov.param[v];
    auto in_home = charts.in_face(home[v], p);
    INFO("input vertex " << v);
    REQUIRE(in_home.has_value());
    CHECK(std::min({in_home->b[0], in_home->b[1], in_home->b[2]}) > -1e-9);
  }
  CHECK(ov.inverted_pieces <= inverted_before);
}

TEST_CASE("with the re-solve the remesh is a closed manifold of the input's genus, thread-independent",
          "[patch_resolve]") {
  for (int genus : {0, 1}) {
    TriMesh input = genus == 0 ? test::bumpy_sphere(4, 0.1, 4.0) : test::torus(48, 24);
    BaseDomainOptions bo;
    bo.base_vertices = genus == 0 ? 40 : 60;
    auto d = build_base_domain(input, bo);
    REQUIRE(d.is_ok());
    NormalRemeshOptions opt;
    opt.levels = 3;
    opt.resolve_patches = true;
    opt.resolve_arc_length = genus == 1;
    opt.threads = 2;
    auto two = remesh_normal(input, *d, opt);
    REQUIRE(two.is_ok());
    CHECK(two->resolve_free > 0);
    SurfaceTopology ti, to;
    REQUIRE(validate_closed_manifold(input, &ti).is_ok());
    CHECK(validate_closed_manifold(two->finest_mesh(), &to).is_ok());
    CHECK(to.genus == ti.genus);
    CHECK(to.genus == genus);
    opt.threads = 1;
    auto one = remesh_normal(input, *d, opt);
    REQUIRE(one.is_ok());
    CHECK(one->finest_points == two->finest_points);
    for (int j = 0; j < opt.levels; ++j) CHECK(one->mesh.details[j] == two->mesh.details[j]);
    // It changes the remesh (levels 1 and 2 are pierced in re-solved charts).
    opt.resolve_patches = false;
    auto off = remesh_normal(input, *d, opt);
    REQUIRE(off.is_ok());
    CHECK(off->finest_points != two->finest_points);
  }
}
