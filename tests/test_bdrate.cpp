// Bjøntegaard delta rate / PSNR on synthetic curves with known answers.
#include <catch2/catch.hpp>

#include <cmath>

#include "bench/bdrate.h"

using namespace nmc::bench;

namespace {

// A curved, realistic-looking RD curve: PSNR grows ~6 dB per doubling, bending.
std::vector<RdPoint> curve_a() {
  std::vector<RdPoint> c;
  for (double r : {0.5, 0.8, 1.3, 2.0, 3.1, 5.0, 8.0, 12.5, 20.0}) c.push_back({r, 40 + 20 * std::log10(r) + 3 * std::sqrt(r)});
  return c;
}

std::vector<RdPoint> scaled_rate(std::vector<RdPoint> c, double s) {
  for (RdPoint& p : c) p.rate *= s;
  return c;
}

std::vector<RdPoint> shifted_psnr(std::vector<RdPoint> c, double db) {
  for (RdPoint& p : c) p.psnr += db;
  return c;
}

const BdMethod kMethods[] = {BdMethod::kPiecewiseCubic, BdMethod::kPolynomial};

}  // namespace

TEST_CASE("half the rate at every PSNR is a BD-rate of -50%, double is +100%") {
  for (BdMethod m : kMethods) {
    BdOptions o;
    o.method = m;
    const auto half = bd_rate(curve_a(), scaled_rate(curve_a(), 0.5), o);
    REQUIRE(half);
    CHECK(*half == Approx(-50).margin(1e-9));
    const auto twice = bd_rate(curve_a(), scaled_rate(curve_a(), 2.0), o);
    REQUIRE(twice);
    CHECK(*twice == Approx(100).margin(1e-9));
    const auto same = bd_rate(curve_a(), curve_a(), o);
    REQUIRE(same);
    CHECK(std::abs(*same) < 1e-9);
  }
}

TEST_CASE("a curve shifted up by 2 dB has a BD-PSNR of +2 dB") {
  for (BdMethod m : kMethods) {
    BdOptions o;
    o.method = m;
    const auto up = bd_psnr(curve_a(), shifted_psnr(curve_a(), 2), o);
    REQUIRE(up);
    CHECK(*up == Approx(2).margin(1e-9));
    const auto down = bd_psnr(curve_a(), shifted_psnr(curve_a(), -1.5), o);
    REQUIRE(down);
    CHECK(*down == Approx(-1.5).margin(1e-9));
  }
}

TEST_CASE("straight lines in log rate: BD-rate and BD-PSNR in closed form") {
  // PSNR = 40 + k·log2(rate) and the test curve 3 dB higher: at equal PSNR the
  // test needs 2^(-3/k) of the bits, everywhere.
  const double k = 6.02;
  std::vector<RdPoint> ref, test;
  for (double r = 0.25; r <= 16; r *= 1.7) {
    ref.push_back({r, 40 + k * std::log2(r)});
    test.push_back({r * 1.3, 43 + k * std::log2(r * 1.3)});  // other sample positions on purpose
  }
  for (BdMethod m : kMethods) {
    BdOptions o;
    o.method = m;
    CHECK(*bd_rate(ref, test, o) == Approx((std::pow(2.0, -3 / k) - 1) * 100).margin(1e-6));
    CHECK(*bd_psnr(ref, test, o) == Approx(3).margin(1e-6));
  }
}

TEST_CASE("the PSNR window limits the integration range") {
  // Test curve: half the rate below 60 dB, the same rate above.
  std::vector<RdPoint> ref, test;
  for (double p = 40; p <= 80; p += 2) {
    const double r = std::pow(2.0, (p - 40) / 6);
    ref.push_back({r, p});
    test.push_back({p < 60 ? r / 2 : r, p});
  }
  // Interpolation slopes look one knot either side: stay two knots clear of 60 dB.
  BdOptions low;
  low.max_psnr = 54;
  CHECK(*bd_rate(ref, test, low) == Approx(-50).margin(1e-9));
  BdOptions high;
  high.min_psnr = 62;
  CHECK(std::abs(*bd_rate(ref, test, high)) < 1e-9);
}

TEST_CASE("dominated and invalid points are ignored; no overlap gives no answer") {
  std::vector<RdPoint> a = curve_a();
  std::vector<RdPoint> noisy = a;
  noisy.push_back({3.0, 30});                        // more bits, worse PSNR than the 2.0 point
  noisy.push_back({4.0, INFINITY});                  // lossless: no finite PSNR
  noisy.push_back({0, 10});                          // no rate
  const std::vector<RdPoint> frontier = rd_frontier(noisy);
  CHECK(frontier.size() == a.size());
  CHECK(*bd_rate(a, scaled_rate(noisy, 0.5)) == Approx(-50).margin(1e-9));

  std::vector<RdPoint> far = {{1, 100}, {2, 110}};
  CHECK_FALSE(bd_rate(a, far));
  CHECK_FALSE(bd_rate(a, {{1, 50}}));  // a single point is not a curve
  std::vector<RdPoint> far_rate = {{1000, 50}, {2000, 60}};
  CHECK_FALSE(bd_psnr(a, far_rate));
}

