// Quantization, level weights and coder parameters (spec/04-coefficient-coding.md §1–§2).
// Level weight w_j = 2^{−γ j}: a level-j synthesis function's support shrinks 4× per
// level, so its L2 norm scales like 2^{−j}; weighting by it makes bit-plane order
// L2-optimal for γ = 1 (Said–Pearlman's premise for embedded coding).
#include <cmath>
#include <cstring>

#include "nmc/codec/zerotree.h"

namespace nmc {
namespace {

// T[k] = 2^{k/8}, correctly rounded binary64 (normative table).
constexpr double kEighthPowers[8] = {
    0x1.0000000000000p+0, 0x1.172b83c7d517bp+0, 0x1.306fe0a31b715p+0, 0x1.4bfdad5362a27p+0,
    0x1.6a09e667f3bcdp+0, 0x1.8ace5422aa0dbp+0, 0x1.ae89f995ad3adp+0, 0x1.d5818dcfba487p+0,
};

uint64_t level_count(uint32_t base_edges, int level) { return uint64_t(base_edges) << (2 * level); }

// Δ·2^{e/8} as ldexp(Δ ⊗ T[e mod 8], ⌊e/8⌋), e ≥ 0.
double eighths_step(double step, int e) { return std::ldexp(step * kEighthPowers[e & 7], e >> 3); }

}  // namespace

Status validate_coder_params(const CoderParams& p) {
  if (!std::isfinite(p.step) || !(p.step > 0) || !std::isnormal(p.step))
    return NMC_FAILURE(kCorrupt, "coefficient coder: step %g is not a finite positive normal number", p.step);
  if (p.gamma_eighths > kMaxGammaEighths)
    return NMC_FAILURE(kCorrupt, "coefficient coder: gamma_eighths %d > %d", p.gamma_eighths, kMaxGammaEighths);
  if (p.top_plane > kMaxTopPlane)
    return NMC_FAILURE(kCorrupt, "coefficient coder: top_plane %d > %d", p.top_plane, kMaxTopPlane);
  if (p.plane_count > p.top_plane + 1)
    return NMC_FAILURE(kCorrupt, "coefficient coder: plane_count %d > top_plane + 1 = %d", p.plane_count,
                       p.top_plane + 1);
  if (p.flags & ~kCoderFlagTangential)
    return NMC_FAILURE(kCorrupt, "coefficient coder: reserved flag bits 0x%02x set", p.flags & ~kCoderFlagTangential);
  if (p.tangential_eighths > kMaxTangentialEighths)
    return NMC_FAILURE(kCorrupt, "coefficient coder: tangential_eighths %d > %d", p.tangential_eighths,
                       kMaxTangentialEighths);
  if (p.tangential_slope_eighths > kMaxGammaEighths)
    return NMC_FAILURE(kCorrupt, "coefficient coder: tangential_slope_eighths %d > %d", p.tangential_slope_eighths,
                       kMaxGammaEighths);
  if (!p.code_tangential() && (p.tangential_eighths != 0 || p.tangential_slope_eighths != 0))
    return NMC_FAILURE(kCorrupt, "coefficient coder: a tangential weight without tangential components");
  return Status::ok();
}

void write_coder_params(const CoderParams& p, uint8_t out[kCoderParamsSize]) {
  uint64_t bits;
  std::memcpy(&bits, &p.step, 8);
  for (int i = 0; i < 8; ++i) out[i] = static_cast<uint8_t>(bits >> (8 * i));
  out[8] = p.gamma_eighths;
  out[9] = p.top_plane;
  out[10] = p.plane_count;
  out[11] = p.flags;
  out[12] = p.tangential_eighths;
  out[13] = p.tangential_slope_eighths;
}

StatusOr<CoderParams> read_coder_params(const uint8_t* data, size_t size) {
  if (size != kCoderParamsSize)
    return NMC_FAILURE(kCorrupt, "coefficient coder: parameter block is %zu bytes, expected %zu", size,
                       kCoderParamsSize);
  uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) bits |= uint64_t(data[i]) << (8 * i);
  CoderParams p;
  std::memcpy(&p.step, &bits, 8);
  p.gamma_eighths = data[8];
  p.top_plane = data[9];
  p.plane_count = data[10];
  p.flags = data[11];
  p.tangential_eighths = data[12];
  p.tangential_slope_eighths = data[13];
  NMC_RETURN_IF_ERROR(validate_coder_params(p));
  return p;
}

double level_step(const CoderParams& p, int level) { return eighths_step(p.step, p.gamma_eighths * level); }

double component_step(const CoderParams& p, int level, int comp) {
  if (comp == 0) return level_step(p, level);
  return eighths_step(p.step, (p.gamma_eighths + p.tangential_slope_eighths) * level + p.tangential_eighths);
}

double dequantize_value(const CoderParams& p, int level, int comp, int32_t q, int known_plane) {
  if (q == 0) return 0.0;
  const int64_t mag = q < 0 ? -int64_t(q) : int64_t(q);
  const double r = double(mag) + 0.5 * double((int64_t(1) << known_plane) - 1);
  const double v = r * component_step(p, level, comp);
  return q < 0 ? -v : v;
}

