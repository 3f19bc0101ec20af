// Bjøntegaard delta rate and delta PSNR (G. Bjøntegaard, "Calculation of
// average PSNR differences between RD-curves", ITU-T VCEG-M33, 2001): the
// average horizontal (log-rate) and vertical (PSNR) gap between two
// rate–distortion curves over the range where both are defined.
//
// BD-rate: log10(rate) as a function of PSNR is interpolated for each curve
// and integrated over the overlapping PSNR interval; with Δ the mean
// difference (test − reference), BD-rate = (10^Δ − 1)·100 %. Negative means
// the test codec needs fewer bits at equal PSNR.
// BD-PSNR: PSNR as a function of log10(rate), integrated over the overlapping
// log-rate interval; the mean difference in dB, positive when the test is better.
//
// Interpolation (BdMethod):
//  - kPiecewiseCubic (default): monotone piecewise-cubic Hermite interpolation
//    (PCHIP, Fritsch–Carlson slopes, as scipy's PchipInterpolator) through all
//    points, integrated exactly. This is the variant used by JVET/AOM common
//    test conditions; it stays faithful over long curves (Draco's sweep spans
//    ~60 dB) where a single cubic does not.
//  - kPolynomial: the classic VCEG-M33 least-squares cubic (degree n−1 below
//    four points) over all points.
// Before fitting, each curve is reduced to its rate–distortion frontier:
// points sorted by rate, keeping only those whose PSNR exceeds every
// lower-rate point's (a dominated point is never an operating choice, and
// interpolation needs strictly monotone data). Points with a non-finite PSNR
// or a non-positive rate are dropped.
#pragma once

#include <limits>
#include <optional>
#include <vector>

namespace nmc::bench {

struct RdPoint {
  double rate = 0;  // any positive unit (bits per vertex in the benchmark)
  double psnr = 0;  // dB
};

enum class BdMethod { kPiecewiseCubic, kPolynomial };

struct BdOptions {
  BdMethod method = BdMethod::kPiecewiseCubic;
  double min_psnr = -std::numeric_limits<double>::infinity();  // BD-rate integrates over
  double max_psnr = std::numeric_limits<double>::infinity();   // at most this PSNR range
};

// Frontier of a curve as described above, sorted by increasing rate.
std::vector<RdPoint> rd_frontier(std::vector<RdPoint> points);

// Percent; nullopt when the curves (after reduction, within the options'
// PSNR range) have fewer than two points each or do not overlap.
std::optional<double> bd_rate(const std::vector<RdPoint>& reference, const std::vector<RdPoint>& test,
                              const BdOptions& options = {});

// dB; nullopt as for bd_rate (the PSNR range option is not used here).
std::optional<double> bd_psnr(const std::vector<RdPoint>& reference, const std::vector<RdPoint>& test,
                              const BdOptions& options = {});

// The rate at which the curve's frontier reaches `psnr`, interpolated as for
// BD-rate (log10 rate against PSNR); nullopt outside the frontier's PSNR range.
std::optional<double> rate_at_psnr(const std::vector<RdPoint>& curve, double psnr,
                                   BdMethod method = BdMethod::kPiecewiseCubic);

struct PsnrInterval {
  double from = 0, to = 0;  // dB
};

// Is `test` smaller than `reference` at every PSNR of [min_psnr, max_psnr]
// (issue 7: "nmc smaller than Draco at every PSNR between 50 and 75 dB")?
// Sampled every `step` dB from the later of min_psnr and the reference's
// lowest frontier PSNR (below it the reference has no rate to compare with)
// to max_psnr. At a sampled PSNR the test is smaller when its rate there is
// below the reference's. Below the test's lowest point its rate is taken as
// that point's (an upper bound); a PSNR above the test's highest point is not
// smaller (it is not reached), one above the reference's highest is smaller
// when the test reaches it.
struct Dominance {
  bool comparable = false;                // the compared range is not empty
  PsnrInterval compared;                  // the range that was sampled
  std::vector<PsnrInterval> not_smaller;  // maximal runs of samples where the test is not smaller
  double test_max_psnr = 0;               // the test frontier's highest PSNR
  bool holds() const { return comparable && not_smaller.empty(); }
};
Dominance smaller_everywhere(const std::vector<RdPoint>& reference, const std::vector<RdPoint>& test, double min_psnr,
                             double max_psnr, double step = 0.05, BdMethod method = BdMethod::kPiecewiseCubic);

}  // namespace nmc::bench
