// The distance meter (Metro, Cignoni et al. 1998) against analytic answers.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "nmc/remesh/metro.h"
#include "shapes.h"

using namespace nmc;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same_bits(const OneWayDistance& a, const OneWayDistance& b) {
  return same_bits(a.mean, b.mean) && same_bits(a.rms, b.rms) && same_bits(a.max, b.max) && a.samples == b.samples;
}

TriMesh scaled(TriMesh m, double s) {
  for (Vec3& p : m.points) p = p * s;
  return m;
}

// Fewer samples than the default keep the suite quick; still ~10 per face.
MetroOptions quick() {
  MetroOptions o;
  o.min_samples = 50000;
  return o;
}

}  // namespace

TEST_CASE("closest points on a single triangle, an edge and a vertex region") {
  TriMesh t;
  t.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  t.faces = {{0, 1, 2}};
  const SurfaceDistance d(t);
  CHECK(d.distance({0.25, 0.25, 2}) == Approx(2));                          // above the interior
  CHECK(d.distance({0.5, -1, 0}) == Approx(1));                             // beyond edge 01
  CHECK(d.distance({-3, -4, 0}) == Approx(5));                              // beyond vertex 0
  CHECK(d.distance({1, 1, 0}) == Approx(std::sqrt(0.5)));                   // beyond the hypotenuse
  const Vec3 c = d.closest_point({2, 0, 1});
  CHECK(norm(c - Vec3{1, 0, 0}) < 1e-15);
}

TEST_CASE("an exactly collinear triangle is measured as its longest edge") {
  TriMesh t;
  t.points = {{0, 0, 0}, {3, 0, 0}, {1, 0, 0}};  // degenerate: vertex 2 between 0 and 1
  t.faces = {{0, 1, 2}};
  const SurfaceDistance d(t);
  CHECK(d.distance({2.5, 1, 0}) == Approx(1));
  CHECK(d.distance({-1, 0, 0}) == Approx(1));
  CHECK(d.distance({4, 0, 0}) == Approx(1));
}

TEST_CASE("samples: counts, vertices and area-proportional allocation") {
  // Two triangles, one with three times the area of the other.
  TriMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 5}, {3, 0, 5}, {0, 1, 5}};
  m.faces = {{0, 1, 2}, {3, 4, 5}};
  MetroOptions o;
  o.min_samples = 1000;
  o.include_vertices = false;
  const std::vector<Vec3> s = sample_surface(m, o);
  REQUIRE(s.size() == 1000);
  size_t low = 0;
  for (const Vec3& p : s) {
    CHECK((p.z == 0 || std::abs(p.z - 5) < 1e-12));
    CHECK(p.x >= 0);
    CHECK(p.y >= 0);
    if (p.z < 1) {
      ++low;
      CHECK(p.x + p.y <= 1 + 1e-12);
    } else {
      CHECK(p.x / 3 + p.y <= 1 + 1e-12);
    }
  }
  CHECK((low == 250));  // systematic sampling: exactly the expected share here

  o.include_vertices = true;
  o.samples_per_face = 1000;  // 2000 > min_samples
  CHECK(sample_surface(m, o).size() == 2000 + 6);

  // Uniform inside a triangle: the mean of the samples is the centroid.
  MetroOptions u;
  u.include_vertices = false;
  u.min_samples = 100000;
  Vec3 mean;
  const std::vector<Vec3> ss = sample_surface(m, u);
  for (const Vec3& p : ss)
    if (p.z == 0) mean += p;
  mean = mean / (ss.size() / 4.0);
  CHECK(norm(mean - Vec3{1.0 / 3, 1.0 / 3, 0}) < 0.01);
}

TEST_CASE("a mesh against itself is at distance zero") {
  const TriMesh m = test::bumpy_sphere(4);
  const MetroResult r = metro(m, m, quick());
  CHECK(r.diagonal_a > 0);
  CHECK(r.hausdorff < 1e-12 * r.diagonal_a);
  CHECK(r.rms < 1e-12 * r.diagonal_a);
  CHECK(r.a_to_b.samples >= 50000);
  CHECK(r.psnr > 240);
}

TEST_CASE("a sphere against a concentric sphere of radius 1.01: every distance is 0.01") {
  const TriMesh a = test::icosphere(5);
  const TriMesh b = scaled(a, 1.01);
  const MetroResult r = metro(a, b, quick());
  for (const OneWayDistance* d : {&r.a_to_b, &r.b_to_a}) {
    CHECK(d->mean == Approx(0.01).epsilon(0.01));
    CHECK(d->rms == Approx(0.01).epsilon(0.01));
    CHECK(d->max == Approx(0.01).epsilon(0.01));
  }
  CHECK(r.hausdorff == Approx(0.01).epsilon(0.01));
  CHECK(r.diagonal_a == Approx(2 * std::sqrt(3.0)).epsilon(0.01));
  CHECK(r.psnr == Approx(20 * std::log10(r.diagonal_a / 0.01)).margin(0.1));
}

