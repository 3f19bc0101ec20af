// Normal remesher (stages 5–7 of Guskov et al., "Normal Meshes", SIGGRAPH
// 2000) on synthetic base domains whose parameterization is known exactly:
// the input is a base mesh subdivided k times (every vertex remembers its base
// face and barycentrics), then moved onto a smooth surface.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <tuple>

#include "nmc/remesh.h"
#include "nmc/remesh/normal_remesh.h"
#include "nmc/remesh/self_intersections.h"
#include "shapes.h"

namespace {

using namespace nmc;

struct Synthetic {
  TriMesh input;
  BaseDomain domain;
};

// Subdivides every base face into an n×n triangular grid (n = 2^k), welding
// shared edge and corner points, and maps the points through `surface`.
Synthetic make_synthetic(const TriMesh& base, int k, const std::function<Vec3(const Vec3&)>& surface) {
  const int n = 1 << k;
  Synthetic s;
  std::map<std::tuple<uint32_t, uint32_t, int, int>, uint32_t> key_to_vertex;
  auto add = [&](std::tuple<uint32_t, uint32_t, int, int> key, uint32_t f, double b0, double b1, double b2) {
    auto it = key_to_vertex.find(key);
    if (it != key_to_vertex.end()) return it->second;
    const Face& F = base.faces[f];
    Vec3 x = base.points[F[0]] * b0 + base.points[F[1]] * b1 + base.points[F[2]] * b2;
    uint32_t id = static_cast<uint32_t>(s.input.points.size());
    s.input.points.push_back(surface(x));
    BaryPoint p;
    p.face = f;
    p.b[0] = b0;
    p.b[1] = b1;
    p.b[2] = b2;
    s.domain.input_param.push_back(p);
    key_to_vertex.emplace(key, id);
    return id;
  };
  // Base vertices first, at a corner of one of their faces.
  std::vector<int> done(base.points.size(), 0);
  for (uint32_t f = 0; f < base.faces.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      uint32_t v = base.faces[f][c];
      if (done[v]) continue;
      done[v] = 1;
      double b[3] = {0, 0, 0};
      b[c] = 1;
      add({v, v, -1, -1}, f, b[0], b[1], b[2]);
    }
  for (uint32_t f = 0; f < base.faces.size(); ++f) {
    const Face& F = base.faces[f];
    std::vector<std::vector<uint32_t>> id(n + 1, std::vector<uint32_t>(n + 1, 0));
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        double b1 = double(i) / n, b2 = double(j) / n, b0 = 1 - b1 - b2;
        std::tuple<uint32_t, uint32_t, int, int> key;
        auto on_edge = [&](uint32_t a, uint32_t c, int t) {  // point t/n from a to c
          return a < c ? std::make_tuple(a, c, t, 0) : std::make_tuple(c, a, n - t, 0);
        };
        if (i == 0 && j == 0) key = {F[0], F[0], -1, -1};
        else if (i == n) key = {F[1], F[1], -1, -1};
        else if (j == n) key = {F[2], F[2], -1, -1};
        else if (j == 0) key = on_edge(F[0], F[1], i);
        else if (i + j == n) key = on_edge(F[1], F[2], j);
        else if (i == 0) key = on_edge(F[0], F[2], j);
        else key = {UINT32_MAX, f, i, j};
        id[i][j] = add(key, f, b0, b1, b2);
      }
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j) {
        s.input.faces.push_back({id[i][j], id[i + 1][j], id[i][j + 1]});
        if (i + j + 1 < n) s.input.faces.push_back({id[i + 1][j], id[i + 1][j + 1], id[i][j + 1]});
      }
  }
  s.domain.base = base;
  s.domain.base_to_input.resize(base.points.size());
  s.domain.input_to_base.assign(s.input.points.size(), BaseDomain::kNotBase);
  for (uint32_t v = 0; v < base.points.size(); ++v) {
    uint32_t i = key_to_vertex.at({v, v, -1, -1});
    s.domain.base_to_input[v] = i;
    s.domain.input_to_base[i] = v;
    s.domain.base.points[v] = s.input.points[i];
  }
  return s;
}

// A bumpy sphere: radial bumps of relative height `amp`.
Vec3 bumpy(const Vec3& x, double amp) {
  Vec3 u = x / norm(x);
  double r = 1 + amp * std::sin(3 * u.x) * std::sin(2 * u.y + 0.5) * std::cos(3 * u.z);
  return u * r;
}

// The closest point on the torus (R = 1, r = 0.35) with a small ripple.
Vec3 on_torus(const Vec3& x) {
  double phi = std::atan2(x.y, x.x);
  Vec3 c(std::cos(phi), std::sin(phi), 0);
  Vec3 d = x - c;
  double theta = std::atan2(d.z, dot(d, c));
  double r = 0.35 * (1 + 0.05 * std::sin(3 * phi) * std::cos(2 * theta));
  return c + d / norm(d) * r;
}

