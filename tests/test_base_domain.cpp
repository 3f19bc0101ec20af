// Stages 1–2 of "Normal Meshes" (Guskov et al., SIGGRAPH 2000, §3): the z^a
// flattening, OpenMesh face-handle survival under collapses, and the MAPS
// base domain with its global parameterization and net of curves on
// generated shapes.
// OpenMesh's VectorT leaves its elements uninitialised by design (GCC flags it).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#pragma GCC diagnostic pop
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <utility>

#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/mesh_io.h"
#include "shapes.h"
// Internal charts of the base domain (not installed headers).
#include "../remesh/src/maps_geometry.h"
#include "../remesh/src/maps_orient.h"

using namespace nmc;

namespace {

std::vector<Vec3> circle(int k, double z, double r = 1.0) {
  std::vector<Vec3> ring;
  for (int i = 0; i < k; ++i) ring.emplace_back(r * std::cos(2 * M_PI * i / k), r * std::sin(2 * M_PI * i / k), z);
  return ring;
}

int euler(const TriMesh& m) {
  std::set<std::pair<uint32_t, uint32_t>> edges;
  for (const Face& f : m.faces)
    for (int k = 0; k < 3; ++k) edges.insert(std::minmax(f[k], f[(k + 1) % 3]));
  return int(m.points.size()) - int(edges.size()) + int(m.faces.size());
}

// Issue 3's invariants of a finished base domain: every input vertex in
// range, no parameter-domain flip, every triangle checked, no crossing or
// failed curve, the input's Euler characteristic.
void check_param_invariants(const ParamCheck& c, const BaseDomain& d) {
  CHECK(c.vertices_outside == 0);
  CHECK(c.flipped_triangles == 0);
  CHECK(c.unchecked_triangles == 0);
  CHECK(c.crossing_curves == 0);
  CHECK(d.curve_failures == 0);
  CHECK(c.base_euler == c.input_euler);
}

// The domains of `mesh` at `opt` with the boolean `option` off and on.
std::pair<BaseDomain, BaseDomain> without_and_with(const TriMesh& mesh, BaseDomainOptions opt,
                                                   bool BaseDomainOptions::*option) {
  opt.*option = false;
  auto without = build_base_domain(mesh, opt);
  opt.*option = true;
  auto with = build_base_domain(mesh, opt);
  REQUIRE(without.is_ok());
  REQUIRE(with.is_ok());
  return {std::move(*without), std::move(*with)};
}

void check_domain(const TriMesh& mesh, size_t request, const char* name, double min_quality = 0.2,
                  BaseDomainOptions opt = {}) {
  opt.base_vertices = request;
  auto r = build_base_domain(mesh, opt);
  INFO(name << ": " << (r.is_ok() ? std::string("ok") : r.status().to_string()));
  REQUIRE(r.is_ok());
  const BaseDomain& d = *r;
  const ParamCheck c = check_parameterization(mesh, d);
  std::printf("%-16s V=%zu base=%zu (req %zu) levels=%d outside=%zu flipped=%zu degenerate=%zu unchecked=%zu "
              "crossings=%zu curve_failures=%zu base_flipped=%zu min_q=%.3f euler %d/%d\n",
              name, mesh.points.size(), d.base.points.size(), request, d.levels, c.vertices_outside,
              c.flipped_triangles, c.degenerate_triangles, c.unchecked_triangles, c.crossing_curves,
              d.curve_failures, c.base_flipped_faces, c.min_base_quality, c.base_euler, c.input_euler);
  // One (face, barycentric) per input vertex, in range.
  REQUIRE(d.input_param.size() == mesh.points.size());
  CHECK(c.vertices_outside == 0);
  // Base vertices are input vertices, mapped to their own corner.
  REQUIRE(d.base_to_input.size() == d.base.points.size());
  for (uint32_t b = 0; b < d.base_to_input.size(); ++b) {
    const uint32_t v = d.base_to_input[b];
    REQUIRE(d.base.points[b] == mesh.points[v]);
    const BaryPoint& p = d.input_param[v];
    int corner = -1;
    for (int k = 0; k < 3; ++k)
      if (d.base.faces[p.face][k] == b) corner = k;
    REQUIRE(corner >= 0);
    CHECK(p.b[corner] == 1.0);
  }
  CHECK(c.flipped_triangles == 0);
  CHECK(c.unchecked_triangles == 0);
  CHECK(c.crossing_curves == 0);
  CHECK(d.curve_failures == 0);
  CHECK(c.base_euler == c.input_euler);
  CHECK(c.input_euler == euler(mesh));
  CHECK(c.base_flipped_faces == 0);
  // The base is itself a closed, consistently oriented manifold.
  const Status base_ok = validate_closed_manifold(d.base);
  INFO(base_ok.to_string());
  CHECK(base_ok.is_ok());
  CHECK(c.min_base_quality >= min_quality - 1e-12);
  // Every base edge has a curve from one end to the other.
  CHECK(d.curves.size() == 3 * d.base.faces.size() / 2);
  for (const auto& curve : d.curves) {
    REQUIRE(curve.points.size() >= 2);
    CHECK(curve.points.front() == mesh.points[d.base_to_input[curve.a]]);
    CHECK(curve.points.back() == mesh.points[d.base_to_input[curve.c]]);
    CHECK(curve.faces.size() + 1 == curve.points.size());
    // Each point is where it says on the input surface, and each segment's
    // face holds both of its ends.
    REQUIRE(curve.where.size() == curve.points.size());
    for (size_t i = 0; i < curve.points.size(); ++i) {
      const auto& w = curve.where[i];
      CHECK(norm(curve.points[i] - (mesh.points[w.u] * (1 - w.t) + mesh.points[w.v] * w.t)) < 1e-12);
    }
    for (size_t i = 0; i + 1 < curve.points.size(); ++i) {
      const Face& F = mesh.faces[curve.faces[i]];
      auto in_face = [&](uint32_t v) { return F[0] == v || F[1] == v || F[2] == v; };
      CHECK((in_face(curve.where[i].u) && in_face(curve.where[i].v)));
      CHECK((in_face(curve.where[i + 1].u) && in_face(curve.where[i + 1].v)));
    }
  }
  // Within 5% of a feasible request.
  CHECK(std::abs(double(d.base.points.size()) - double(request)) <= 0.05 * double(request));
  // Snapshots: finest first, the last equals the base; each maps every input vertex.
  REQUIRE(!d.snapshots.empty());
  CHECK(d.snapshots.back().mesh.faces == d.base.faces);
  for (size_t i = 0; i < d.snapshots.size(); ++i) {
    const auto& s = d.snapshots[i];
    REQUIRE(s.input_param.size() == mesh.points.size());
    CHECK(euler(s.mesh) == c.input_euler);
    if (i) CHECK(s.mesh.points.size() < d.snapshots[i - 1].mesh.points.size());
  }
}

}  // namespace

TEST_CASE("z^a flattening keeps a regular hexagon fan", "[base_domain]") {
  std::vector<double> xy, angles;
  REQUIRE(flatten_one_ring(Vec3(0, 0, 0), circle(6, 0), xy, &angles));
  for (int k = 0; k < 6; ++k) {
    CHECK(xy[2 * k] == Approx(std::cos(M_PI * k / 3)).margin(1e-12));
    CHECK(xy[2 * k + 1] == Approx(std::sin(M_PI * k / 3)).margin(1e-12));
    CHECK(angles[k] == Approx(M_PI / 3));  // a = 1: angles kept
  }
}

