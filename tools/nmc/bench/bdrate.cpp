// Bjøntegaard delta rate / PSNR (ITU-T VCEG-M33, 2001) with piecewise-cubic
// (PCHIP, Fritsch & Carlson, SIAM J. Numer. Anal. 17(2), 1980) or classic
// least-squares cubic interpolation. See bdrate.h for the conventions.
#include "bench/bdrate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

namespace nmc::bench {
namespace {

// A function of one variable on [x.front(), x.back()] that can be integrated exactly.
struct Curve {
  std::vector<double> x, y;
  BdMethod method = BdMethod::kPiecewiseCubic;
  std::vector<double> slope;  // PCHIP: derivative at each knot
  // Polynomial: coefficients in u = (x − centre) / scale, lowest degree first.
  std::vector<double> coefficients;
  double centre = 0, scale = 1;

  double lo() const { return x.front(); }
  double hi() const { return x.back(); }
};

int sign(double v) { return (v > 0) - (v < 0); }

// Fritsch–Carlson slopes with scipy's end conditions (PchipInterpolator).
std::vector<double> pchip_slopes(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  std::vector<double> h(n - 1), delta(n - 1), d(n, 0.0);
  for (size_t k = 0; k + 1 < n; ++k) {
    h[k] = x[k + 1] - x[k];
    delta[k] = (y[k + 1] - y[k]) / h[k];
  }
  if (n == 2) return {delta[0], delta[0]};
  for (size_t k = 1; k + 1 < n; ++k) {
    if (sign(delta[k - 1]) * sign(delta[k]) <= 0) continue;  // local extremum or flat: slope 0
    const double w1 = 2 * h[k] + h[k - 1], w2 = h[k] + 2 * h[k - 1];
    d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k]);
  }
  auto edge = [](double h0, double h1, double m0, double m1) {
    double e = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
    if (sign(e) != sign(m0)) e = 0;
    else if (sign(m0) != sign(m1) && std::abs(e) > 3 * std::abs(m0)) e = 3 * m0;
    return e;
  };
  d[0] = edge(h[0], h[1], delta[0], delta[1]);
  d[n - 1] = edge(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
  return d;
}

// Least-squares polynomial of degree min(3, n−1) through normal equations on
// the centred, scaled abscissa (keeps the 4×4 system well conditioned).
void fit_polynomial(Curve& c) {
  const size_t n = c.x.size();
  const int degree = static_cast<int>(std::min<size_t>(3, n - 1));
  c.centre = 0.5 * (c.lo() + c.hi());
  c.scale = std::max(0.5 * (c.hi() - c.lo()), 1e-300);
  const int m = degree + 1;
  std::array<std::array<double, 5>, 4> a{};  // augmented normal matrix
  for (size_t i = 0; i < n; ++i) {
    const double u = (c.x[i] - c.centre) / c.scale;
    double pr[7] = {1};
    for (int k = 1; k < 7; ++k) pr[k] = pr[k - 1] * u;
    for (int r = 0; r < m; ++r) {
      for (int col = 0; col < m; ++col) a[r][col] += pr[r + col];
      a[r][m] += pr[r] * c.y[i];
    }
  }
  for (int col = 0; col < m; ++col) {  // Gaussian elimination with partial pivoting
    int pivot = col;
    for (int r = col + 1; r < m; ++r)
      if (std::abs(a[r][col]) > std::abs(a[pivot][col])) pivot = r;
    std::swap(a[col], a[pivot]);
    for (int r = col + 1; r < m; ++r) {
      const double f = a[r][col] / a[col][col];
      for (int k = col; k <= m; ++k) a[r][k] -= f * a[col][k];
    }
  }
  c.coefficients.assign(m, 0.0);
  for (int r = m - 1; r >= 0; --r) {
    double s = a[r][m];
    for (int k = r + 1; k < m; ++k) s -= a[r][k] * c.coefficients[k];
    c.coefficients[r] = s / a[r][r];
  }
}

Curve make_curve(std::vector<double> x, std::vector<double> y, BdMethod method) {
  Curve c;
  c.x = std::move(x);
  c.y = std::move(y);
  c.method = method;
  if (method == BdMethod::kPiecewiseCubic) c.slope = pchip_slopes(c.x, c.y);
  else fit_polynomial(c);
  return c;
}

// ∫ of the Hermite cubic of segment k from its left knot over t ∈ [0, t1].
double segment_primitive(const Curve& c, size_t k, double t1) {
  const double h = c.x[k + 1] - c.x[k];
  const double delta = (c.y[k + 1] - c.y[k]) / h;
  const double d0 = c.slope[k], d1 = c.slope[k + 1];
  const double c2 = (3 * delta - 2 * d0 - d1) / h;
  const double c3 = (d0 + d1 - 2 * delta) / (h * h);
  return t1 * (c.y[k] + t1 * (d0 / 2 + t1 * (c2 / 3 + t1 * c3 / 4)));
}

double integrate(const Curve& c, double a, double b) {
  if (c.method == BdMethod::kPolynomial) {
    auto primitive = [&](double x) {
      const double u = (x - c.centre) / c.scale;
      double s = 0, p = u;
      for (size_t k = 0; k < c.coefficients.size(); ++k, p *= u) s += c.coefficients[k] * p / (k + 1);
      return s * c.scale;
    };
    return primitive(b) - primitive(a);
  }
  double total = 0;
  for (size_t k = 0; k + 1 < c.x.size(); ++k) {
    const double lo = std::max(a, c.x[k]), hi = std::min(b, c.x[k + 1]);
    if (hi <= lo) continue;
    total += segment_primitive(c, k, hi - c.x[k]) - segment_primitive(c, k, lo - c.x[k]);
  }
  return total;
}

double evaluate(const Curve& c, double x) {
  if (c.method == BdMethod::kPolynomial) {
    const double u = (x - c.centre) / c.scale;
    double s = 0;
    for (size_t k = c.coefficients.size(); k-- > 0;) s = s * u + c.coefficients[k];
    return s;
  }
  size_t k = 0;
  while (k + 2 < c.x.size() && x > c.x[k + 1]) ++k;
  const double h = c.x[k + 1] - c.x[k], t = x - c.x[k];
  const double delta = (c.y[k + 1] - c.y[k]) / h;
  const double d0 = c.slope[k], d1 = c.slope[k + 1];
  const double c2 = (3 * delta - 2 * d0 - d1) / h;
  const double c3 = (d0 + d1 - 2 * delta) / (h * h);
  return c.y[k] + t * (d0 + t * (c2 + t * c3));
}

// Mean of (test − reference) over the overlap of their domains within [lo, hi].
std::optional<double> mean_gap(const Curve& ref, const Curve& test, double lo, double hi) {
  lo = std::max({lo, ref.lo(), test.lo()});
  hi = std::min({hi, ref.hi(), test.hi()});
  if (!(hi > lo)) return std::nullopt;
  return (integrate(test, lo, hi) - integrate(ref, lo, hi)) / (hi - lo);
}

}  // namespace