// A sphere over an icosahedron whose input is warped tangentially (by `amp`)
// around one base vertex: the exact parameterization stretches there. Then
// z is scaled by `flat` (< 1: an oblate ellipsoid, two sheets joined at a rim).
Synthetic warped_ellipsoid(int k, double amp, double flat) {
  const TriMesh base = test::icosahedron();
  const Vec3 pole = base.points[0] / norm(base.points[0]);
  const Vec3 dir = cross(pole, Vec3(0.3, 0.5, 0.8));
  auto warp = [&](const Vec3& x) {
    Vec3 u = x / norm(x);
    Vec3 t = dir - u * dot(u, dir);
    Vec3 y = u + t * (amp * std::exp(-4 * squared_norm(u - pole)));
    y = y / norm(y);
    return Vec3(y.x, y.y, flat * y.z);
  };
  return make_synthetic(base, k, warp);
}

Synthetic warped_sphere(int k) { return warped_ellipsoid(k, 0.9, 1); }

uint64_t expected_vertices(const TriMesh& base, int L) {
  uint64_t E0 = base.faces.size() * 3 / 2;
  uint64_t p = 1;
  for (int i = 0; i < L; ++i) p *= 4;
  return base.points.size() + E0 * (p - 1) / 3;
}

// Largest |(p - s) × n| over normal vertices, relative to the bbox diagonal.
double normality_defect(const NormalRemeshResult& r) {
  auto h = build_hierarchy(r.mesh.base.faces, uint32_t(r.mesh.base.points.size()), r.mesh.levels);
  REQUIRE(h.is_ok());
  double worst = 0;
  for (int j = 0; j < r.mesh.levels; ++j) {
    const Level& lev = h->levels[j];
    std::vector<Vec3> pts(r.finest_points.begin(), r.finest_points.begin() + lev.vertex_count);
    for (uint32_t e = 0; e < lev.edge_count(); ++e) {
      uint32_t v = lev.vertex_count + e;
      if (r.non_normal[v]) continue;
      Vec3 s = butterfly_predict(lev, pts, e), n = edge_normal(lev, pts, e);
      worst = std::max(worst, norm(cross(r.finest_points[v] - s, n)));
    }
  }
  return worst;
}

struct Measured {
  double non_normal_fraction, rms_rel, hausdorff_rel;
};

Measured check_result(const Synthetic& s, const NormalRemeshResult& r, int L) {
  TriMesh out = r.finest_mesh();
  CHECK(out.points.size() == expected_vertices(s.domain.base, L));
  CHECK(out.faces.size() == s.domain.base.faces.size() << (2 * L));
  SurfaceTopology ti, to;
  REQUIRE(validate_closed_manifold(s.input, &ti).is_ok());
  CHECK(validate_closed_manifold(out, &to).is_ok());
  CHECK(to.genus == ti.genus);
  CHECK(to.components == ti.components);
  double diag = bounding_box(s.input.points).diagonal();
  CHECK(normality_defect(r) < 1e-12 * diag);
  MetroOptions mo;
  mo.min_samples = 20000;
  MetroResult m = metro(s.input, out, mo);
  size_t new_vertices = out.points.size() - s.domain.base.points.size();
  return {double(r.non_normal_count) / double(new_vertices), m.rms / diag, m.hausdorff / diag};
}

// For the finest-level options compared on one shape: the changed run's error
// is at most 2 % above the old run's, and the result does not depend on the
// thread count.
void check_rms_kept_and_thread_independent(const Synthetic& s, const NormalRemeshResult& before,
                                           const NormalRemeshResult& after, NormalRemeshOptions opt) {
  const Measured mb = check_result(s, before, opt.levels), ma = check_result(s, after, opt.levels);
  WARN("rms " << mb.rms_rel << " -> " << ma.rms_rel);
  CHECK(ma.rms_rel <= mb.rms_rel * 1.02);
  opt.threads = 1;
  auto one = remesh_normal(s.input, s.domain, opt);
  REQUIRE(one.is_ok());
  CHECK(one->finest_points == after.finest_points);
}

}  // namespace

TEST_CASE("normal remesh of a bumpy sphere over an icosahedron", "[normal_remesh]") {
  Synthetic s = make_synthetic(test::icosahedron(), 4, [](const Vec3& x) { return bumpy(x, 0.15); });
  NormalRemeshOptions opt;
  opt.levels = 4;
  auto r = remesh_normal(s.input, s.domain, opt);
  REQUIRE(r.is_ok());
  Measured m = check_result(s, *r, 4);
  WARN("non-normal " << m.non_normal_fraction << " rms " << m.rms_rel << " hausdorff " << m.hausdorff_rel
                     << " flipped " << r->flipped_faces);
  CHECK(m.non_normal_fraction < 0.10);
  CHECK(m.rms_rel < 2e-3);
  CHECK(r->flipped_faces == 0);
  // Every normal vertex's detail is a pure normal offset; non-normal ones are 3-vectors.
  size_t tangential = 0;
  for (const auto& lev : r->mesh.details)
    for (const Vec3& d : lev) tangential += (d.y != 0 || d.z != 0);
  CHECK(tangential == r->non_normal_count);
}

TEST_CASE("normal remesh of a torus keeps genus 1", "[normal_remesh]") {
  Synthetic s = make_synthetic(test::torus(8, 5), 3, on_torus);
  NormalRemeshOptions opt;
  opt.levels = 3;
  auto r = remesh_normal(s.input, s.domain, opt);
  REQUIRE(r.is_ok());
  Measured m = check_result(s, *r, 3);
  WARN("non-normal " << m.non_normal_fraction << " rms " << m.rms_rel << " flipped " << r->flipped_faces);
  CHECK(m.non_normal_fraction < 0.10);
  CHECK(m.rms_rel < 2e-3);
  CHECK(r->flipped_faces == 0);
}

