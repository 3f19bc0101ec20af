// Base edge splits after stages 1–2 of "Normal Meshes" (Guskov et al.,
// SIGGRAPH 2000, §3; nmc/remesh/base_split.h): the split base is still a
// valid domain for the global parameterization with the same topology, every
// re-expressed input vertex keeps its point of the split quad's chart, and a
// base face carrying far more of the input than the median gets split.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/base_split.h"
#include "nmc/remesh/mesh_io.h"
#include "nmc/remesh/normal_remesh.h"
#include "base_pass_checks.h"
#include "shapes.h"
#include "../remesh/src/base_edit.h"

using namespace nmc;

namespace {

int euler(const TriMesh& m) {
  std::set<std::pair<uint32_t, uint32_t>> edges;
  for (const Face& f : m.faces)
    for (int k = 0; k < 3; ++k) edges.insert(std::minmax(f[k], f[(k + 1) % 3]));
  return int(m.points.size()) - int(edges.size()) + int(m.faces.size());
}

// A hemisphere closed by a flat disk (a sphere with z clamped to 0): the
// simplification's quadrics see no error on the disk, so its base faces grow
// far larger than the rest (max/median input area about 17 at 24 base
// vertices).
TriMesh capped_sphere() {
  TriMesh m = test::icosphere(4);
  for (Vec3& p : m.points) p.z = std::min(p.z, 0.0);
  return m;
}

BaseDomain base_of(const TriMesh& mesh, size_t request) {
  BaseDomainOptions bo;
  bo.base_vertices = request;
  auto r = build_base_domain(mesh, bo);
  REQUIRE(r.is_ok());
  return std::move(*r);
}

double max_over_median(std::vector<double> w) {
  const double mx = *std::max_element(w.begin(), w.end());
  std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
  return mx / w[w.size() / 2];
}

// Splits with `o` and checks the domain; returns the stats.
BaseSplitStats check_split(const TriMesh& mesh, BaseDomain& d, const BaseSplitOptions& o, const char* name) {
  const BaseDomain old = d;
  const ParamCheck before = check_parameterization(mesh, d);
  const size_t empty_before = test::empty_base_faces(d);
  BaseSplitStats st;
  REQUIRE(split_base_edges(mesh, d, o, &st).is_ok());
  const ParamCheck after = check_parameterization(mesh, d);
  std::printf("%-16s base %zu -> %zu splits=%zu refused=%zu rounds=%d ratio %.2f -> %.2f flipped %zu -> %zu\n", name,
              old.base.points.size(), d.base.points.size(), st.splits, st.refused_by_check, st.rounds,
              st.ratio_before, st.ratio_after, before.flipped_triangles, after.flipped_triangles);
  INFO(name);
  test::check_base_pass_kept_domain(mesh, d, before, after, empty_before);
  CHECK(after.base_euler == before.base_euler);
  CHECK(euler(d.base) == euler(mesh));
  const Status ok = validate_closed_manifold(d.base);
  INFO(ok.to_string());
  CHECK(ok.is_ok());
  // One vertex and two faces per split; base vertices are input vertices.
  REQUIRE(st.kept.size() == st.splits);
  CHECK(d.base.points.size() == old.base.points.size() + st.splits);
  CHECK(d.base.faces.size() == old.base.faces.size() + 2 * st.splits);
  for (uint32_t b = 0; b < d.base_to_input.size(); ++b) {
    CHECK(d.input_to_base[d.base_to_input[b]] == b);
    CHECK(d.base.points[b] == mesh.points[d.base_to_input[b]]);
  }
  CHECK(d.snapshots.back().to_input == d.base_to_input);
  CHECK(std::abs(st.ratio_after - max_over_median(base_face_surface_areas(mesh, d))) < 1e-12 * st.ratio_after);
  return st;
}

// The re-expression is exact: with one round (splits on disjoint face pairs
// of the old base), every input vertex of a split quad has the same point of
// the quad's isometric chart before (old face, old barycentrics) and after
// (new face around m, new barycentrics, m at its vertex's old chart point).
void check_exact(const TriMesh& mesh, const BaseDomain& old, const BaseDomain& d, const BaseSplitStats& st) {
  const TriMesh& B = old.base;
  size_t checked = 0;
  for (size_t i = 0; i < st.kept.size(); ++i) {
    const uint32_t m = uint32_t(old.base.points.size() + i);
    uint32_t a = st.kept[i].first, c = st.kept[i].second;
    std::vector<uint32_t> fs;
    for (uint32_t f = 0; f < B.faces.size(); ++f) {
      const Face& F = B.faces[f];
      if (std::count(F.begin(), F.end(), a) && std::count(F.begin(), F.end(), c)) fs.push_back(f);
    }
    REQUIRE(fs.size() == 2);
    auto corner = [](const Face& F, uint32_t v) { return int(std::find(F.begin(), F.end(), v) - F.begin()); };
    if (B.faces[fs[0]][(corner(B.faces[fs[0]], a) + 1) % 3] != c) std::swap(a, c);
    const Face& F1 = B.faces[fs[0]];
    const Face& F2 = B.faces[fs[1]];
    const uint32_t b = F1[(corner(F1, c) + 1) % 3], dd = F2[(corner(F2, a) + 1) % 3];
    std::map<uint32_t, maps::P2> q;
    q[a] = {0, 0};
    q[c] = {norm(B.points[c] - B.points[a]), 0};
    q[b] = base_edit::place(B.points[a], B.points[c], B.points[b], true);
    q[dd] = base_edit::place(B.points[a], B.points[c], B.points[dd], false);
    auto chart = [&](const BaryPoint& p, const Face& F) {
      maps::P2 z{0, 0};
      for (int k = 0; k < 3; ++k) z = z + p.b[k] * q.at(F[k]);
      return z;
    };
    const uint32_t u = d.base_to_input[m];
    const BaryPoint& pu = old.input_param[u];
    REQUIRE((pu.face == fs[0] || pu.face == fs[1]));
    q[m] = chart(pu, B.faces[pu.face]);
    const double len = q[c].x;
    for (uint32_t v = 0; v < mesh.points.size(); ++v) {
      const BaryPoint& p0 = old.input_param[v];
      if (p0.face != fs[0] && p0.face != fs[1]) continue;
      const BaryPoint& p1 = d.input_param[v];
      const Face& G = d.base.faces[p1.face];
      REQUIRE(std::count(G.begin(), G.end(), m) == 1);  // in one of the four new faces
      const maps::P2 z0 = chart(p0, B.faces[p0.face]), z1 = chart(p1, G);
      CHECK(std::hypot(z0.x - z1.x, z0.y - z1.y) <= 1e-9 * len);
      ++checked;
    }
  }
  CHECK(checked > 0);
}

}  // namespace

