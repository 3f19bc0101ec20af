// Embedded zerotree encoder: SPIHT passes (Said & Pearlman 1996) over the 4-ary edge
// trees, every symbol through the adaptive binary range coder
// (spec/04-coefficient-coding.md §3–§5).
#include <algorithm>

#include "nmc/codec/zerotree.h"
#include "range_coder.h"
#include "zerotree_encoder_internal.h"
#include "zerotree_scan.h"

namespace nmc {
namespace {

// Answers each symbol from the quantized data and range-codes it.
struct EncoderCoder {
  const std::vector<uint32_t>& absq;  // |q| per gid
  const std::vector<uint8_t>& neg;    // sign per gid
  const std::vector<uint32_t>& dmax;  // max |q| over D(gid)
  const std::vector<uint32_t>& lmax;  // max |q| over L(gid)
  int n = 0;
  rc::RangeEncoder enc;
  uint64_t symbols = 0;
  zt::SymbolObserver* observer = nullptr;

  bool code(zt::Kind kind, uint32_t gid, uint32_t prob, int prob_bits, int& bit) {
    switch (kind) {
      case zt::kSigLip:
      case zt::kSigChild: bit = (absq[gid] >> n) != 0; break;
      case zt::kSign: bit = neg[gid]; break;
      case zt::kRefine: bit = (absq[gid] >> n) & 1; break;
      case zt::kSetA: bit = (dmax[gid] >> n) != 0; break;
      case zt::kSetB: bit = (lmax[gid] >> n) != 0; break;
    }
    if (observer) observer->symbol(kind, gid, prob << (16 - prob_bits), bit, n);
    enc.encode_with(prob, prob_bits, bit);
    ++symbols;
    return true;
  }
};

}  // namespace

namespace zt {

StatusOr<EncodedCoefficients> encode_quantized_with(uint32_t base_edges, int levels, const QuantizedPyramid& q,
                                                    CoderParams params, int min_plane, const ContextConfig& cfg,
                                                    SymbolObserver* observer) {
  if (levels < 0 || levels > 15 || int(q.size()) != levels)
    return NMC_FAILURE(kInvalidArgument, "zerotree: %zu quantized levels for %d levels", q.size(), levels);
  uint64_t per = 0;
  for (int j = 0; j < levels; ++j) {
    const uint64_t cnt = uint64_t(base_edges) << (2 * j);
    if (q[j].size() != cnt)
      return NMC_FAILURE(kInvalidArgument, "zerotree: level %d has %zu coefficients, expected %llu", j, q[j].size(),
                         static_cast<unsigned long long>(cnt));
    per += cnt;
  }
  if (min_plane < 0) return NMC_FAILURE(kInvalidArgument, "zerotree: min_plane %d < 0", min_plane);
  params.top_plane = 0;
  params.plane_count = 0;
  if (!validate_coder_params(params).is_ok())
    return NMC_FAILURE(kInvalidArgument, "zerotree: invalid coder parameters");
  const int comps = params.components();
  if (per * comps >= (uint64_t(1) << 32))
    return NMC_FAILURE(kInvalidArgument, "zerotree: %llu coefficients exceed 2^32",
                       static_cast<unsigned long long>(per * comps));

  const size_t total = static_cast<size_t>(per * comps);
  std::vector<uint32_t> absq(total), dmax(total, 0), lmax(total, 0);
  std::vector<uint8_t> neg(total);
  uint32_t maxq = 0;
  for (int c = 0; c < comps; ++c) {
    size_t g = size_t(c) * per;
    for (int j = 0; j < levels; ++j)
      for (const auto& v : q[j]) {
        const int32_t x = v[c];
        if (x == INT32_MIN) return NMC_FAILURE(kInvalidArgument, "zerotree: |q| ≥ 2^31");
        absq[g] = static_cast<uint32_t>(x < 0 ? -x : x);
        neg[g] = x < 0;
        maxq = std::max(maxq, absq[g]);
        ++g;
      }
    // Bottom-up maxima over D(e) and L(e); children of id are 4·id + E0 + k.
    const size_t base = size_t(c) * per;
    uint64_t level_start = 0;
    std::vector<uint64_t> starts;
    for (int j = 0; j < levels; ++j) {
      starts.push_back(level_start);
      level_start += uint64_t(base_edges) << (2 * j);
    }
    for (int j = levels - 2; j >= 0; --j) {
      const uint64_t begin = starts[j], end = begin + (uint64_t(base_edges) << (2 * j));
      for (uint64_t id = begin; id < end; ++id) {
        uint32_t d = 0, l = 0;
        for (int k = 0; k < 4; ++k) {
          const size_t ch = base + 4 * id + base_edges + k;
          d = std::max(d, std::max(absq[ch], dmax[ch]));
          l = std::max(l, dmax[ch]);
        }
        dmax[base + id] = d;
        lmax[base + id] = l;
      }
    }
  }

  EncodedCoefficients out;
  if (maxq > 0) {
    int top = 0;
    while ((maxq >> top) > 1) ++top;
    params.top_plane = static_cast<uint8_t>(top);
    params.plane_count = static_cast<uint8_t>(std::max(0, top - min_plane + 1));
  }
  out.params = params;
  if (params.plane_count == 0) return out;

  Scan scan;
  scan.init(base_edges, levels, comps, params.top_plane, cfg);
  EncoderCoder coder{absq, neg, dmax, lmax, 0, rc::RangeEncoder(), 0, observer};
  for (int k = 0; k < params.plane_count; ++k) {
    coder.n = params.top_plane - k;
    (void)scan.run_plane(coder);  // the encoder always has its symbols
    out.planes.push_back(coder.enc.finish());
    if (k + 1 < params.plane_count) scan.next_plane();
  }
  return out;
}

}  // namespace zt

StatusOr<EncodedCoefficients> encode_quantized(uint32_t base_edges, int levels, const QuantizedPyramid& q,
                                               CoderParams params, int min_plane) {
  return zt::encode_quantized_with(base_edges, levels, q, params, min_plane, zt::ContextConfig());
}

StatusOr<EncodedCoefficients> encode_coefficients(uint32_t base_edges, int levels,
                                                  const std::vector<std::vector<Vec3>>& details,
                                                  const ZerotreeOptions& options) {
  NMC_ASSIGN_OR_RETURN(CoderParams params, choose_coder_params(base_edges, levels, details, options));
  NMC_ASSIGN_OR_RETURN(QuantizedPyramid q, quantize_pyramid(params, details));
  return encode_quantized(base_edges, levels, q, params, options.min_plane);
}

size_t encode_bound_per_plane(uint32_t base_edges, int levels, bool code_tangential) {
  uint64_t per = 0;
  for (int j = 0; j < levels; ++j) per += uint64_t(base_edges) << (2 * j);
  // ≤ 5 symbols per coefficient per plane (significance, sign, refinement, set A, set B),
  // each costing < 8 bits (p ≥ 31/4096), plus the flush.
  return static_cast<size_t>(5 * per * (code_tangential ? 3 : 1) + 8);
}

}  // namespace nmc