TEST_CASE("a unit sphere against a copy translated by t: mean t/2, RMS t/sqrt(3), max t") {
  // Point p on the unit sphere, centre moved by t along z: the distance is
  // |sqrt(1 - 2tc + t²) - 1| with c = cos(polar angle), and c is uniform on
  // [-1, 1] for area-uniform p. Integrating gives mean t/2 and mean square t²/3
  // exactly; the maximum t is reached at the poles.
  const double t = 0.05;
  const TriMesh a = test::icosphere(5);
  const TriMesh b = test::translated(a, {0, 0, t});
  const MetroResult r = metro(a, b, quick());
  for (const OneWayDistance* d : {&r.a_to_b, &r.b_to_a}) {
    CHECK(d->mean == Approx(t / 2).epsilon(0.01));
    CHECK(d->rms == Approx(t / std::sqrt(3.0)).epsilon(0.01));
    CHECK(d->max == Approx(t).epsilon(0.01));
  }
  CHECK(r.rms == Approx(t / std::sqrt(3.0)).epsilon(0.01));
}

TEST_CASE("results are bit-identical run to run and for 1 or 2 threads") {
  const TriMesh a = test::bumpy_sphere(3);
  const TriMesh b = test::translated(test::icosphere(3), {0.01, 0.02, 0.03});
  MetroOptions one = quick();
  one.threads = 1;
  MetroOptions two = quick();
  two.threads = 2;
  const MetroResult r1 = metro(a, b, one);
  const MetroResult r2 = metro(a, b, two);
  const MetroResult r3 = metro(a, b, two);
  CHECK(same_bits(r1.a_to_b, r2.a_to_b));
  CHECK(same_bits(r1.b_to_a, r2.b_to_a));
  CHECK(same_bits(r2.a_to_b, r3.a_to_b));
  CHECK(same_bits(r1.psnr, r3.psnr));
  CHECK(r1.rms > 0);

  // The reusing variant gives the same answer as the one-shot call.
  const SurfaceDistance tree(a);
  const MetroResult r4 = metro(a, tree, sample_surface(a, two), b, two);
  CHECK(same_bits(r4.a_to_b, r2.a_to_b));
  CHECK(same_bits(r4.b_to_a, r2.b_to_a));

  // A different seed gives different samples (the seed is used) but nearly the same figure.
  MetroOptions other = two;
  other.seed = 7;
  const MetroResult r5 = metro(a, b, other);
  CHECK_FALSE(same_bits(r5.a_to_b.rms, r2.a_to_b.rms));
  CHECK(r5.a_to_b.rms == Approx(r2.a_to_b.rms).epsilon(0.01));
}

namespace {

// Closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision
// Detection, §5.1.5): the brute-force reference below.
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = 1 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

TEST_CASE("distances over a walk: the same bits as distance(), and the brute-force minimum") {
  const TriMesh m = test::bumpy_sphere(3);
  const SurfaceDistance d(m);
  // Surface samples in order (each query bounded by the previous answer),
  // then jumps: far outside, the centre, back onto the surface, a repeat.
  std::vector<Vec3> q = sample_surface(m, quick());
  q.resize(3000);
  for (const Vec3& p : std::vector<Vec3>{{5, -3, 2}, {0, 0, 0}, m.points[7], m.points[7], {-0.2, 1.5, 0.1}})
    q.push_back(p);
  for (size_t i = 0; i < 200; ++i) q.push_back(m.points[(i * 37) % m.points.size()] * (i % 2 ? 1.3 : 0.6));
  std::vector<double> got(q.size());
  d.distances(q.data(), q.size(), got.data());
  size_t bits = 0, near = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    bits += same_bits(got[i], d.distance(q[i]));
    double best = INFINITY;
    for (const Face& f : m.faces)
      best = std::min(best, norm(closest_on_triangle(q[i], m.points[f[0]], m.points[f[1]], m.points[f[2]]) - q[i]));
    near += std::abs(got[i] - best) <= 1e-12 * (1 + best);
  }
  CHECK(bits == q.size());
  CHECK(near == q.size());
}

TEST_CASE("bad input is refused") {
  TriMesh empty;
  CHECK_THROWS_AS(SurfaceDistance(empty), std::invalid_argument);
  TriMesh broken;
  broken.points = {{0, 0, 0}};
  broken.faces = {{0, 1, 2}};
  CHECK_THROWS_AS(SurfaceDistance(broken), std::invalid_argument);
  CHECK_THROWS_AS(sample_surface(broken, {}), std::invalid_argument);
}
