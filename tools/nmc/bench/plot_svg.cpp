// Plain-SVG rate–distortion plot (see plot_svg.h).
#include "bench/plot_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace nmc::bench {
namespace {

const char* const kColors[] = {"#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};
constexpr int kColorCount = sizeof kColors / sizeof kColors[0];

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Largest 1-2-5 value ≤ v (down) or smallest ≥ v (up).
double step125(double v, bool up) {
  const double decade = std::pow(10.0, std::floor(std::log10(v)));
  const double m[] = {1, 2, 5, 10};
  if (up) {
    for (double k : m)
      if (k * decade >= v * (1 - 1e-12)) return k * decade;
    return 10 * decade;
  }
  for (int i = 3; i >= 0; --i)
    if (m[i] * decade <= v * (1 + 1e-12)) return m[i] * decade;
  return decade;
}

// A marker of shape (index mod 4) centred at (x, y).
std::string marker(int shape, double x, double y, const char* color) {
  const double r = 4;
  std::ostringstream s;
  switch (shape % 4) {
    case 0:
      s << "<circle cx=\"" << num(x) << "\" cy=\"" << num(y) << "\" r=\"" << r << "\"";
      break;
    case 1:
      s << "<rect x=\"" << num(x - r) << "\" y=\"" << num(y - r) << "\" width=\"" << 2 * r << "\" height=\"" << 2 * r
        << "\"";
      break;
    case 2:
      s << "<polygon points=\"" << num(x) << "," << num(y - r - 1) << " " << num(x - r - 0.5) << "," << num(y + r)
        << " " << num(x + r + 0.5) << "," << num(y + r) << "\"";
      break;
    default:
      s << "<polygon points=\"" << num(x) << "," << num(y - r - 1) << " " << num(x + r + 1) << "," << num(y) << " "
        << num(x) << "," << num(y + r + 1) << " " << num(x - r - 1) << "," << num(y) << "\"";
  }
  s << " fill=\"" << color << "\" stroke=\"white\" stroke-width=\"0.8\"/>\n";
  return s.str();
}

}  // namespace

std::string plot_svg(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  // Data ranges over the usable points.
  double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
  std::vector<std::vector<RdPoint>> usable(series.size());
  for (size_t i = 0; i < series.size(); ++i) {
    for (const RdPoint& p : series[i].points)
      if (p.rate > 0 && std::isfinite(p.rate) && std::isfinite(p.psnr)) usable[i].push_back(p);
    std::sort(usable[i].begin(), usable[i].end(), [](const RdPoint& a, const RdPoint& b) { return a.rate < b.rate; });
    for (const RdPoint& p : usable[i]) {
      xlo = std::min(xlo, p.rate), xhi = std::max(xhi, p.rate);
      ylo = std::min(ylo, p.psnr), yhi = std::max(yhi, p.psnr);
    }
  }
  if (!(xlo <= xhi)) xlo = 0.1, xhi = 10, ylo = 40, yhi = 80;  // nothing to draw: an empty frame
  if (!std::isnan(o.x_min)) xlo = o.x_min;
  else xlo = step125(xlo, false);
  if (!std::isnan(o.x_max)) xhi = o.x_max;
  else xhi = step125(xhi, true);
  if (!(xhi > xlo)) xhi = xlo * 10;
  if (!std::isnan(o.y_min)) ylo = o.y_min;
  else ylo = 5 * std::floor(ylo / 5);
  if (!std::isnan(o.y_max)) yhi = o.y_max;
  else yhi = 5 * std::ceil(yhi / 5);
  if (!(yhi > ylo)) yhi = ylo + 5;

  const double left = 70, right = 20, top = o.title.empty() ? 20 : 44, bottom = 56;
  const double pw = o.width - left - right, ph = o.height - top - bottom;
  const double lx0 = std::log10(xlo), lx1 = std::log10(xhi);
  auto X = [&](double rate) { return left + (std::log10(rate) - lx0) / (lx1 - lx0) * pw; };
  auto Y = [&](double psnr) { return top + (yhi - psnr) / (yhi - ylo) * ph; };

  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o.width << "\" height=\"" << o.height
    << "\" viewBox=\"0 0 " << o.width << " " << o.height << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<defs><clipPath id=\"plot\"><rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << num(pw)
    << "\" height=\"" << num(ph) << "\"/></clipPath></defs>\n";
  if (!o.title.empty())
    s << "<text x=\"" << num(left + pw / 2) << "\" y=\"26\" text-anchor=\"middle\" font-size=\"16\" font-weight=\"bold\">"
      << escape(o.title) << "</text>\n";

  // Grid and ticks. x: 1-2-5 per decade, labelled unless the axis spans many decades.
  const bool label_all = lx1 - lx0 <= 3.01;
  for (double decade = std::pow(10.0, std::floor(lx0)); decade <= xhi * 1.0001; decade *= 10) {
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * decade;
      if (v < xlo * 0.9999 || v > xhi * 1.0001) continue;
      const double x = X(v);
      s << "<line x1=\"" << num(x) << "\" y1=\"" << top << "\" x2=\"" << num(x) << "\" y2=\"" << num(top + ph)
        << "\" stroke=\"" << (m == 1 ? "#cccccc" : "#eeeeee") << "\"/>\n"
        << "<line x1=\"" << num(x) << "\" y1=\"" << num(top + ph) << "\" x2=\"" << num(x) << "\" y2=\""
        << num(top + ph + 5) << "\" stroke=\"black\"/>\n";
      if (label_all || m == 1)
        s << "<text x=\"" << num(x) << "\" y=\"" << num(top + ph + 19) << "\" text-anchor=\"middle\" font-size=\"12\">"
          << label(v) << "</text>\n";
    }
  }
  const double ystep = step125((yhi - ylo) / 8, true);
  for (double v = std::ceil(ylo / ystep) * ystep; v <= yhi + 1e-9; v += ystep) {
    const double y = Y(v);
    s << "<line x1=\"" << left << "\" y1=\"" << num(y) << "\" x2=\"" << num(left + pw) << "\" y2=\"" << num(y)
      << "\" stroke=\"#dddddd\"/>\n"
      << "<line x1=\"" << left - 5 << "\" y1=\"" << num(y) << "\" x2=\"" << left << "\" y2=\"" << num(y)
      << "\" stroke=\"black\"/>\n"
      << "<text x=\"" << left - 8 << "\" y=\"" << num(y + 4) << "\" text-anchor=\"end\" font-size=\"12\">" << label(v)
      << "</text>\n";
  }
  s << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << num(pw) << "\" height=\"" << num(ph)
    << "\" fill=\"none\" stroke=\"black\"/>\n"
    << "<text x=\"" << num(left + pw / 2) << "\" y=\"" << o.height - 12 << "\" text-anchor=\"middle\" font-size=\"13\">"
    << escape(o.x_label) << " (log scale)</text>\n"
    << "<text transform=\"translate(18," << num(top + ph / 2) << ") rotate(-90)\" text-anchor=\"middle\" font-size=\"13\">"
    << escape(o.y_label) << "</text>\n";

