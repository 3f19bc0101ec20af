// The nmc curve of the benchmark: one encode (remesh + code), then decodes of
// geometrically spaced prefixes of the one file.
#include "bench/nmc_curve.h"

#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>

#include "nmc/remesh.h"

namespace nmc::bench {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

NmcCurve nmc_curve(const TriMesh& original) {
  // About as many output vertices as input ones, as the paper's Table 1 does:
  // the automatic base has ~V/250 vertices, so 4 levels give ~V (5 levels on
  // bunny00 gave 152k vertices for a 38k input).
  EncodeMeshOptions options;
  options.levels = 4;
  const auto t0 = std::chrono::steady_clock::now();
  StatusOr<EncodeMeshResult> enc = encode_mesh(original, options);
  if (!enc.is_ok()) throw std::runtime_error("nmc encode: " + enc.status().to_string());
  const double encode_s = seconds_since(t0);
  const std::vector<uint8_t>& file = enc->file;

  // Prefixes from 0.25 to 16 bits per input vertex (clipped to the file).
  const double v = static_cast<double>(original.points.size());
  std::set<size_t> sizes;
  for (int k = 0; k < 14; ++k) {
    const double bpv = 0.25 * std::pow(64.0, k / 13.0);
    sizes.insert(std::min(file.size(), static_cast<size_t>(bpv * v / 8.0)));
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
    p.setting = "prefix=" + std::to_string(n);
    p.bytes = n;
    p.decoded = std::move(d->mesh);
    p.encode_s = encode_s;
    p.decode_s = decode_s;
    curve.points.push_back(std::move(p));
  }
  curve.remesh_floor = enc->normal_mesh;
  return curve;
}

}  // namespace nmc::bench