bool quantize_value(const CoderParams& p, int level, int comp, double value, int32_t& q) {
  const double x = value / component_step(p, level, comp);
  if (!std::isfinite(x)) return false;
  const double a = std::floor(std::fabs(x) + 0.5);
  if (!(a < 2147483648.0)) return false;
  const int32_t m = static_cast<int32_t>(a);
  q = x < 0 ? -m : m;
  return true;
}

StatusOr<CoderParams> choose_coder_params(uint32_t base_edges, int levels,
                                          const std::vector<std::vector<Vec3>>& details,
                                          const ZerotreeOptions& o) {
  if (levels < 0 || int(details.size()) != levels)
    return NMC_FAILURE(kInvalidArgument, "zerotree: %zu detail levels for %d levels", details.size(), levels);
  for (int j = 0; j < levels; ++j)
    if (details[j].size() != level_count(base_edges, j))
      return NMC_FAILURE(kInvalidArgument, "zerotree: level %d has %zu details, expected %llu", j, details[j].size(),
                         static_cast<unsigned long long>(level_count(base_edges, j)));
  if (o.gamma_eighths < 0 || o.gamma_eighths > kMaxGammaEighths)
    return NMC_FAILURE(kInvalidArgument, "zerotree: gamma_eighths %d out of range", o.gamma_eighths);
  if (o.tangential_eighths < 0 || o.tangential_eighths > kMaxTangentialEighths || o.tangential_slope_eighths < 0 ||
      o.tangential_slope_eighths > kMaxGammaEighths)
    return NMC_FAILURE(kInvalidArgument, "zerotree: tangential weight %d/%d eighths out of range", o.tangential_eighths,
                       o.tangential_slope_eighths);
  CoderParams p;
  p.gamma_eighths = static_cast<uint8_t>(o.gamma_eighths);
  p.flags = o.code_tangential ? kCoderFlagTangential : 0;
  if (o.code_tangential) {  // without tangential components the weight must stay 0 (spec/04 §1)
    p.tangential_eighths = static_cast<uint8_t>(o.tangential_eighths);
    p.tangential_slope_eighths = static_cast<uint8_t>(o.tangential_slope_eighths);
  }
  if (o.step > 0) {
    p.step = o.step;
  } else {
    if (o.planes < 1 || o.planes > kMaxTopPlane)
      return NMC_FAILURE(kInvalidArgument, "zerotree: planes %d out of range 1..%d", o.planes, kMaxTopPlane);
    CoderParams unit = p;
    unit.step = 1.0;
    double maxw = 0;
    const int comps = p.components();
    for (int j = 0; j < levels; ++j) {
      const double s[3] = {component_step(unit, j, 0), component_step(unit, j, 1), component_step(unit, j, 2)};
      for (const Vec3& v : details[j])
        for (int c = 0; c < comps; ++c) {
          if (!std::isfinite(v[c])) return NMC_FAILURE(kInvalidArgument, "zerotree: non-finite detail at level %d", j);
          maxw = std::fmax(maxw, std::fabs(v[c]) / s[c]);
        }
    }
    // Δ = 2^{⌊log2 maxw⌋ + 1 − planes}: maxw/Δ ∈ [2^{planes−1}, 2^planes).
    p.step = maxw > 0 ? std::ldexp(1.0, std::ilogb(maxw) + 1 - o.planes) : 1.0;
  }
  if (!validate_coder_params(p).is_ok())
    return NMC_FAILURE(kInvalidArgument, "zerotree: step %g unusable", p.step);
  return p;
}

StatusOr<QuantizedPyramid> quantize_pyramid(const CoderParams& p, const std::vector<std::vector<Vec3>>& details) {
  QuantizedPyramid q(details.size());
  const int comps = p.components();
  for (size_t j = 0; j < details.size(); ++j) {
    q[j].assign(details[j].size(), {0, 0, 0});
    for (size_t e = 0; e < details[j].size(); ++e)
      for (int c = 0; c < comps; ++c)
        if (!quantize_value(p, int(j), c, details[j][e][c], q[j][e][c]))
          return NMC_FAILURE(kInvalidArgument, "zerotree: detail (%zu, %zu, %d) = %g does not fit step %g", j, e, c,
                             details[j][e][c], p.step);
  }
  return q;
}

void reconstruct_quantized(const CoderParams& p, const QuantizedPyramid& q, int planes_done,
                           std::vector<std::vector<Vec3>>& details) {
  details.resize(q.size());
  const int done = planes_done < 0 ? 0 : (planes_done > p.plane_count ? p.plane_count : planes_done);
  const int known = p.top_plane + 1 - done;  // bits ≥ known are decoded
  const int comps = p.components();
  for (size_t j = 0; j < q.size(); ++j) {
    details[j].assign(q[j].size(), Vec3());
    if (done == 0) continue;
    for (size_t e = 0; e < q[j].size(); ++e)
      for (int c = 0; c < comps; ++c) {
        const int32_t v = q[j][e][c];
        const int64_t a = v < 0 ? -int64_t(v) : int64_t(v);
        if ((a >> known) == 0) continue;
        const int32_t m = static_cast<int32_t>(a & ~((int64_t(1) << known) - 1));
        details[j][e][c] = dequantize_value(p, int(j), c, v < 0 ? -m : m, known);
      }
  }
}

}  // namespace nmc