TEST_CASE("aperture 0 gives a pure parameterization remesh", "[normal_remesh]") {
  Synthetic s = make_synthetic(test::icosahedron(), 3, [](const Vec3& x) { return bumpy(x, 0.1); });
  NormalRemeshOptions opt;
  opt.levels = 2;
  opt.kappa = {0.0};
  auto r = remesh_normal(s.input, s.domain, opt);
  REQUIRE(r.is_ok());
  CHECK(r->non_normal_count == r->finest_points.size() - s.domain.base.points.size());
  // Exact base quantization off: base vertices are input vertices.
  opt.base_bits = 0;
  opt.kappa = {1.0};
  auto r2 = remesh_normal(s.input, s.domain, opt);
  REQUIRE(r2.is_ok());
  // (Stage 3 may move a base vertex, but only onto another input vertex.)
  std::set<std::tuple<double, double, double>> input_points;
  for (const Vec3& p : s.input.points) input_points.insert({p.x, p.y, p.z});
  for (size_t v = 0; v < s.domain.base.points.size(); ++v) {
    const Vec3& p = r2->finest_points[v];
    CHECK(input_points.count({p.x, p.y, p.z}) == 1);
  }
  CHECK(r2->non_normal_count < r->non_normal_count);
}

TEST_CASE("naive piercing is worse than piercing within the patches", "[normal_remesh]") {
  // A torus over a coarse MAPS base domain: lines from the coarse levels reach
  // the far side of the tube, where the nearest hit is the wrong one ([NM]
  // Figure 9); within the two patches they cannot.
  TriMesh input = test::torus(60, 24);
  NormalRemeshOptions opt;
  opt.levels = 3;
  BaseDomainOptions bo;
  bo.base_vertices = 12;  // coarse: a level-0 line spans the tube
  bo.refuse_flips = false;  // let the simplification reach it
  auto good = remesh_to_normal_mesh(input, bo, opt);
  opt.naive = true;
  auto naive = remesh_to_normal_mesh(input, bo, opt);
  REQUIRE(good.is_ok());
  REQUIRE(naive.is_ok());
  MetroOptions mo;
  mo.min_samples = 20000;
  double e_good = metro(input, good->finest_mesh(), mo).rms;
  double e_naive = metro(input, naive->finest_mesh(), mo).rms;
  WARN("rms good " << e_good << " naive " << e_naive << " flips good " << good->flipped_faces << " naive "
                   << naive->flipped_faces);
  CHECK(e_naive > e_good);
  CHECK(naive->flipped_faces > good->flipped_faces);
}

TEST_CASE("Floater weights reproduce a planar point and are positive", "[normal_remesh]") {
  // Documented by the public behaviour: a flat patch is reproduced (linear precision).
  Synthetic s = make_synthetic(test::icosahedron(), 2, [](const Vec3& x) { return x; });
  NormalRemeshOptions opt;
  opt.levels = 2;
  opt.base_bits = 0;
  opt.kappa = {0.0};
  opt.net.reposition = opt.net.smooth_curves = false;  // keep the icosahedron's own faces as patches
  auto r = remesh_normal(s.input, s.domain, opt);
  REQUIRE(r.is_ok());
  // On a flat-faced icosahedron parameterized linearly, the parametric
  // midpoints are the geometric ones: the remesh lies on the input.
  SurfaceDistance d(s.input);
  double worst = 0;
  for (const Vec3& p : r->finest_points) worst = std::max(worst, d.distance(p));
  CHECK(worst < 1e-9);
}

TEST_CASE("the remesh does not depend on the thread count", "[normal_remesh]") {
  Synthetic s = make_synthetic(test::icosahedron(), 3, [](const Vec3& x) { return bumpy(x, 0.15); });
  NormalRemeshOptions opt;
  opt.levels = 4;  // 1920 level-3 edges: several OpenMP chunks
  opt.threads = 1;
  auto one = remesh_normal(s.input, s.domain, opt);
  REQUIRE(one.is_ok());
  for (int threads : {2, 3}) {
    opt.threads = threads;
    auto many = remesh_normal(s.input, s.domain, opt);
    REQUIRE(many.is_ok());
    CHECK(many->finest_points == one->finest_points);
    CHECK(many->non_normal == one->non_normal);
    for (int j = 0; j < opt.levels; ++j) CHECK(many->mesh.details[j] == one->mesh.details[j]);
  }
}