  // Curves.
  s << "<g clip-path=\"url(#plot)\">\n";
  for (size_t i = 0; i < series.size(); ++i) {
    const char* color = kColors[i % kColorCount];
    if (usable[i].size() > 1) {
      s << "<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"1.8\" points=\"";
      for (const RdPoint& p : usable[i]) s << num(X(p.rate)) << "," << num(Y(p.psnr)) << " ";
      s << "\"/>\n";
    }
    for (const RdPoint& p : usable[i]) s << marker(static_cast<int>(i), X(p.rate), Y(p.psnr), color);
  }
  s << "</g>\n";

  // Legend, lower right (RD curves rise from lower left to upper right).
  if (!series.empty()) {
    size_t longest = 0;
    for (const PlotSeries& p : series) longest = std::max(longest, p.name.size());
    const double lw = 44 + 7.2 * static_cast<double>(longest), lh = 8 + 20 * static_cast<double>(series.size());
    const double bx = left + pw - lw - 10, by = top + ph - lh - 10;
    s << "<rect x=\"" << num(bx) << "\" y=\"" << num(by) << "\" width=\"" << num(lw) << "\" height=\"" << num(lh)
      << "\" fill=\"white\" fill-opacity=\"0.9\" stroke=\"#888888\"/>\n";
    for (size_t i = 0; i < series.size(); ++i) {
      const char* color = kColors[i % kColorCount];
      const double y = by + 16 + 20 * static_cast<double>(i);
      s << "<line x1=\"" << num(bx + 8) << "\" y1=\"" << num(y) << "\" x2=\"" << num(bx + 32) << "\" y2=\"" << num(y)
        << "\" stroke=\"" << color << "\" stroke-width=\"1.8\"/>\n"
        << marker(static_cast<int>(i), bx + 20, y, color) << "<text x=\"" << num(bx + 38) << "\" y=\"" << num(y + 4)
        << "\" font-size=\"12\">" << escape(series[i].name) << "</text>\n";
    }
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace nmc::bench