TEST_CASE("z^a flattening opens a cone to a full disk", "[base_domain]") {
  std::vector<double> xy, angles;
  // Apex above a 5-gon: total angle < 2π, so a > 1 and each angle scales to 2π/5.
  REQUIRE(flatten_one_ring(Vec3(0, 0, 1.5), circle(5, 0), xy, &angles));
  double sum = 0;
  for (int k = 0; k < 5; ++k) {
    sum += angles[k];
    CHECK(angles[k] == Approx(2 * M_PI / 5));
    CHECK(std::hypot(xy[2 * k], xy[2 * k + 1]) == Approx(1.0));  // equal radii stay 1
  }
  CHECK(sum == Approx(2 * M_PI));
  // Unequal radii: r^a with a > 1 after normalising by the largest.
  std::vector<Vec3> ring = circle(4, 0);
  ring[0] = ring[0] * 0.5;
  REQUIRE(flatten_one_ring(Vec3(0, 0, 1), ring, xy, &angles));
  const double a = angles[1] / std::atan2(norm(cross(ring[1] - Vec3(0, 0, 1), ring[2] - Vec3(0, 0, 1))),
                                          dot(ring[1] - Vec3(0, 0, 1), ring[2] - Vec3(0, 0, 1)));
  CHECK(a > 1);
  const double r0 = norm(ring[0] - Vec3(0, 0, 1)) / norm(ring[1] - Vec3(0, 0, 1));
  CHECK(std::hypot(xy[0], xy[1]) == Approx(std::pow(r0, a)));
}

TEST_CASE("z^a flattening rejects folded and degenerate rings", "[base_domain]") {
  std::vector<double> xy;
  // Largest angle equal to the sum of the others: scaled to π, the flat triangle degenerates.
  std::vector<Vec3> folded = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(std::cos(1.9), std::sin(1.9), 0)};
  CHECK_FALSE(flatten_one_ring(Vec3(0, 0, 0), folded, xy));
  std::vector<Vec3> degenerate = circle(5, 0);
  degenerate[2] = Vec3(0, 0, 0);
  CHECK_FALSE(flatten_one_ring(Vec3(0, 0, 0), degenerate, xy));
}

TEST_CASE("OpenMesh collapses keep every face handle but the two beside the edge", "[base_domain]") {
  using M = OpenMesh::TriMesh_ArrayKernelT<>;
  M m;
  const TriMesh s = test::icosphere(2);
  std::vector<M::VertexHandle> vh;
  for (const Vec3& p : s.points) vh.push_back(m.add_vertex(M::Point(float(p.x), float(p.y), float(p.z))));
  for (const Face& f : s.faces) m.add_face(vh[f[0]], vh[f[1]], vh[f[2]]);
  m.request_vertex_status();
  m.request_edge_status();
  m.request_face_status();
  auto corners = [&](M::FaceHandle f) {
    std::multiset<int> c;
    for (auto v : m.fv_range(f)) c.insert(v.idx());
    return c;
  };
  for (int round = 0; round < 20; ++round) {
    M::HalfedgeHandle h;
    for (auto e : m.halfedges())
      if (!m.status(m.edge_handle(e)).deleted() && m.is_collapse_ok(e)) {
        h = e;
        break;
      }
    REQUIRE(h.is_valid());
    const int v0 = m.from_vertex_handle(h).idx(), v1 = m.to_vertex_handle(h).idx();
    const auto fl = m.face_handle(h), fr = m.face_handle(m.opposite_halfedge_handle(h));
    std::vector<std::pair<M::FaceHandle, std::multiset<int>>> before;
    for (auto f : m.faces())
      if (!m.status(f).deleted()) before.emplace_back(f, corners(f));
    m.collapse(h);
    for (auto& [f, c] : before) {
      if (f == fl || f == fr) {
        CHECK(m.status(f).deleted());
        continue;
      }
      REQUIRE_FALSE(m.status(f).deleted());
      std::multiset<int> expect;
      for (int v : c) expect.insert(v == v0 ? v1 : v);
      CHECK(corners(f) == expect);
    }
  }
}

TEST_CASE("base domain of generated shapes", "[base_domain]") {
  check_domain(test::icosphere(4), 40, "icosphere(4)");
  check_domain(test::torus(48, 24), 60, "torus");
  check_domain(test::genus_slab(3), 100, "genus_slab(3)");  // 92 is as far as the thresholds allow
  check_domain(test::bumpy_sphere(4), 60, "bumpy_sphere(4)");
  // Default options leave one flipped input triangle here: a collapse taken
  // on a stale answer (the decimater re-asks only the collapsed vertex's
  // ring, the flip check reaches two rings; BaseDomainOptions::recheck).
  BaseDomainOptions recheck;
  recheck.recheck = true;
  check_domain(test::two_components(3), 50, "two_components(3)", 0.2, recheck);
}

TEST_CASE("thin parts: the shape thresholds relax until the request is met", "[base_domain]") {
  // A tube of radius 0.06 around a unit circle: 24 base vertices leave a
  // few-sided tube whose adjacent normals differ by more than 78°, which the
  // strict thresholds (dot ≥ 0.2) refuse.
  const TriMesh thin = test::torus(96, 12, 1.0, 0.06);
  BaseDomainOptions strict;
  strict.base_vertices = 24;
  strict.max_relax_steps = 0;
  auto r = build_base_domain(thin, strict);
  REQUIRE(r.is_ok());
  CHECK(r->base.points.size() > 30);
  // The stall is explained: refusals by test in the last pass.
  REQUIRE(r->stall_refusals.size() == 16);
  size_t refusals = 0;
  for (size_t n : r->stall_refusals) refusals += n;
  CHECK(refusals > 0);
  check_domain(thin, 24, "thin torus", 0.0);
  strict.max_relax_steps = BaseDomainOptions().max_relax_steps;
  auto relaxed = build_base_domain(thin, strict);
  REQUIRE(relaxed.is_ok());
  CHECK(relaxed->stall_refusals.empty());  // request met
}

TEST_CASE("a level chart's orientation does not depend on where the ring starts", "[base_domain]") {
  // Vertex c = 0 on a cone over the square 1..4 (total angle < 2π). Points
  // A, C inside face (c, 1, 2) and B inside the opposite face (c, 3, 4):
  // the two shortest runs holding them (through face (c, 2, 3) or through
  // (c, 4, 1)) unfold B on opposite sides of the ray through A and C, so
  // the sign depends on which run is taken. The level (OpenMesh) and the
  // base (check_parameterization) start the ring at different neighbours;
  // the answer must be the same for every start, or a collapse the
  // simplification accepted is counted as a flip at the end.
  const std::vector<Vec3> P = {Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(-1, 0, 0), Vec3(0, -1, 0)};
  auto pos = [&](uint32_t v) { return P[v]; };
  maps::TriplePoint T[3];
  T[0].tri = {0, 1, 2}, T[0].b = {0.8, 0.1, 0.1};     // A, near c
  T[1].tri = {0, 3, 4}, T[1].b = {0.8, 0.1, 0.1};     // B
  T[2].tri = {0, 1, 2}, T[2].b = {0.4, 0.3, 0.3};     // C, outwards from A
  std::set<int> answers;
  for (uint32_t start = 0; start < 4; ++start) {
    maps::LevelRing R;
    for (uint32_t k = 0; k < 4; ++k) R.nb.push_back(1 + (start + k) % 4);
    auto ring = [&](uint32_t c) -> maps::LevelRing* { return c == 0 ? &R : nullptr; };
    answers.insert(maps::orientation_in_level(T, pos, ring));
  }
  CHECK(answers.size() == 1);
}