TEST_CASE("base splits balance a base face that carries far more of the input", "[base_split]") {
  const TriMesh mesh = capped_sphere();
  BaseDomain d = base_of(mesh, 24);
  const double ratio = max_over_median(base_face_surface_areas(mesh, d));
  BaseSplitOptions o;
  o.enabled = true;
  o.max_ratio = 4;
  o.max_added_fraction = 1;
  REQUIRE(ratio > o.max_ratio);  // the shape has its big patch
  const BaseSplitStats st = check_split(mesh, d, o, "capped sphere");
  CHECK(st.splits > 0);
  CHECK(st.ratio_before == Approx(ratio));
  CHECK(st.ratio_after < ratio);
  CHECK(st.ratio_after <= o.max_ratio);
}

TEST_CASE("base splits re-express the input points exactly", "[base_split]") {
  const TriMesh mesh = capped_sphere();
  BaseDomain d = base_of(mesh, 24);
  const BaseDomain old = d;
  BaseSplitOptions o;
  o.enabled = true;
  o.max_ratio = 2;
  o.max_rounds = 1;
  const BaseSplitStats st = check_split(mesh, d, o, "one round");
  CHECK(st.splits > 1);
  check_exact(mesh, old, d, st);
}

TEST_CASE("base splits keep a valid domain on generated shapes", "[base_split]") {
  BaseSplitOptions o;
  o.enabled = true;
  o.max_ratio = 2;
  size_t splits = test::run_on_generated_shapes([&](const TriMesh& mesh, size_t request, const char* name) {
    BaseDomain d = base_of(mesh, request);
    // Flipped first, as the remesher may run them (BaseSplitOptions::after_flips):
    // the flips also give every base face an input vertex (genus_slab's
    // simplification leaves four without), which check_split asks of the result.
    REQUIRE(improve_base_shape(mesh, d, BaseFlipOptions()).is_ok());
    return check_split(mesh, d, o, name).splits;
  });
  CHECK(splits > 0);
}

TEST_CASE("base splits: the cap on added vertices", "[base_split]") {
  const TriMesh mesh = capped_sphere();
  BaseDomain d = base_of(mesh, 24);
  const size_t n = d.base.points.size();
  BaseSplitOptions o;
  o.enabled = true;
  o.max_ratio = 1;  // every face above the median
  o.max_added_fraction = 0.25;
  const BaseSplitStats st = check_split(mesh, d, o, "capped");
  CHECK(st.splits > 0);
  CHECK(st.splits <= size_t(0.25 * double(n)));
}

TEST_CASE("base splits refuse a negative ratio or added share, and leave the domain alone", "[base_split]") {
  const TriMesh mesh = capped_sphere();
  BaseDomain d = base_of(mesh, 24);
  const TriMesh before = d.base;
  for (const auto& [ratio, added] : {std::pair{-1.0, 0.5}, std::pair{4.0, -0.5}, std::pair{4.0, double(NAN)}}) {
    BaseSplitOptions o;
    o.enabled = true;
    o.max_ratio = ratio;
    o.max_added_fraction = added;
    CHECK_FALSE(split_base_edges(mesh, d, o).is_ok());
    CHECK(d.base.points.size() == before.points.size());
    CHECK(d.base.faces == before.faces);
  }
}

TEST_CASE("base splits are a no-op when off, and refuse a bad domain", "[base_split]") {
  test::check_base_pass_off_and_refusal([](const TriMesh& mesh, BaseDomain& d, bool enabled, size_t* splits) {
    BaseSplitOptions o;
    o.enabled = enabled;
    BaseSplitStats st;
    const Status s = split_base_edges(mesh, d, o, &st);
    if (splits) *splits = st.splits;
    return s;
  });
}

TEST_CASE("base splits in the remesher: same output on 1 and 2 threads", "[base_split]") {
  const TriMesh mesh = capped_sphere();
  BaseDomainOptions bo;
  bo.base_vertices = 24;
  NormalRemeshOptions o;
  o.levels = 3;
  o.base_split.enabled = true;
  o.base_split.max_ratio = 4;
  std::vector<Vec3> points[2];
  size_t base[2] = {0, 0};
  for (int t = 1; t <= 2; ++t) {
    o.threads = t;
    bo.threads = t;
    auto r = remesh_to_normal_mesh(mesh, bo, o);
    REQUIRE(r.is_ok());
    points[t - 1] = r->finest_points;
    base[t - 1] = r->mesh.base.points.size();
  }
  CHECK(points[0] == points[1]);
  CHECK(base[0] == base[1]);
  // The pass ran: more base vertices than the simplification left.
  BaseDomain d = base_of(mesh, 24);
  CHECK(base[0] > d.base.points.size());
}