std::vector<RdPoint> rd_frontier(std::vector<RdPoint> points) {
  points.erase(std::remove_if(points.begin(), points.end(),
                              [](const RdPoint& p) { return !(p.rate > 0) || !std::isfinite(p.rate) || !std::isfinite(p.psnr); }),
               points.end());
  std::sort(points.begin(), points.end(), [](const RdPoint& a, const RdPoint& b) {
    return a.rate < b.rate || (a.rate == b.rate && a.psnr > b.psnr);
  });
  std::vector<RdPoint> frontier;
  for (const RdPoint& p : points)
    if (frontier.empty() || (p.psnr > frontier.back().psnr && p.rate > frontier.back().rate)) frontier.push_back(p);
  return frontier;
}

namespace {
// log10(rate) as a function of PSNR over the frontier.
std::optional<Curve> log_rate_curve(const std::vector<RdPoint>& points, BdMethod method) {
  const std::vector<RdPoint> f = rd_frontier(points);
  if (f.size() < 2) return std::nullopt;
  std::vector<double> x, y;
  for (const RdPoint& p : f) {
    x.push_back(p.psnr);
    y.push_back(std::log10(p.rate));
  }
  return make_curve(std::move(x), std::move(y), method);
}
}  // namespace

std::optional<double> rate_at_psnr(const std::vector<RdPoint>& points, double psnr, BdMethod method) {
  const std::optional<Curve> c = log_rate_curve(points, method);
  if (!c || psnr < c->lo() || psnr > c->hi()) return std::nullopt;
  return std::pow(10.0, evaluate(*c, psnr));
}