TEST_CASE("stage 3 moves a badly placed base vertex towards the centre of its patches", "[normal_remesh]") {
  // The parameterization of a sphere over an icosahedron is exact except that
  // the input is warped tangentially towards one base vertex: its patches are
  // crowded on one side, the disk map's centre lies elsewhere. Repositioning
  // moves the base vertex, and curve smoothing keeps the remesh valid.
  const TriMesh base = test::icosahedron();
  const Vec3 pole = base.points[0] / norm(base.points[0]);
  const Vec3 dir = cross(pole, Vec3(0.3, 0.5, 0.8));
  auto warp = [&](const Vec3& x) {
    Vec3 u = x / norm(x);
    Vec3 t = dir - u * dot(u, dir);  // tangential push, strongest near the pole
    double w = 0.35 * std::exp(-4 * squared_norm(u - pole));
    Vec3 y = u + t * w;
    return y / norm(y);
  };
  Synthetic s = make_synthetic(base, 4, warp);
  NormalRemeshOptions opt;
  opt.levels = 3;
  opt.base_bits = 0;
  opt.net.smooth_curves = false;
  opt.net.reposition = false;
  auto fixed = remesh_normal(s.input, s.domain, opt);
  opt.net.reposition = true;
  auto moved = remesh_normal(s.input, s.domain, opt);
  opt.net.smooth_curves = true;
  auto both = remesh_normal(s.input, s.domain, opt);
  REQUIRE(fixed.is_ok());
  REQUIRE(moved.is_ok());
  REQUIRE(both.is_ok());
  CHECK(moved->net_moved_vertices >= 1);
  size_t moved_points = 0;
  for (size_t v = 0; v < s.domain.base.points.size(); ++v)
    moved_points += !(moved->finest_points[v] == fixed->finest_points[v]);
  CHECK(moved_points == moved->net_moved_vertices);
  Measured m = check_result(s, *both, 3);
  WARN("non-normal fixed " << fixed->non_normal_count << " moved " << moved->non_normal_count << " both "
                           << both->non_normal_count << "; rms " << m.rms_rel << " flipped " << both->flipped_faces);
  CHECK(both->flipped_faces == 0);
  CHECK(m.rms_rel < 2e-3);
}

namespace {

// Distance from p to triangle (a, b, c) (Ericson, Real-Time Collision Detection §5.1.5).
double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return norm(ap);
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return norm(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return norm(p - (a + ab * (d1 / (d1 - d3))));
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return norm(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return norm(p - (a + ac * (d2 / (d2 - d6))));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return norm(p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))));
  const double den = 1 / (va + vb + vc);
  return norm(p - (a + ab * (vb * den) + ac * (vc * den)));
}

double distance_to_mesh(const Vec3& p, const TriMesh& m) {
  double best = INFINITY;
  for (const Face& f : m.faces)
    best = std::min(best, point_triangle_distance(p, m.points[f[0]], m.points[f[1]], m.points[f[2]]));
  return best;
}

}  // namespace

TEST_CASE("over a folded parameterization every remesh vertex stays on the input", "[normal_remesh]") {
  // Fold the exact parameterization: the input vertices inside one base face
  // get their parameters mirrored across the face's median, so pieces along
  // its sides are inverted. Non-normal vertices (and the flip repair's
  // choices) must still be points of the input surface (base positions exact).
  // Without stages 3–5 the folds reach piercing; with them (and
  // resolve_folded) the same must hold.
  Synthetic s = make_synthetic(test::icosahedron(), 3, [](const Vec3& x) { return bumpy(x, 0.1); });
  size_t folded = 0;
  for (BaryPoint& p : s.domain.input_param) {
    if (p.face != 3 || std::min({p.b[0], p.b[1], p.b[2]}) <= 0) continue;
    std::swap(p.b[1], p.b[2]);
    ++folded;
  }
  REQUIRE(folded >= 3);
  for (bool resolve : {false, true}) {
    NormalRemeshOptions opt;
    opt.levels = 3;
    opt.base_bits = 0;
    opt.finest_fit.enabled = false;  // the fit moves finest vertices off the input on purpose
    opt.net.resolve_folded = resolve;
    opt.net.reposition = opt.net.smooth_curves = opt.floater = resolve;
    auto r = remesh_normal(s.input, s.domain, opt);
    REQUIRE(r.is_ok());
    TriMesh out = r->finest_mesh();
    SurfaceTopology to;
    CHECK(validate_closed_manifold(out, &to).is_ok());
    CHECK(to.genus == 0);
    const double diag = bounding_box(s.input.points).diagonal();
    double worst = 0;
    for (const Vec3& p : out.points) worst = std::max(worst, distance_to_mesh(p, s.input));
    WARN("resolve_folded " << resolve << ": non-normal " << r->non_normal_count << " flipped " << r->flipped_faces
                           << " worst vertex distance " << worst / diag);
    CHECK(worst < 1e-9 * diag);
    if (!resolve) CHECK(r->non_normal_count > 0);  // the folds reached piercing
  }
}