TEST_CASE("the ray chart unfolds a vertex star isometrically from the edge", "[base_domain]") {
  // The curve tracer decides sides and crossing points in the ray chart;
  // it must place the two faces beside the edge as the isometric edge chart
  // does (the z^a chart does not: it scales radii and angles), so that
  // curves through neighbouring charts agree with the flip check's charts.
  TriMesh cone = test::icosphere(0);
  for (Vec3& p : cone.points) p.z *= 0.6;  // unequal faces
  maps::BaseCharts charts(cone);
  const maps::HalfEdges& he = charts.halfedges();
  const uint32_t v = 0, w = he.to(he.out[v]);
  const double len = norm(cone.points[w] - cone.points[v]);
  int checked = 0, beside = 0;
  for (uint32_t f = 0; f < cone.faces.size(); ++f) {
    if (!charts.face_has_vertex(f, v)) continue;
    BaryPoint p;
    p.face = f;
    p.b[0] = 0.2, p.b[1] = 0.3, p.b[2] = 0.5;
    maps::P2 z;
    REQUIRE(charts.ray_chart(v, w, p, z));
    const Face& F = cone.faces[f];
    const Vec3 X = p.b[0] * cone.points[F[0]] + p.b[1] * cone.points[F[1]] + p.b[2] * cone.points[F[2]];
    CHECK(std::abs(std::sqrt(maps::dot2(z, z)) - norm(X - cone.points[v])) < 1e-12);  // distances from v kept
    ++checked;
    maps::P2 e;
    if (charts.edge_chart(v, w, p, e)) {  // a face beside (v, w): the edge chart scaled by |vw|
      CHECK(std::abs(z.x - len * e.x) < 1e-12);
      CHECK(std::abs(z.y - len * e.y) < 1e-12);
      ++beside;
    }
  }
  CHECK(checked == 5);
  CHECK(beside == 2);
}

TEST_CASE("snapshots are optional and do not change the base", "[base_domain]") {
  const TriMesh mesh = test::torus(32, 16);
  BaseDomainOptions opt;
  opt.base_vertices = 40;
  auto with = build_base_domain(mesh, opt);
  opt.keep_snapshots = false;
  auto without = build_base_domain(mesh, opt);
  REQUIRE(with.is_ok());
  REQUIRE(without.is_ok());
  CHECK(without->snapshots.empty());
  // Default: a snapshot each time the level halves, plus the base.
  REQUIRE(with->snapshots.size() >= 2);
  CHECK(with->snapshots.size() < size_t(with->levels));
  for (size_t i = 1; i < with->snapshots.size(); ++i) {
    CHECK(with->snapshots[i].level > with->snapshots[i - 1].level);
    if (i + 1 < with->snapshots.size())
      CHECK(2 * with->snapshots[i].mesh.points.size() <= with->snapshots[i - 1].mesh.points.size());
  }
  CHECK(2 * with->snapshots[0].mesh.points.size() <= mesh.points.size());
  CHECK(with->snapshots.back().level == with->levels);
  opt.keep_snapshots = true;
  opt.snapshot_shrink = 1.0;
  auto every = build_base_domain(mesh, opt);
  REQUIRE(every.is_ok());
  CHECK(every->snapshots.size() == size_t(every->levels));
  CHECK(every->base.faces == with->base.faces);
  CHECK(without->base.faces == with->base.faces);
  CHECK(without->base_to_input == with->base_to_input);
  CHECK(without->levels == with->levels);
}

TEST_CASE("automatic base size and visualization files", "[base_domain]") {
  const TriMesh mesh = test::bumpy_sphere(4);
  auto r = build_base_domain(mesh);
  REQUIRE(r.is_ok());
  // max(V/250, 40) = 40 for 2562 vertices, within 5%.
  CHECK(std::abs(double(r->base.points.size()) - 40.0) <= 2.0);
  const std::string prefix = std::string(NMC_BINARY_DIR) + "/test_base_domain_vis";
  REQUIRE(write_parameterization_visualization(mesh, *r, prefix).is_ok());
  for (const char* suffix : {"_patches.ply", "_curves.obj", "_base.obj"}) {
    FILE* f = std::fopen((prefix + suffix).c_str(), "r");
    REQUIRE(f);
    std::fseek(f, 0, SEEK_END);
    CHECK(std::ftell(f) > 100);
    std::fclose(f);
  }
}

TEST_CASE("base faces carry comparable surface area where curvature is uneven", "[base_domain]") {
  // A dome: the upper half of a sphere on an almost flat disc. The quadric
  // error of a collapse on the disc is about zero, so the quadric alone
  // (area_cap = 0: max/median 4.1 here; the default cap 4 is too loose to
  // matter on this small dome) spreads the disc over a few huge base faces,
  // which uniform refinement then samples as coarsely as the dome's small
  // ones. Cap 2 keeps the heaviest face near twice the median (2.1).
  TriMesh dome = test::icosphere(4);
  for (Vec3& p : dome.points)
    if (p.z < 0) p.z *= 0.05;
  BaseDomainOptions opt;
  opt.base_vertices = 60;
  opt.area_cap = 2;
  // Measured with the eager heap: with lazy legality the run stalls more
  // often, each stall loosens the cap (area_cap_relax), and the ratio is 3.02.
  opt.lazy_legality = false;
  auto r = build_base_domain(dome, opt);
  REQUIRE(r.is_ok());
  std::vector<double> areas = base_face_surface_areas(dome, *r);
  REQUIRE(areas.size() == r->base.faces.size());
  double total = 0;
  for (double a : areas) total += a;
  double input_area = 0;
  for (const Face& f : dome.faces)
    input_area += 0.5 * norm(cross(dome.points[f[1]] - dome.points[f[0]], dome.points[f[2]] - dome.points[f[0]]));
  CHECK(std::abs(total - input_area) <= 1e-9 * input_area);  // every input triangle counted once
  std::sort(areas.begin(), areas.end());
  const double ratio = areas.back() / areas[areas.size() / 2];
  INFO("max/median base-face surface area " << ratio);
  CHECK(ratio < 3.0);
  CHECK(std::abs(double(r->base.points.size()) - 60.0) <= 3.0);
  const ParamCheck c = check_parameterization(dome, *r);
  CHECK(c.vertices_outside == 0);
  CHECK(c.crossing_curves == 0);
}