Dominance smaller_everywhere(const std::vector<RdPoint>& reference, const std::vector<RdPoint>& test, double min_psnr,
                             double max_psnr, double step, BdMethod method) {
  Dominance d;
  const std::vector<RdPoint> rf = rd_frontier(reference), tf = rd_frontier(test);
  if (rf.empty() || tf.empty() || !(step > 0)) return d;
  d.test_max_psnr = tf.back().psnr;
  d.compared = {std::max(min_psnr, rf.front().psnr), max_psnr};
  if (!(d.compared.from <= d.compared.to)) return d;
  d.comparable = true;
  // Samples every step dB, then max_psnr itself when the grid stops short of it.
  std::vector<double> samples;
  for (double p = d.compared.from; p <= d.compared.to + 1e-9; p = d.compared.from + step * samples.size())
    samples.push_back(std::min(p, d.compared.to));
  if (samples.back() < d.compared.to - 1e-9) samples.push_back(d.compared.to);
  bool open = false;
  for (const double p : samples) {
    bool smaller = false;  // a PSNR above the test's frontier is not reached
    if (p <= tf.back().psnr) {
      const double t = p <= tf.front().psnr ? tf.front().rate : rate_at_psnr(tf, p, method).value_or(tf.back().rate);
      const std::optional<double> r = p <= rf.back().psnr ? rate_at_psnr(rf, p, method) : std::nullopt;
      smaller = p > rf.back().psnr || (r && t < *r);
    }
    if (!smaller && !open) d.not_smaller.push_back({p, p});
    if (!smaller) d.not_smaller.back().to = p;
    open = !smaller;
  }
  return d;
}

std::optional<double> bd_rate(const std::vector<RdPoint>& reference, const std::vector<RdPoint>& test,
                              const BdOptions& options) {
  const std::optional<Curve> r = log_rate_curve(reference, options.method),
                             t = log_rate_curve(test, options.method);
  if (!r || !t) return std::nullopt;
  const std::optional<double> gap = mean_gap(*r, *t, options.min_psnr, options.max_psnr);
  if (!gap) return std::nullopt;
  return (std::pow(10.0, *gap) - 1) * 100;
}

std::optional<double> bd_psnr(const std::vector<RdPoint>& reference, const std::vector<RdPoint>& test,
                              const BdOptions& options) {
  auto curve = [&](const std::vector<RdPoint>& points) -> std::optional<Curve> {
    const std::vector<RdPoint> f = rd_frontier(points);
    if (f.size() < 2) return std::nullopt;
    std::vector<double> x, y;
    for (const RdPoint& p : f) {
      x.push_back(std::log10(p.rate));
      y.push_back(p.psnr);
    }
    return make_curve(std::move(x), std::move(y), options.method);
  };
  const std::optional<Curve> r = curve(reference), t = curve(test);
  if (!r || !t) return std::nullopt;
  return mean_gap(*r, *t, -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
}

}  // namespace nmc::bench
