// A rate–distortion plot as plain SVG text (no dependency): PSNR against bits
// per vertex on a logarithmic x axis, one polyline with markers per codec, a
// legend, axes with ticks and a grid.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "bench/bdrate.h"

namespace nmc::bench {

struct PlotSeries {
  std::string name;             // legend entry
  std::vector<RdPoint> points;  // joined in order of rate; non-finite or non-positive ones are skipped
};

struct PlotOptions {
  std::string title;
  std::string x_label = "bits per vertex";
  std::string y_label = "PSNR (dB)";
  int width = 820, height = 560;  // pixels
  // Axis ranges; NaN = fit the data (x to whole 1-2-5 steps, y to 5 dB).
  double x_min = std::numeric_limits<double>::quiet_NaN(), x_max = std::numeric_limits<double>::quiet_NaN();
  double y_min = std::numeric_limits<double>::quiet_NaN(), y_max = std::numeric_limits<double>::quiet_NaN();
};

// The SVG document. Points outside explicit ranges are clipped to the plot area.
std::string plot_svg(const std::vector<PlotSeries>& series, const PlotOptions& options = {});

}  // namespace nmc::bench