TEST_CASE("every simplification level is free of parameterization flips", "[base_domain]") {
  // The collapse's flip check (maps_module.hh) must see every input triangle
  // whose chart the collapse changes, also those only carried by faces
  // around a ring vertex (wide_flip_check), and must not act on a stale
  // answer (recheck: OpenMesh's decimater re-asks only the collapsed
  // vertex's ring; without it two_components(3) shows one transient flip at
  // an intermediate level). Then every level, not only the base, passes
  // check_parameterization, which charts levels the same way.
  struct Case {
    TriMesh mesh;
    size_t request;
    const char* name;
  };
  const Case cases[] = {{test::bumpy_sphere(4), 60, "bumpy_sphere(4)"},
                        {test::genus_slab(3), 100, "genus_slab(3)"},
                        {test::two_components(3), 50, "two_components(3)"}};
  for (const Case& k : cases) {
    BaseDomainOptions opt;
    opt.base_vertices = k.request;
    opt.recheck = true;
    opt.snapshot_shrink = 1;  // every level
    auto r = build_base_domain(k.mesh, opt);
    REQUIRE(r.is_ok());
    REQUIRE(r->snapshots.size() > 3);
    size_t flips = 0, outside = 0, unchecked = 0;
    for (const auto& s : r->snapshots) {
      BaseDomain level;
      level.base = s.mesh;
      level.input_param = s.input_param;
      const ParamCheck c = check_parameterization(k.mesh, level);
      flips += c.flipped_triangles;
      outside += c.vertices_outside;
      unchecked += c.unchecked_triangles;
    }
    INFO(k.name << ": " << r->snapshots.size() << " levels");
    CHECK(flips == 0);
    CHECK(outside == 0);
    CHECK(unchecked == 0);
    CHECK(std::abs(double(r->base.points.size()) - double(k.request)) <= 0.05 * double(k.request));
  }
}

// build_base_domains: one simplification, several base sizes, each what a
// run of its own gives (the encoder's base search asks for N, 2N, 4N).
// Two base domains are the same: base, parameterization, levels, curves.
void check_same_domain(const BaseDomain& a, const BaseDomain& b) {
  CHECK(a.base.points == b.base.points);
  CHECK(a.base.faces == b.base.faces);
  CHECK(a.base_to_input == b.base_to_input);
  CHECK(a.levels == b.levels);
  CHECK(a.stall_refusals == b.stall_refusals);
  REQUIRE(a.input_param.size() == b.input_param.size());
  size_t differ = 0;
  for (size_t v = 0; v < a.input_param.size(); ++v)
    differ += a.input_param[v].face != b.input_param[v].face ||
              !std::equal(a.input_param[v].b, a.input_param[v].b + 3, b.input_param[v].b);
  CHECK(differ == 0);
  REQUIRE(a.snapshots.size() == b.snapshots.size());
  for (size_t k = 0; k < a.snapshots.size(); ++k) {
    CHECK(a.snapshots[k].level == b.snapshots[k].level);
    CHECK(a.snapshots[k].mesh.faces == b.snapshots[k].mesh.faces);
    CHECK(a.snapshots[k].to_input == b.snapshots[k].to_input);
  }
  REQUIRE(a.curves.size() == b.curves.size());
  for (size_t k = 0; k < a.curves.size(); ++k) CHECK(a.curves[k].points.size() == b.curves[k].points.size());
}

// BaseDomainOptions::automatic_max_deviation: the automatic base grows from
// max(40, V/250) (here the genus-3 need, 48) to the smallest size close
// enough to the input it carries.
TEST_CASE("the automatic base grows until it is close to the input", "[base_domain]") {
  const TriMesh mesh = test::genus_slab(3);
  BaseDomainOptions formula;
  formula.automatic_max_deviation = 0;
  // The eager heap: with lazy legality the formula's base is already within
  // the bound on this shape (deviation 0.092), so nothing would grow.
  formula.lazy_legality = false;
  auto fixed = build_base_domain(mesh, formula);
  REQUIRE(fixed.is_ok());
  CHECK(fixed->base.points.size() == 48);
  CHECK(fixed->target_vertices == 48);
  BaseDomainOptions o;
  o.lazy_legality = false;
  o.automatic_max_deviation = 0.15;
  o.automatic_min_input_per_base = 10;  // up to 108 base vertices
  REQUIRE(fixed->deviation > o.automatic_max_deviation);  // the formula's base is too far
  auto grown = build_base_domain(mesh, o);
  REQUIRE(grown.is_ok());
  INFO("grown to " << grown->base.points.size() << ", deviation " << grown->deviation);
  CHECK(grown->base.points.size() > 48);
  CHECK(grown->target_vertices == grown->base.points.size());
  CHECK(grown->deviation <= o.automatic_max_deviation);
  CHECK(grown->deviation == base_deviation(mesh, *grown));
  ParamCheck pc = check_parameterization(mesh, *grown);
  CHECK(pc.flipped_triangles == 0);
  CHECK(pc.crossing_curves == 0);
  // The smallest such size: every size from 48 up is too far or fails the
  // parameterization check (one simplification, stopping at each).
  std::vector<size_t> sizes;
  for (size_t n = 48; n < grown->base.points.size(); ++n) sizes.push_back(n);
  REQUIRE(sizes.size() >= 2);
  auto smaller = build_base_domains(mesh, sizes, formula);  // (requests: no growth, no cap)
  REQUIRE(smaller.is_ok());
  for (size_t k = 0; k < sizes.size(); ++k) {
    const BaseDomain& less = (*smaller)[k];
    const ParamCheck lc = check_parameterization(mesh, less);
    INFO("size " << sizes[k] << ": deviation " << less.deviation);
    CHECK(less.base.points.size() == sizes[k]);
    CHECK((less.deviation > o.automatic_max_deviation || lc.flipped_triangles > 0 || lc.crossing_curves > 0));
  }
  // The same base as a request of that size (a stop of the one run).
  BaseDomainOptions exact;
  exact.lazy_legality = false;
  exact.base_vertices = grown->base.points.size();
  auto requested = build_base_domain(mesh, exact);
  REQUIRE(requested.is_ok());
  check_same_domain(*grown, *requested);
  // The deviation has no unit: a scaled input grows the same.
  TriMesh big = mesh;
  for (Vec3& p : big.points) p = p * 1000.0;
  auto scaled = build_base_domain(big, o);
  REQUIRE(scaled.is_ok());
  CHECK(scaled->base.points.size() == grown->base.points.size());
  CHECK(std::abs(scaled->deviation - grown->deviation) < 1e-9);
  // build_base_domains' automatic request grows alike.
  auto many = build_base_domains(mesh, {0, 48}, o);
  REQUIRE(many.is_ok());
  check_same_domain((*many)[0], *grown);
  CHECK((*many)[1].base.points.size() == 48);
  // A cap (V / automatic_min_input_per_base) below the size found above:
  // no size up to it qualifies (checked above), so the formula's stays.
  o.automatic_min_input_per_base = mesh.points.size() / (grown->base.points.size() - 1) + 1;
  REQUIRE(mesh.points.size() / o.automatic_min_input_per_base < grown->base.points.size());
  auto capped = build_base_domain(mesh, o);
  REQUIRE(capped.is_ok());
  CHECK(capped->base.points.size() == 48);
}

TEST_CASE("several base sizes from one simplification equal runs of their own", "[base_domain]") {
  auto same = check_same_domain;
  // Two components (split by size), a request met at a pass end or within
  // one, the automatic size (0) and a request above the input.
  const TriMesh mesh = test::two_components(3);
  const std::vector<size_t> requests = {120, 30, 60, 0, 30, 5000};
  auto many = build_base_domains(mesh, requests);
  REQUIRE(many.is_ok());
  REQUIRE(many->size() == requests.size());
  for (size_t k = 0; k < requests.size(); ++k) {
    BaseDomainOptions o;
    o.base_vertices = requests[k];
    auto one = build_base_domain(mesh, o);
    REQUIRE(one.is_ok());
    INFO("request " << requests[k] << ": base " << one->base.points.size());
    same((*many)[k], *one);
  }
  CHECK((*many)[0].base.points.size() > (*many)[2].base.points.size());
  // A stalled run: the sizes below the stall all get the stalled base.
  const TriMesh thin = test::torus(96, 12, 1.0, 0.06);
  BaseDomainOptions strict;
  strict.max_relax_steps = 0;
  auto stalled = build_base_domains(thin, {24, 12, 200}, strict);
  REQUIRE(stalled.is_ok());
  for (size_t r : {24, 12, 200}) {
    strict.base_vertices = r;
    auto one = build_base_domain(thin, strict);
    REQUIRE(one.is_ok());
    INFO("thin request " << r);
    same((*stalled)[r == 24 ? 0 : r == 12 ? 1 : 2], *one);
  }
}