TEST_CASE("closest_midpoint keeps fallback vertices near their edges over a stretched parameterization",
          "[normal_remesh]") {
  // A sphere over an icosahedron whose input is warped tangentially around
  // one base vertex (as in the stage-3 test, stronger), stages 3-5 off and
  // κ = 0 so every vertex is a fallback: the parametric midpoint of an edge
  // there names a surface point off the edge's middle. With closest_midpoint
  // the fallback takes the point of the edge's region nearest the 3D midpoint
  // instead, so the non-normal vertices stand nearer their edges' middles on
  // average; every vertex stays on the input, the remesh stays closed and it
  // does not depend on the thread count.
  Synthetic s = warped_sphere(4);
  NormalRemeshOptions opt;
  opt.levels = 3;
  opt.base_bits = 0;
  opt.finest_fit.enabled = false;  // the fit moves finest vertices off the input on purpose
  opt.net.reposition = opt.net.smooth_curves = opt.floater = false;
  opt.kappa = {0.0};
  // Σ |x - (a + c)/2| / |a - c| over the non-normal vertices x made on edges {a, c}.
  auto total_offset = [&](const NormalRemeshResult& r) {
    auto h = build_hierarchy(r.mesh.base.faces, static_cast<uint32_t>(r.mesh.base.points.size()), opt.levels);
    REQUIRE(h.is_ok());
    double sum = 0;
    for (int j = 0; j < opt.levels; ++j) {
      const Level& lev = h->levels[j];
      for (uint32_t e = 0; e < lev.edge_count(); ++e) {
        const uint32_t v = lev.vertex_count + e;
        if (!r.non_normal[v]) continue;
        const Vec3 a = r.finest_points[lev.edges[e].a], c = r.finest_points[lev.edges[e].c];
        sum += norm(r.finest_points[v] - (a + c) * 0.5) / norm(a - c);
      }
    }
    return sum;
  };
  opt.closest_midpoint = false;
  auto off = remesh_normal(s.input, s.domain, opt);
  REQUIRE(off.is_ok());
  opt.closest_midpoint = true;
  opt.threads = 1;
  auto on = remesh_normal(s.input, s.domain, opt);
  REQUIRE(on.is_ok());
  const double w_off = total_offset(*off) / double(off->non_normal_count);
  const double w_on = total_offset(*on) / double(on->non_normal_count);
  WARN("mean non-normal offset / edge: parametric midpoint " << w_off << " (" << off->non_normal_count
                                                             << " vertices), closest_midpoint " << w_on << " ("
                                                             << on->non_normal_count << "); flipped "
                                                             << off->flipped_faces << " -> " << on->flipped_faces);
  CHECK(on->non_normal_count == off->non_normal_count);  // all of them (κ = 0)
  CHECK(w_on < w_off);
  CHECK(on->flipped_faces <= off->flipped_faces);
  const double diag = bounding_box(s.input.points).diagonal();
  double far = 0;
  for (const Vec3& p : on->finest_points) far = std::max(far, distance_to_mesh(p, s.input));
  CHECK(far < 1e-9 * diag);
  SurfaceTopology to;
  CHECK(validate_closed_manifold(on->finest_mesh(), &to).is_ok());
  opt.threads = 2;
  auto two = remesh_normal(s.input, s.domain, opt);
  REQUIRE(two.is_ok());
  CHECK(two->finest_points == on->finest_points);
  CHECK(two->non_normal == on->non_normal);
}

TEST_CASE("adaptive refinement stops where the surface is within the tolerance", "[normal_remesh]") {
  // Bumps on one half of the sphere only: the smooth half is within the
  // tolerance after a level or two, the bumpy half is not.
  Synthetic s = make_synthetic(test::icosahedron(), 4, [](const Vec3& x) {
    return x.z > 0 ? bumpy(x, 0.15) : x / norm(x);
  });
  NormalRemeshOptions opt;
  opt.levels = 4;
  auto uniform = remesh_normal(s.input, s.domain, opt);
  REQUIRE(uniform.is_ok());
  CHECK(uniform->stopped_vertices == 0);
  const double tol = 1e-3;
  opt.adaptive_tolerance = tol;
  auto adaptive = remesh_normal(s.input, s.domain, opt);
  REQUIRE(adaptive.is_ok());
  const Measured mu = check_result(s, *uniform, 4), ma = check_result(s, *adaptive, 4);
  const size_t new_vertices = adaptive->finest_points.size() - s.domain.base.points.size();
  WARN("stopped " << adaptive->stopped_vertices << " of " << new_vertices << "; rms " << mu.rms_rel << " -> "
                  << ma.rms_rel << ", hausdorff " << mu.hausdorff_rel << " -> " << ma.hausdorff_rel);
  CHECK(adaptive->stopped_vertices > new_vertices / 10);  // it stops somewhere ...
  CHECK(adaptive->stopped_vertices < new_vertices / 2);   // ... but not on the bumpy half
  // A stopped vertex is its Butterfly point: a zero detail.
  size_t zero = 0;
  for (const auto& lev : adaptive->mesh.details)
    for (const Vec3& d : lev) zero += (d == Vec3());
  CHECK(zero >= adaptive->stopped_vertices);
  // Stopping costs at most about the tolerance.
  CHECK(ma.rms_rel <= mu.rms_rel + tol);
  CHECK(ma.hausdorff_rel <= mu.hausdorff_rel + 4 * tol);
  CHECK(adaptive->flipped_faces == 0);
  // Deterministic on any thread count.
  opt.threads = 1;
  auto one = remesh_normal(s.input, s.domain, opt);
  REQUIRE(one.is_ok());
  CHECK(one->finest_points == adaptive->finest_points);
}