TEST_CASE("rate at a given PSNR interpolates the frontier") {
  std::vector<RdPoint> line;
  for (double r = 1; r <= 64; r *= 2) line.push_back({r, 40 + 6 * std::log2(r)});
  for (BdMethod m : kMethods) {
    CHECK(*rate_at_psnr(line, 40, m) == Approx(1));
    CHECK(*rate_at_psnr(line, 49, m) == Approx(std::pow(2.0, 1.5)));
    CHECK(*rate_at_psnr(line, 76, m) == Approx(64));
    CHECK_FALSE(rate_at_psnr(line, 39.9, m));
    CHECK_FALSE(rate_at_psnr(line, 76.1, m));
  }
}

namespace {

// 40 + 6·log2(rate) dB from rate lo to hi (doubling steps): log rate linear in PSNR.
std::vector<RdPoint> line_curve(double lo, double hi, double scale = 1) {
  std::vector<RdPoint> c;
  for (double r = lo; r <= hi * 1.0001; r *= 2) c.push_back({r * scale, 40 + 6 * std::log2(r)});
  return c;
}

}  // namespace

TEST_CASE("smaller everywhere: a curve at half the rate holds over the whole range") {
  const Dominance d = smaller_everywhere(line_curve(1, 128), line_curve(1, 128, 0.5), 50, 75);
  CHECK(d.comparable);
  CHECK(d.compared.from == Approx(50));
  CHECK(d.compared.to == Approx(75));
  CHECK(d.not_smaller.empty());
  CHECK(d.holds());
  // The same curve is not smaller anywhere.
  const Dominance same = smaller_everywhere(line_curve(1, 128), line_curve(1, 128), 50, 75);
  REQUIRE(same.not_smaller.size() == 1);
  CHECK(same.not_smaller[0].from == Approx(50));
  CHECK(same.not_smaller[0].to == Approx(75));
  CHECK_FALSE(same.holds());
}

TEST_CASE("smaller everywhere: a crossing curve fails above the crossing") {
  // Test rate = reference rate · 2^((p − 65)/10): smaller below 65 dB only.
  std::vector<RdPoint> test;
  for (double p = 40; p <= 82; p += 3) test.push_back({std::pow(2.0, (p - 40) / 6) * std::pow(2.0, (p - 65) / 10), p});
  const Dominance d = smaller_everywhere(line_curve(1, 256), test, 50, 75, 0.05, BdMethod::kPolynomial);
  REQUIRE(d.not_smaller.size() == 1);
  CHECK(d.not_smaller[0].from == Approx(65).margin(0.06));
  CHECK(d.not_smaller[0].to == Approx(75));
}

TEST_CASE("smaller everywhere: a test curve that stops short fails where it is not reached") {
  // Half the rate, but only up to 70 dB (rate 32 -> 40 + 6·5 = 70).
  const Dominance d = smaller_everywhere(line_curve(1, 128), line_curve(1, 32, 0.5), 50, 75);
  CHECK(d.test_max_psnr == Approx(70));
  REQUIRE(d.not_smaller.size() == 1);
  CHECK(d.not_smaller[0].from == Approx(70.05).margin(1e-6));
  CHECK(d.not_smaller[0].to == Approx(75));
}

TEST_CASE("smaller everywhere: the compared range follows the reference's ends") {
  // The reference starts at 52 dB (rate 4): nothing below that is compared.
  const Dominance late = smaller_everywhere(line_curve(4, 128), line_curve(1, 128, 0.5), 50, 75);
  CHECK(late.compared.from == Approx(52));
  CHECK(late.holds());
  // The reference ends at 70 dB; a test that reaches 75 is smaller up there.
  const Dominance short_ref = smaller_everywhere(line_curve(1, 32), line_curve(1, 128, 0.5), 50, 75);
  CHECK(short_ref.holds());
  // Below the test's first point (58 dB at rate 1) its rate is taken as 1,
  // under the reference's 2^(10/6) = 3.2 at 50 dB.
  const Dominance high_start = smaller_everywhere(line_curve(1, 128), line_curve(8, 128, 0.125), 50, 75);
  CHECK(high_start.holds());
  // No reference point at all: not comparable.
  CHECK_FALSE(smaller_everywhere({}, line_curve(1, 128), 50, 75).comparable);
  CHECK_FALSE(smaller_everywhere(line_curve(1, 128), line_curve(1, 128, 0.5), 80, 75).comparable);
}
