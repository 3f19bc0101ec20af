// The nmc curve of the benchmark: one encode (remesh + code), then decodes of
// geometrically spaced prefixes of the one file.
#include "bench/nmc_curve.h"

#include <chrono>
#include <cmath>
#include <ctime>
#include <set>
#include <stdexcept>

#include "nmc/format/container.h"
#include "nmc/remesh.h"

namespace nmc::bench {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

NmcCurve nmc_curve(const TriMesh& original, const NmcCurveOptions& curve_options) {
  EncodeMeshOptions options;
  options.levels = curve_options.levels;
  options.remesh.adaptive_tolerance = curve_options.tolerance;
  options.remesh.finest_fit = curve_options.finest_fit;
  options.remesh.base_split = curve_options.base_split;
  options.domain.base_vertices = curve_options.base_vertices;
  options.domain.area_cap = curve_options.area_cap;
  options.base_search.retry_area_cap = curve_options.retry_area_cap;
  options.base_search.retry_base_split = curve_options.retry_base_split;
  options.base_search.steps = curve_options.base_search_steps;
  options.coder.gamma_eighths = curve_options.gamma_eighths;
  options.coder.code_tangential = curve_options.tangential;
  options.coder.tangential_eighths = curve_options.tangential_eighths;
  options.coder.tangential_slope_eighths = curve_options.tangential_slope_eighths;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  StatusOr<EncodeMeshResult> enc = encode_mesh(original, options);
  const double encode_cpu_s = double(std::clock() - cpu0) / CLOCKS_PER_SEC;
  if (!enc.is_ok()) throw std::runtime_error("nmc encode: " + enc.status().to_string());
  const double encode_s = seconds_since(t0);
  const std::vector<uint8_t>& file = enc->file;

  // Prefixes geometrically spaced from min_bpv to max_bpv bits per input
  // vertex, clipped to the file; the low end is raised to the end of the base
  // mesh chunk (nothing shorter decodes), so small meshes, whose base costs
  // more than 0.25 bpv, still get every prefix.
  const double v = static_cast<double>(original.points.size());
  ParsedContainer parsed;
  if (!parse_container(file.data(), file.size(), DecodeLimits(), &parsed).is_ok() || parsed.toc.empty())
    throw std::runtime_error("nmc encode wrote a file its own container parser refuses");
  const uint64_t base_end = parsed.toc[0].offset + parsed.toc[0].size;  // the base mesh chunk comes first
  const double low = std::max(curve_options.min_bpv, 8.0 * static_cast<double>(base_end) / v);
  const double high = std::max(low, std::min(curve_options.max_bpv, 8.0 * static_cast<double>(file.size()) / v));
  std::set<size_t> sizes;
  const int n_prefix = std::max(2, curve_options.prefixes);
  for (int k = 0; k < n_prefix; ++k) {
    const double bpv = low * std::pow(high / low, k / double(n_prefix - 1));
    sizes.insert(std::min(file.size(), static_cast<size_t>(std::ceil(bpv * v / 8.0))));
  }
  // Past max_bpv, at about the same spacing, to the whole file: the curve
  // then shows where the stream saturates (and at which rate it reaches a
  // PSNR Draco reaches above 16 bpv) instead of stopping at 16 bpv.
  const size_t last_within = *sizes.rbegin();
  const double full = 8.0 * static_cast<double>(file.size()) / v;
  if (curve_options.past_max_prefixes > 0 && full > high * (1 + 1e-9) && high > low) {
    const double ratio = std::pow(high / low, 1.0 / (n_prefix - 1));
    const int m = std::min(curve_options.past_max_prefixes,
                           std::max(1, static_cast<int>(std::ceil(std::log(full / high) / std::log(ratio)))));
    for (int i = 1; i <= m; ++i) {
      const double bpv = high * std::pow(full / high, i / double(m));
      sizes.insert(i == m ? file.size() : std::min(file.size(), static_cast<size_t>(std::ceil(bpv * v / 8.0))));
    }
  }
  NmcCurve curve;
  // Rate–distortion is measured at the stream's full level: every prefix is
  // subdivided to L with the Butterfly predictor (DecoderOptions::force_level),
  // the best mesh for the bytes; the default automatic level is coarser.
  DecoderOptions dopt;
  dopt.force_level = enc->levels;
  for (size_t n : sizes) {
    const auto t1 = std::chrono::steady_clock::now();
    StatusOr<DecodeResult> d = decode_buffer(file.data(), n, dopt);
    const double decode_s = seconds_since(t1);
    if (!d.is_ok()) continue;  // the prefix ends before the base mesh
    CodecPoint p;
    p.codec = "nmc";
    p.setting = "prefix=" + std::to_string(n) + (n > last_within ? kPastMaxMark : "");
    p.bytes = n;
    p.decoded = std::move(d->mesh);
    p.encode_s = encode_s;
    p.decode_s = decode_s;
    curve.points.push_back(std::move(p));
  }
  curve.remesh_floor = enc->normal_mesh;
  curve.base_vertices = enc->base_vertices;
  curve.levels = enc->levels;
  curve.encode_cpu_s = encode_cpu_s;
  curve.candidates = enc->base_candidates;
  return curve;
}

}  // namespace nmc::bench