// BaseDomainOptions::retry_charts: where the simplification stalls at its
// loosest thresholds and collapses are refused because the z^a chart would
// flip input triangles, other radius powers of the chart place the carried
// points elsewhere; the base gets smaller and stays flip-free.
TEST_CASE("other charts let a stalled simplification go on without flips", "[base_domain]") {
  struct Case {
    TriMesh mesh;
    size_t request;
    const char* name;
  };
  // Both stall at the loosest thresholds with param_flip refusals (measured:
  // torus 12 -> 11 base vertices with other charts, bumpy sphere 14 -> 14).
  const Case cases[] = {{test::torus(64, 16, 1.0, 0.2), 10, "torus"},
                        {test::bumpy_sphere(5, 0.25, 12.0), 12, "bumpy_sphere(5)"}};
  size_t gained = 0;
  for (const Case& k : cases) {
    BaseDomainOptions opt;
    opt.base_vertices = k.request;
    // The eager heap, where the torus stalls at 12; lazy legality reaches
    // 11 without other charts.
    opt.lazy_legality = false;
    opt.retry_charts = 0;
    auto before = build_base_domain(k.mesh, opt);
    opt.retry_charts = 4;  // every radius power
    auto after = build_base_domain(k.mesh, opt);
    REQUIRE(before.is_ok());
    REQUIRE(after.is_ok());
    const ParamCheck c = check_parameterization(k.mesh, *after);
    std::printf("%-20s request %zu: base %zu without other charts, %zu with; flipped %zu crossings %zu\n", k.name,
                k.request, before->base.points.size(), after->base.points.size(), c.flipped_triangles,
                c.crossing_curves);
    INFO(k.name);
    CHECK(after->base.points.size() <= before->base.points.size());
    gained += before->base.points.size() - after->base.points.size();
    CHECK(c.flipped_triangles == 0);
    CHECK(c.unchecked_triangles == 0);
    CHECK(c.crossing_curves == 0);
    CHECK(c.vertices_outside == 0);
    CHECK(c.base_euler == c.input_euler);
  }
  CHECK(gained > 0);
}

// BaseDomainOptions::refuse_base_flips: a collapse whose new face would
// point against the input triangles it carries is refused, so no base face
// ends up flipped against its patch. Measured without it (session 10): the
// thin torus at 10 ends with 12 base vertices and 1 flipped base face, the
// bumpy sphere stalls at 14 for a request of 12; with it 11 and 12, none
// flipped.
TEST_CASE("no base face is flipped against the input it carries", "[base_domain]") {
  struct Case {
    TriMesh mesh;
    size_t request;
    const char* name;
    bool reaches;  // the request within 5 % (the torus stalls above it)
  };
  const Case cases[] = {{test::torus(64, 16, 1.0, 0.2), 10, "thin torus", false},
                        {test::bumpy_sphere(5, 0.25, 12.0), 12, "bumpy_sphere(5)", true}};
  for (const Case& k : cases) {
    BaseDomainOptions opt;
    opt.base_vertices = k.request;
    opt.refuse_base_flips = true;
    auto r = build_base_domain(k.mesh, opt);
    REQUIRE(r.is_ok());
    const ParamCheck c = check_parameterization(k.mesh, *r);
    std::printf("%-16s request %zu: base %zu, base_flipped %zu, flipped %zu, crossings %zu\n", k.name, k.request,
                r->base.points.size(), c.base_flipped_faces, c.flipped_triangles, c.crossing_curves);
    INFO(k.name);
    CHECK(c.base_flipped_faces == 0);
    check_param_invariants(c, *r);
    if (k.reaches) CHECK(std::abs(double(r->base.points.size()) - double(k.request)) <= 0.05 * double(k.request));
    // The same base on one thread (the check runs on the heap builds' helper too).
    opt.threads = 1;
    auto one = build_base_domain(k.mesh, opt);
    REQUIRE(one.is_ok());
    CHECK(one->base.faces == r->base.faces);
    bool same = one->input_param.size() == r->input_param.size();
    for (size_t i = 0; same && i < r->input_param.size(); ++i)
      same = one->input_param[i].face == r->input_param[i].face &&
             std::equal(one->input_param[i].b, one->input_param[i].b + 3, r->input_param[i].b);
    CHECK(same);
  }
}

// BaseDomainOptions::pass_unchartable: input triangles that no level chart
// holds, left where a collapse ran on a stale answer, no longer refuse every
// later collapse around them when none of their points moves. Measured
// (session 10): this bumpy sphere of 40962 vertices stalls at 1821 base
// vertices for a request of 164 without it (7049 of the stuck pass's 11520
// refusals were such triangles), and reaches 164 with it.
TEST_CASE("triangles without a chart before a collapse do not stall the simplification", "[base_domain]") {
  const TriMesh mesh = test::bumpy_sphere(6);
  BaseDomainOptions opt;
  opt.base_vertices = 164;
  opt.pass_unchartable = true;
  auto r = build_base_domain(mesh, opt);
  REQUIRE(r.is_ok());
  const ParamCheck c = check_parameterization(mesh, *r);
  std::printf("bumpy_sphere(6)  request 164: base %zu, flipped %zu, unchecked %zu, crossings %zu, base_flipped %zu\n",
              r->base.points.size(), c.flipped_triangles, c.unchecked_triangles, c.crossing_curves,
              c.base_flipped_faces);
  CHECK(std::abs(double(r->base.points.size()) - 164.0) <= 0.05 * 164.0);
  CHECK(r->stall_refusals.empty());
  check_param_invariants(c, *r);
  opt.threads = 1;
  auto one = build_base_domain(mesh, opt);
  REQUIRE(one.is_ok());
  CHECK(one->base.faces == r->base.faces);
}

namespace {

// A case that stalls above its request (opt.base_vertices) without `option`
// reaches it with it, every parameterization invariant holding, and the same
// on 1 thread as on 2 (an accepted collapse's re-placement is repeated in
// preprocess_collapse). Returns the checks without and with the option.
std::pair<ParamCheck, ParamCheck> check_option_reaches_request(const TriMesh& mesh, BaseDomainOptions opt,
                                                               bool BaseDomainOptions::*option, const char* what) {
  const double request = double(opt.base_vertices);
  const auto [without, with] = without_and_with(mesh, opt, option);
  const ParamCheck c0 = check_parameterization(mesh, without);
  const ParamCheck c = check_parameterization(mesh, with);
  std::printf("%s, request %zu: base %zu without, %zu with; flipped %zu crossings %zu base_flipped %zu -> %zu\n", what,
              opt.base_vertices, without.base.points.size(), with.base.points.size(), c.flipped_triangles,
              c.crossing_curves, c0.base_flipped_faces, c.base_flipped_faces);
  CHECK(!without.stall_refusals.empty());  // the case stalls without it
  CHECK(double(without.base.points.size()) > 1.05 * request);
  CHECK(with.stall_refusals.empty());
  CHECK(std::abs(double(with.base.points.size()) - request) <= 0.05 * request);
  check_param_invariants(c, with);
  opt.*option = true;
  opt.threads = 1;
  auto one = build_base_domain(mesh, opt);
  REQUIRE(one.is_ok());
  check_same_domain(*one, with);
  return {c0, c};
}

// A stall option leaves a run that does not stall (this bumpy sphere down to
// `request`) unchanged: the same base with `option` off and on.
void check_unchanged_without_stall(size_t request, bool BaseDomainOptions::*option) {
  BaseDomainOptions opt;
  opt.base_vertices = request;
  const auto [without, with] = without_and_with(test::bumpy_sphere(4, 0.25, 12.0), opt, option);
  CHECK(without.stall_refusals.empty());
  check_same_domain(without, with);
}

}  // namespace