// 4 levels straight over the base domain's own parameterization: stages 3-5
// off, base positions exact. Over a warped sphere that parameterization is
// stretched, so the finest level has misses and faces facing against the input.
static NormalRemeshOptions over_raw_domain_options() {
  NormalRemeshOptions opt;
  opt.levels = 4;
  opt.base_bits = 0;
  opt.net.reposition = opt.net.smooth_curves = opt.floater = false;
  opt.finest_untangle.sweeps = 0;  // the finest-level options below are compared without it
  opt.finest_fit.enabled = false;  // and without the fit, which moves finest vertices off the input
  return opt;
}

namespace {

// The warped sphere (warped_sphere(5)) remeshed with `old` and with `opt`,
// which differ from over_raw_domain_options() in a finest-level option.
struct WarpedBeforeAfter {
  Synthetic s = warped_sphere(5);
  NormalRemeshResult before, after;
};

WarpedBeforeAfter remesh_warped_before_after(const NormalRemeshOptions& old, const NormalRemeshOptions& opt) {
  WarpedBeforeAfter w;
  auto before = remesh_normal(w.s.input, w.s.domain, old);
  auto after = remesh_normal(w.s.input, w.s.domain, opt);
  REQUIRE(before.is_ok());
  REQUIRE(after.is_ok());
  w.before = std::move(*before);
  w.after = std::move(*after);
  // Only the finest level differs; the flipped faces do not grow.
  for (int j = 0; j + 1 < opt.levels; ++j) CHECK(w.after.non_normal_per_level[j] == w.before.non_normal_per_level[j]);
  CHECK(w.after.flipped_faces <= w.before.flipped_faces);
  return w;
}

}  // namespace

TEST_CASE("on the finest level a miss is pierced naively and the plane fold check is off", "[normal_remesh]") {
  // Over a stretched parameterization (stages 3-5 off) the level faces are
  // thin on the surface, so many lines miss both patches by a little. On the
  // finest level, whose parameters nothing reads, such a vertex takes the
  // line's hit nearest its Butterfly point ([NM] §3: naive piercing on the
  // very fine levels), and a child folding in the plane no longer reverts a
  // vertex. Coarser levels are untouched; the finest has fewer non-normal
  // vertices, every vertex stays on the input, the error and the flips do not
  // grow, and the result does not depend on the thread count.
  NormalRemeshOptions opt = over_raw_domain_options();
  NormalRemeshOptions old = opt;
  old.naive_finest_levels = 0;
  old.finest_fold_check = true;
  const WarpedBeforeAfter w = remesh_warped_before_after(old, opt);
  const Synthetic& s = w.s;
  const auto& nb = w.before.non_normal_per_level;
  const auto& na = w.after.non_normal_per_level;
  WARN("non-normal on the finest level " << nb.back() << " -> " << na.back() << "; naive hits "
                                          << w.after.naive_hits << "; flipped " << w.before.flipped_faces << " -> "
                                          << w.after.flipped_faces);
  CHECK(w.after.naive_hits > 0);
  CHECK(na.back() < nb.back());
  const double diag = bounding_box(s.input.points).diagonal();
  double far = 0;
  for (const Vec3& p : w.after.finest_points) far = std::max(far, distance_to_mesh(p, s.input));
  CHECK(far < 1e-9 * diag);
  check_rms_kept_and_thread_independent(s, w.before, w.after, opt);
}

TEST_CASE("finest_revert_must_help keeps normal vertices whose revert would add flipped faces", "[normal_remesh]") {
  // Over a stretched parameterization (stages 3-5 off) stage 7 reverts many
  // finest-level normal vertices beside faces facing against the input. With
  // finest_revert_must_help a revert that would leave more such faces around
  // the vertex is not made: coarser levels are untouched, fewer vertices are
  // reverted on the finest level, the flipped faces do not grow, the error
  // does not grow, and the result does not depend on the thread count.
  NormalRemeshOptions opt = over_raw_domain_options();
  NormalRemeshOptions old = opt;
  opt.finest_revert_must_help = true;
  const WarpedBeforeAfter w = remesh_warped_before_after(old, opt);
  const Synthetic& s = w.s;
  const auto& nb = w.before.non_normal_per_level;
  const auto& na = w.after.non_normal_per_level;
  WARN("finest: reverted " << w.before.rejected_fold_per_level.back() << " -> "
                           << w.after.rejected_fold_per_level.back() << ", non-normal " << nb.back() << " -> "
                           << na.back() << "; flipped " << w.before.flipped_faces << " -> " << w.after.flipped_faces);
  CHECK(w.after.rejected_fold_per_level.back() < w.before.rejected_fold_per_level.back());
  CHECK(na.back() < nb.back());
  check_rms_kept_and_thread_independent(s, w.before, w.after, opt);
}