// BaseDomainOptions::untangle_after_stall: once the simplification has
// stalled with collapses refused because their relocated points would flip
// input triangles, those points are re-placed by a convex-combination solve
// and the collapse is taken if nothing flips. Measured (session 11): this
// bumpy sphere stalls at 14 base vertices for a request of 12 without it and
// reaches 12 with it, every parameterization invariant holding.
TEST_CASE("untangling the relocated points after a stall reaches the request", "[base_domain]") {
  BaseDomainOptions opt;
  opt.base_vertices = 12;
  check_option_reaches_request(test::bumpy_sphere(5, 0.25, 12.0), opt, &BaseDomainOptions::untangle_after_stall,
                               "bumpy_sphere(5, 0.25, 12), untangling");
}

// A run that does not stall never untangles: the same base either way.
TEST_CASE("untangling after a stall leaves runs that do not stall unchanged", "[base_domain]") {
  check_unchanged_without_stall(12, &BaseDomainOptions::untangle_after_stall);
}

// BaseDomainOptions::relax_folds_after_stall: once the simplification has
// stalled at its loosest thresholds (untangling included), one step without
// the normal-dot tests, every collapse checked against flipping a base face
// over the input it carries. Measured (session 12): this torus stalls at 9
// base vertices for a request of 8 with untangling alone (refused by the
// dot tests: outer_dot 1, right_dot 1) and reaches 8 with the step.
TEST_CASE("one step beyond the loosest thresholds after a stall reaches the request", "[base_domain]") {
  BaseDomainOptions opt;
  opt.base_vertices = 8;
  opt.untangle_after_stall = true;
  const auto [c0, c] = check_option_reaches_request(test::torus(48, 16), opt,
                                                    &BaseDomainOptions::relax_folds_after_stall, "torus(48, 16), the step");
  CHECK(c.base_flipped_faces <= c0.base_flipped_faces);  // the step flips no base face over its patch
}

// A run that does not stall never takes the step: the same base either way.
TEST_CASE("the step beyond the loosest thresholds leaves runs that do not stall unchanged", "[base_domain]") {
  check_unchanged_without_stall(8, &BaseDomainOptions::relax_folds_after_stall);
}

// BaseDomainOptions::flip_after_stall: once the simplification has stalled
// for good, the base-flip pass of the remesher flips edges of the level mesh
// (re-expressing the points of the two faces in the flipped pair) and the
// collapses resume. Measured (session 13): this two-hole slab stalls at 16
// base vertices without it (also for requests 12 and 14) and reaches 15 with
// 5 flips, every parameterization invariant holding.
TEST_CASE("edge flips after a stall let the simplification reach the request", "[base_domain]") {
  BaseDomainOptions opt;
  opt.base_vertices = 15;
  const TriMesh mesh = test::genus_slab(2, 2);
  const auto [c0, c] =
      check_option_reaches_request(mesh, opt, &BaseDomainOptions::flip_after_stall, "genus_slab(2, 2), stall flips");
  CHECK(c.base_flipped_faces <= c0.base_flipped_faces);
  opt.flip_after_stall = true;
  auto with = build_base_domain(mesh, opt);
  REQUIRE(with.is_ok());
  CHECK(with->stall_flips > 0);
  // The base is a closed oriented manifold of the input's genus (the flips
  // kept the link condition: no duplicate edge).
  CHECK(validate_closed_manifold(with->base).is_ok());
  CHECK(euler(with->base) == euler(mesh));
}

// A run that does not stall never flips: the same base either way.
TEST_CASE("edge flips after a stall leave runs that do not stall unchanged", "[base_domain]") {
  check_unchanged_without_stall(12, &BaseDomainOptions::flip_after_stall);
}

// BaseDomainOptions::fan_chart_after_stall: once the simplification has
// stalled with collapses refused because the z^a chart of the star would
// flip input triangles, such a collapse also tries the new fan unfolded
// isometrically around v1 (the level charts that check the relocated points
// unfold the same faces so) with v0 at the centroid of its ring. Measured
// (session 14): this three-hole slab stalls at 26 base vertices for a
// request of 24 without it and reaches 24 with it, every parameterization
// invariant holding.
TEST_CASE("the fan chart after a stall reaches the request", "[base_domain]") {
  BaseDomainOptions opt;
  opt.base_vertices = 24;
  check_option_reaches_request(test::genus_slab(3, 3), opt, &BaseDomainOptions::fan_chart_after_stall,
                               "genus_slab(3, 3), fan chart");
}

// A run that does not stall never tries the fan chart: the same base either way.
TEST_CASE("the fan chart after a stall leaves runs that do not stall unchanged", "[base_domain]") {
  check_unchanged_without_stall(12, &BaseDomainOptions::fan_chart_after_stall);
}

// BaseDomainOptions::harmonic_fan_chart_after_stall: once the simplification
// has stalled with collapses refused because the z^a chart of the star would
// flip input triangles, such a collapse also tries the fan chart with v0 at
// the cotangent-weighted mean of its ring (the place that distorts the old
// faces least). Measured (session 15): this two-hole slab stalls at 16 base
// vertices for a request of 15 without it (and with the weighted chart
// alone) and reaches 15 with it, every parameterization invariant holding.
TEST_CASE("the harmonic fan chart after a stall reaches the request", "[base_domain]") {
  BaseDomainOptions opt;
  opt.base_vertices = 15;
  check_option_reaches_request(test::genus_slab(2, 2), opt, &BaseDomainOptions::harmonic_fan_chart_after_stall,
                               "genus_slab(2, 2), harmonic fan chart");
}

// A run that does not stall never tries it: the same base either way.
TEST_CASE("the harmonic fan chart after a stall leaves runs that do not stall unchanged", "[base_domain]") {
  check_unchanged_without_stall(12, &BaseDomainOptions::harmonic_fan_chart_after_stall);
}

// BaseDomainOptions::weighted_chart_after_stall: the z^a angles at v0 scaled
// unevenly, the faces that carry removed vertices keeping nearly their 3D
// shape. Measured (session 15): this three-hole slab stalls at 26 base
// vertices for a request of 24 without it and reaches 24 with it, every
// parameterization invariant holding.
TEST_CASE("the weighted chart after a stall reaches the request", "[base_domain]") {
  BaseDomainOptions opt;
  opt.base_vertices = 24;
  check_option_reaches_request(test::genus_slab(3, 3), opt, &BaseDomainOptions::weighted_chart_after_stall,
                               "genus_slab(3, 3), weighted chart");
}

// A run that does not stall never tries it: the same base either way.
TEST_CASE("the weighted chart after a stall leaves runs that do not stall unchanged", "[base_domain]") {
  check_unchanged_without_stall(12, &BaseDomainOptions::weighted_chart_after_stall);
}