TEST_CASE("finest_line_tolerance makes finest fallback vertices normal on their lines near the input",
          "[normal_remesh]") {
  // Over a stretched parameterization (stages 3-5 off) many finest-level
  // lines miss both patches or their hits are reverted, leaving non-normal
  // vertices. With finest_line_tolerance such a vertex takes the point of its
  // normal line nearest the input where that lies within the tolerance of the
  // edge: it becomes normal (no tangential detail), stays that close to the
  // input, adds no face facing against the input nor any intersecting face
  // pair; coarser levels are untouched, the error does not grow, and the
  // result does not depend on the thread count.
  NormalRemeshOptions opt = over_raw_domain_options();
  NormalRemeshOptions old = opt;
  old.finest_line_tolerance = 0;
  opt.finest_line_tolerance = 0.05;
  const WarpedBeforeAfter w = remesh_warped_before_after(old, opt);
  const Synthetic& s = w.s;
  const auto& nb = w.before.non_normal_per_level;
  const auto& na = w.after.non_normal_per_level;
  WARN("finest non-normal " << nb.back() << " -> " << na.back() << "; line fallbacks " << w.after.line_fallbacks
                            << "; flipped " << w.before.flipped_faces << " -> " << w.after.flipped_faces);
  CHECK(w.before.line_fallbacks == 0);
  CHECK(w.after.line_fallbacks > 0);
  CHECK(na.back() + w.after.line_fallbacks == nb.back());
  CHECK(self_intersecting_face_pairs(w.after.finest_mesh()).size() <=
        self_intersecting_face_pairs(w.before.finest_mesh()).size());
  // The vertices made normal: no tangential detail, within the tolerance of the input.
  auto h = build_hierarchy(w.after.mesh.base.faces, uint32_t(w.after.mesh.base.points.size()), opt.levels);
  REQUIRE(h.is_ok());
  const Level& lev = h->levels[opt.levels - 1];
  size_t made_normal = 0;
  for (uint32_t e = 0; e < lev.edge_count(); ++e) {
    const uint32_t v = lev.vertex_count + e;
    if (!w.before.non_normal[v] || w.after.non_normal[v]) continue;
    ++made_normal;
    const Vec3& d = w.after.mesh.details[opt.levels - 1][e];
    CHECK(d.y == 0);
    CHECK(d.z == 0);
    const double len = norm(w.after.finest_points[lev.edges[e].a] - w.after.finest_points[lev.edges[e].c]);
    CHECK(distance_to_mesh(w.after.finest_points[v], s.input) <= 0.05 * len * (1 + 1e-9));
  }
  CHECK(made_normal == w.after.line_fallbacks);
  check_rms_kept_and_thread_independent(s, w.before, w.after, opt);
}


TEST_CASE("finest_line_max_shift keeps line fallbacks near their fallback points on a thin slab",
          "[normal_remesh]") {
  // A flattened, strongly warped sphere (an oblate ellipsoid of thickness 0.6
  // over a stretched parameterization, stages 3-5 off, 5 levels): its top and
  // bottom sheets meet at a sharp rim. Without the bound
  // (finest_line_max_shift = 0) the alternating projections of a finest vertex
  // by the rim end more than |a - c| from its fallback point, round the rim
  // from it. With the default bound (1) every vertex the line fallback makes
  // normal stays within |a - c| of its fallback point; some are still made
  // normal, coarser levels are untouched, the error does not grow and the
  // result does not depend on the thread count.
  const Synthetic s = warped_ellipsoid(5, 1.5, 0.3);
  NormalRemeshOptions off = over_raw_domain_options();
  off.levels = 5;
  off.finest_line_tolerance = 0;
  NormalRemeshOptions bounded = off, unbounded = off;
  bounded.finest_line_tolerance = unbounded.finest_line_tolerance = 0.05;
  unbounded.finest_line_max_shift = 0;
  REQUIRE(bounded.finest_line_max_shift == 1);  // the default
  auto r_off = remesh_normal(s.input, s.domain, off);
  auto r_b = remesh_normal(s.input, s.domain, bounded);
  auto r_u = remesh_normal(s.input, s.domain, unbounded);
  REQUIRE(r_off.is_ok());
  REQUIRE(r_b.is_ok());
  REQUIRE(r_u.is_ok());
  auto h = build_hierarchy(r_off->mesh.base.faces, uint32_t(r_off->mesh.base.points.size()), off.levels);
  REQUIRE(h.is_ok());
  const Level& lev = h->levels[off.levels - 1];
  // Vertices made normal by the fallback, and those of them farther than
  // |a - c| from their fallback point (the off run's position).
  struct Moves {
    size_t made_normal = 0, far = 0;
  };
  auto moves = [&](const NormalRemeshResult& r) {
    Moves m;
    for (uint32_t e = 0; e < lev.edge_count(); ++e) {
      const uint32_t v = lev.vertex_count + e;
      if (!r_off->non_normal[v] || r.non_normal[v]) continue;
      ++m.made_normal;
      const Vec3 p = r.finest_points[v], fallback = r_off->finest_points[v];
      const double len = norm(r.finest_points[lev.edges[e].a] - r.finest_points[lev.edges[e].c]);
      m.far += norm(p - fallback) > len;
    }
    return m;
  };
  const Moves mu = moves(*r_u), mb = moves(*r_b);
  WARN("made normal (farther than |a - c| from the fallback): unbounded " << mu.made_normal << " (" << mu.far
                                                                          << "), bounded " << mb.made_normal << " ("
                                                                          << mb.far << ")");
  CHECK(mu.far > 0);  // the shape needs the bound
  CHECK(mb.made_normal > 0);
  CHECK(mb.made_normal == r_b->line_fallbacks);
  CHECK(mb.far == 0);
  for (int j = 0; j + 1 < off.levels; ++j) CHECK(r_b->non_normal_per_level[j] == r_off->non_normal_per_level[j]);
  CHECK(r_b->flipped_faces <= r_off->flipped_faces);
  check_rms_kept_and_thread_independent(s, *r_off, *r_b, bounded);
}