// flatten_ring_weighted: the angles sum to 2π, equal weights give the z^a
// angles, and a face with a much smaller weight keeps its 3D angle more
// nearly than under the z^a map.
TEST_CASE("the weighted flattening spreads the cone angle by weight", "[base_domain]") {
  const Vec3 c{0, 0, 0.4};  // a cone: the angles at c sum to less than 2π
  std::vector<Vec3> ring;
  for (int k = 0; k < 6; ++k) ring.push_back(Vec3{std::cos(k * M_PI / 3), std::sin(k * M_PI / 3), 0});
  std::vector<maps::P2> za, zw;
  std::vector<double> scaled;
  REQUIRE(maps::flatten_ring(c, ring, za, &scaled));
  auto angle_at = [](const std::vector<maps::P2>& z, size_t k) {
    const maps::P2 a = z[k], b = z[(k + 1) % z.size()];
    double t = std::atan2(b.y, b.x) - std::atan2(a.y, a.x);
    while (t <= 0) t += 2 * M_PI;
    return t;
  };
  REQUIRE(maps::flatten_ring_weighted(c, ring, std::vector<double>(6, 1.0), zw));
  for (size_t k = 0; k < 6; ++k) CHECK(std::abs(angle_at(zw, k) - scaled[k]) < 1e-9);
  std::vector<double> g(6, 1.0);
  g[2] = 0.01;
  REQUIRE(maps::flatten_ring_weighted(c, ring, g, zw));
  double sum = 0;
  for (size_t k = 0; k < 6; ++k) sum += angle_at(zw, k);
  CHECK(std::abs(sum - 2 * M_PI) < 1e-9);
  const double theta2 = std::atan2(norm(cross(ring[2] - c, ring[3] - c)), dot(ring[2] - c, ring[3] - c));
  CHECK(std::abs(angle_at(zw, 2) - theta2) < 0.05 * std::abs(scaled[2] - theta2));
}

// BaseDomainOptions::lag_relax: a star whose faces are much smaller than
// the level's mean face (a region the strict thresholds left behind) is
// judged with relaxed thresholds before the whole mesh stalls. Measured
// (session 14): this two-hole slab stalls at 16 base vertices for a request
// of 15 without it and reaches 15 with lag_relax 3, every parameterization
// invariant holding, the same on 1 thread as on 2.
TEST_CASE("relaxing lagging stars early reaches the request", "[base_domain]") {
  const TriMesh mesh = test::genus_slab(2, 2);
  BaseDomainOptions opt;
  opt.base_vertices = 15;
  auto without = build_base_domain(mesh, opt);
  opt.lag_relax = 3;
  auto with = build_base_domain(mesh, opt);
  REQUIRE(without.is_ok());
  REQUIRE(with.is_ok());
  std::printf("genus_slab(2, 2), request 15: base %zu without lag relaxation, %zu with\n", without->base.points.size(),
              with->base.points.size());
  CHECK(!without->stall_refusals.empty());
  CHECK(double(without->base.points.size()) > 1.05 * 15);
  CHECK(with->stall_refusals.empty());
  CHECK(std::abs(double(with->base.points.size()) - 15.0) <= 0.05 * 15);
  check_param_invariants(check_parameterization(mesh, *with), *with);
  opt.threads = 1;
  auto one = build_base_domain(mesh, opt);
  REQUIRE(one.is_ok());
  check_same_domain(*one, *with);
}

// HalfEdges (maps_flatten.cpp): opp[h] is the least half-edge running the
// other way, out[v] the least half-edge from v, as a map of (from, to)
// keeping each key's first half-edge gives, also where a directed edge
// repeats (a mesh not oriented consistently) or has no opposite.
TEST_CASE("half-edges: opposites and outgoing as a first-wins map gives them", "[base_domain]") {
  TriMesh m = test::torus(12, 8);
  m.faces.push_back(m.faces[5]);                                   // its directed edges twice
  m.faces.push_back({m.faces[7][0], m.faces[7][2], m.faces[7][1]});  // reversed copy
  const uint32_t n = uint32_t(m.points.size());
  m.points.insert(m.points.end(), {{9, 9, 9}, {9, 10, 9}, {10, 9, 9}, {5, 5, 5}});
  m.faces.push_back({n, n + 1, n + 2});  // a lone face: no opposites; n + 3 unused
  const maps::HalfEdges he(m);
  const size_t nh = 3 * m.faces.size();
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> first;
  std::vector<uint32_t> out(m.points.size(), maps::HalfEdges::kNone);
  for (uint32_t h = 0; h < nh; ++h) {
    first.emplace(std::make_pair(he.from(h), he.to(h)), h);
    if (out[he.from(h)] == maps::HalfEdges::kNone) out[he.from(h)] = h;
  }
  REQUIRE(he.opp.size() == nh);
  CHECK(he.out == out);
  CHECK(he.out[n + 3] == maps::HalfEdges::kNone);
  size_t wrong = 0, none = 0;
  for (uint32_t h = 0; h < nh; ++h) {
    const auto it = first.find({he.to(h), he.from(h)});
    wrong += he.opp[h] != (it == first.end() ? maps::HalfEdges::kNone : it->second);
    none += he.opp[h] == maps::HalfEdges::kNone;
  }
  CHECK(wrong == 0);
  CHECK(none == 3);  // the lone face's
}

// Shapes whose simplification stalls and relaxes (thin torus), needs other
// charts (torus, retry_charts) or has two components: for the tests that
// compare two ways of running the same simplification.
namespace {
struct SimplificationCase {
  TriMesh mesh;
  size_t request;
  int retry_charts;
  const char* name;
};
std::vector<SimplificationCase> simplification_cases() {
  std::vector<SimplificationCase> cases;
  cases.push_back({test::torus(96, 12, 1.0, 0.06), 24, 0, "thin torus"});
  cases.push_back({test::torus(64, 16, 1.0, 0.2), 10, 4, "torus, other charts"});
  cases.push_back({test::two_components(3), 30, 0, "two components"});
  return cases;
}
}  // namespace

// MapsDecimater judges the vertices of a heap build on two threads
// (BaseDomainOptions::threads): the same base as on one, on shapes whose
// simplification stalls and relaxes (thin torus), needs other charts
// (torus, retry_charts, whose choices the helper records for the collapse)
// or has two components.
TEST_CASE("the simplification gives the same base on one thread or two", "[base_domain]") {
  for (const SimplificationCase& k : simplification_cases())
    for (bool lazy : {false, true}) {  // the eager heap builds are the ones judged on two threads
      INFO(k.name << (lazy ? ", lazy legality" : ", eager heap"));
      BaseDomainOptions opt;
      opt.base_vertices = k.request;
      opt.retry_charts = k.retry_charts;
      opt.lazy_legality = lazy;
      opt.threads = 1;
      auto one = build_base_domain(k.mesh, opt);
      opt.threads = 2;
      auto two = build_base_domain(k.mesh, opt);
      REQUIRE(one.is_ok());
      REQUIRE(two.is_ok());
      CHECK(one->base.points.size() < k.mesh.points.size() / 10);  // it simplified
      check_same_domain(*one, *two);
    }
}