TEST_CASE("finest_untangle moves finest vertices off faces facing against the input", "[normal_remesh]") {
  // Over a stretched parameterization (stages 3-5 off) the finest level has
  // faces facing against the input after stage 7. The untangling pass moves
  // the finest vertices beside them to other points of the input: coarser
  // levels are untouched, the flipped faces drop, no intersecting face pair
  // is added, every finest vertex stays on the input, the output stays a
  // closed manifold of the input's genus (check_result), the error does not
  // grow, and the result does not depend on the thread count.
  NormalRemeshOptions opt = over_raw_domain_options();
  NormalRemeshOptions old = opt;
  opt.finest_untangle = FinestUntangleOptions();  // the defaults, without the bounds, on the finest level only
  opt.finest_untangle.max_shift = opt.finest_untangle.max_deviation = 0;
  opt.finest_untangle.coarse_levels = 0;
  opt.finest_untangle.normal_bound = 0;  // points of the input only (the normal-line moves: test_finest_untangle)
  const WarpedBeforeAfter w = remesh_warped_before_after(old, opt);
  const Synthetic& s = w.s;
  const size_t pairs_before = self_intersecting_face_pairs(w.before.finest_mesh()).size();
  const size_t pairs_after = self_intersecting_face_pairs(w.after.finest_mesh()).size();
  WARN("flipped " << w.before.flipped_faces << " -> " << w.after.flipped_faces << "; pairs " << pairs_before
                  << " -> " << pairs_after << "; moved " << w.after.untangle_moved << "; flipped with a flipped parent "
                  << w.after.untangle_parent_flipped << " of " << w.after.untangle_flipped_before);
  CHECK(w.before.flipped_faces > 0);
  CHECK(w.after.untangle_flipped_before > 0);
  CHECK(w.after.flipped_faces < w.before.flipped_faces);
  CHECK(w.after.untangle_moved > 0);
  CHECK(pairs_after <= pairs_before);
  const double diag = bounding_box(s.input.points).diagonal();
  double far = 0;
  size_t differ = 0;
  for (size_t v = 0; v < w.after.finest_points.size(); ++v) {
    if (w.after.finest_points[v] == w.before.finest_points[v]) continue;
    ++differ;
    CHECK(w.after.non_normal[v] == 1);
    far = std::max(far, distance_to_mesh(w.after.finest_points[v], s.input));
  }
  CHECK(differ == w.after.untangle_moved);
  CHECK(far < 1e-9 * diag);
  check_rms_kept_and_thread_independent(s, w.before, w.after, opt);
}

TEST_CASE("finest_untangle on the coarser levels removes flips a finest-only pass leaves", "[normal_remesh]") {
  // Over a stretched parameterization (stages 3-5 off) some finest faces face
  // against the input because their level-3 parent does: no finest-level move
  // reaches those. With coarse_levels the same pass runs after each coarser
  // level's stage 7, before the next level is pierced, so the finer
  // predictions follow the moved vertices. The flipped faces drop below the
  // finest-only pass's, no intersecting face pair is added, the output stays a
  // closed manifold of the input's genus (check_result), every vertex a pass
  // moved off its normal line stays on the input, the error does not grow,
  // and the result does not depend on the thread count.
  NormalRemeshOptions old = over_raw_domain_options();
  old.finest_untangle = FinestUntangleOptions();
  old.finest_untangle.coarse_levels = 0;
  NormalRemeshOptions opt = old;
  opt.finest_untangle.coarse_levels = 3;
  Synthetic s = warped_sphere(5);
  auto before = remesh_normal(s.input, s.domain, old);
  auto after = remesh_normal(s.input, s.domain, opt);
  REQUIRE(before.is_ok());
  REQUIRE(after.is_ok());
  const size_t pairs_before = self_intersecting_face_pairs(before->finest_mesh()).size();
  const size_t pairs_after = self_intersecting_face_pairs(after->finest_mesh()).size();
  WARN("flipped " << before->flipped_faces << " -> " << after->flipped_faces << "; pairs " << pairs_before << " -> "
                  << pairs_after << "; coarse moved " << after->untangle_coarse_moved << ", coarse flipped "
                  << after->untangle_coarse_flipped_before << " -> " << after->untangle_coarse_flipped_after
                  << "; finest flipped with a flipped parent " << before->untangle_parent_flipped << " -> "
                  << after->untangle_parent_flipped);
  CHECK(before->untangle_parent_flipped > 0);  // the finest-only pass cannot reach them
  CHECK(after->untangle_coarse_moved > 0);
  CHECK(after->untangle_coarse_flipped_after < after->untangle_coarse_flipped_before);
  CHECK(after->flipped_faces < before->flipped_faces);
  CHECK(pairs_after <= pairs_before);
  const double diag = bounding_box(s.input.points).diagonal();
  double far = 0;
  for (size_t v = 0; v < after->finest_points.size(); ++v)
    if (after->non_normal[v]) far = std::max(far, distance_to_mesh(after->finest_points[v], s.input));
  CHECK(far < 1e-6 * diag);
  check_rms_kept_and_thread_independent(s, *before, *after, opt);
}