// BaseDomainOptions::lazy_legality with its checks (clean_fallback): where
// the lazy run stalls the eager one is built too and the smaller base that
// passes check_parameterization is kept, so the base is never larger than a
// clean run of either kind alone, and every invariant holds. The bumpy
// sphere with refuse_base_flips stalls lazily (29 for 12) and not eagerly.
TEST_CASE("lazy legality keeps the smaller checked base of the lazy and the eager run", "[base_domain]") {
  std::vector<std::pair<SimplificationCase, bool>> cases;  // bool: refuse_base_flips
  for (SimplificationCase& k : simplification_cases()) cases.emplace_back(std::move(k), false);
  cases.emplace_back(SimplificationCase{test::bumpy_sphere(5, 0.25, 12.0), 12, 0, "bumpy_sphere(5), base flips"}, true);
  size_t gained = 0;
  for (const auto& [k, base_flips] : cases) {
    INFO(k.name);
    BaseDomainOptions opt;
    opt.base_vertices = k.request;
    opt.retry_charts = k.retry_charts;
    opt.refuse_base_flips = base_flips;
    auto settled = build_base_domain(k.mesh, opt);
    REQUIRE(settled.is_ok());
    const ParamCheck c = check_parameterization(k.mesh, *settled);
    check_param_invariants(c, *settled);
    opt.clean_fallback = 0;  // the runs as they are
    size_t smallest_clean = SIZE_MAX, lazy_size = 0;
    for (bool lazy : {true, false}) {
      opt.lazy_legality = lazy;
      auto alone = build_base_domain(k.mesh, opt);
      REQUIRE(alone.is_ok());
      const ParamCheck a = check_parameterization(k.mesh, *alone);
      const bool clean = !a.flipped_triangles && !a.crossing_curves && !a.vertices_outside && !alone->curve_failures;
      std::printf("%-28s request %zu: %s base %zu%s\n", k.name, k.request, lazy ? "lazy " : "eager",
                  alone->base.points.size(), clean ? "" : " (fails the check)");
      if (clean) smallest_clean = std::min(smallest_clean, alone->base.points.size());
      if (lazy) lazy_size = alone->base.points.size();
    }
    CHECK(settled->base.points.size() <= smallest_clean);
    if (lazy_size > settled->base.points.size()) gained += lazy_size - settled->base.points.size();
  }
  CHECK(gained > 0);  // the eager run was needed somewhere
}

// The flip check keeps rule-3 charts of unmoved triangles around vertices
// outside the star until their points or that vertex's ring change
// (BaseDomainOptions::chart_memo): the same base, parameterization and
// refusal counts as computing them afresh, on one thread or two. Mode 2
// compares every kept value with a fresh one and fails the build on a
// mismatch, so a missed invalidation fails here.
TEST_CASE("the flip check's chart memo gives the same base as charting afresh", "[base_domain]") {
  for (const SimplificationCase& k : simplification_cases()) {
    INFO(k.name);
    BaseDomainOptions opt;
    opt.base_vertices = k.request;
    opt.retry_charts = k.retry_charts;
    opt.chart_memo = 0;
    opt.threads = 1;
    auto fresh = build_base_domain(k.mesh, opt);
    REQUIRE(fresh.is_ok());
    CHECK(fresh->base.points.size() < k.mesh.points.size() / 10);  // it simplified
    for (int threads : {1, 2})
      for (int memo : {1, 2}) {
        INFO("threads " << threads << ", chart_memo " << memo);
        opt.threads = threads;
        opt.chart_memo = memo;
        auto kept = build_base_domain(k.mesh, opt);
        REQUIRE(kept.is_ok());  // chart_memo 2: no kept value differed from a fresh one
        check_same_domain(*fresh, *kept);
      }
  }
}

// compute_curves where the charts near a base vertex disagree: an input
// neighbour q of base vertex a whose parameter is moved just across base
// edge (a, c), onto the side of face F1 = (a, c, b), makes the side change
// from − to + twice around a; the walk from the wrong one circles q and
// comes back to a. The tracer tries the other ways out (and the walk from
// c), so every curve is still traced (session 12: femur's 6 failed curves).
TEST_CASE("curves are traced where the side changes more than once around a base vertex", "[base_domain]") {
  const TriMesh mesh = test::icosphere(3);
  BaseDomainOptions opt;
  opt.base_vertices = 12;
  auto r = build_base_domain(mesh, opt);
  REQUIRE(r.is_ok());
  REQUIRE(r->curve_failures == 0);
  const BaseDomain& d = *r;
  size_t tried = 0;
  for (uint32_t f1 = 0; f1 < d.base.faces.size() && f1 < 4; ++f1) {
    const Face& F = d.base.faces[f1];
    const uint32_t A = d.base_to_input[F[0]];
    // Input neighbours of A that are not base vertices.
    std::set<uint32_t> nb;
    for (const Face& G : mesh.faces)
      for (int k = 0; k < 3; ++k)
        if (G[k] == A) nb.insert({G[(k + 1) % 3], G[(k + 2) % 3]});
    for (uint32_t q : nb) {
      if (d.input_to_base[q] != BaseDomain::kNotBase) continue;
      BaseDomain moved = d;
      moved.input_param[q] = BaryPoint{f1, {0.9, 0.05, 0.05}};  // near a = F[0], inside F1
      compute_curves(mesh, moved);
      INFO("base face " << f1 << ", input vertex " << q);
      CHECK(moved.curve_failures == 0);
      ++tried;
    }
  }
  CHECK(tried > 0);
}

// Angle deficits: the icosahedron's are all 2π − 5·π/3; on any closed
// genus-0 surface they sum to 4π (Gauss–Bonnet), spike or not.
TEST_CASE("angle deficits of an icosahedron and of a sphere with a spike", "[base_domain]") {
  for (double d : angle_deficits(test::icosahedron())) CHECK(d == Approx(M_PI / 3));
  TriMesh spiky = test::icosphere(3);
  spiky.points[7] = spiky.points[7] * 3.0;
  const std::vector<double> deficit = angle_deficits(spiky);
  double sum = 0;
  for (double d : deficit) sum += d;
  CHECK(sum == Approx(4 * M_PI));
  CHECK(deficit[7] > 300 * M_PI / 180);
}

// BaseDomainOptions::keep_spike_deficit_deg: a sphere with one vertex pulled
// far out. The simplification removes the tip (and the normal mesh, which
// interpolates base vertices, would cut the spike off); with the option the
// tip is a base vertex, the request is still met and no level flips.
TEST_CASE("spike tips stay base vertices with keep_spike_deficit_deg", "[base_domain]") {
  TriMesh spiky = test::icosphere(3);
  const uint32_t tip = 7;
  spiky.points[tip] = spiky.points[tip] * 3.0;
  const double deficit_deg = angle_deficits(spiky)[tip] * 180 / M_PI;
  REQUIRE(deficit_deg > 240);
  BaseDomainOptions opt;
  opt.base_vertices = 12;
  auto without = build_base_domain(spiky, opt);
  REQUIRE(without.is_ok());
  CHECK(without->input_to_base[tip] == BaseDomain::kNotBase);
  opt.keep_spike_deficit_deg = 180;
  auto with = build_base_domain(spiky, opt);
  REQUIRE(with.is_ok());
  CHECK(with->input_to_base[tip] != BaseDomain::kNotBase);
  CHECK(with->base.points.size() == 12);
  CHECK(check_parameterization(spiky, *with).flipped_triangles == 0);
  // A threshold above the tip's deficit changes nothing.
  opt.keep_spike_deficit_deg = deficit_deg + 1;
  auto above = build_base_domain(spiky, opt);
  REQUIRE(above.is_ok());
  check_same_domain(*without, *above);
}
