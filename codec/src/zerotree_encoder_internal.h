// Internal: the coder with a non-default context model, for measurements and for
// transcoding streams of an earlier format (tests only).
#pragma once

#include "nmc/codec/zerotree.h"
#include "zerotree_scan.h"

namespace nmc {
namespace zt {

// Sees every coded symbol (measurements): kind, node, the probability of a 0 in
// units of 2^-16 before coding, the bit, and the plane.
struct SymbolObserver {
  virtual ~SymbolObserver() = default;
  virtual void symbol(Kind kind, uint32_t gid, uint32_t prob0, int bit, int plane) = 0;
};

StatusOr<EncodedCoefficients> encode_quantized_with(uint32_t base_edges, int levels, const QuantizedPyramid& q,
                                                    CoderParams params, int min_plane, const ContextConfig& cfg,
                                                    SymbolObserver* observer = nullptr);

// Decodes complete planes coded with context model `cfg` into the quantized pyramid
// (magnitude bits below the last plane are 0). Errors as CoefficientDecoder.
StatusOr<QuantizedPyramid> decode_planes_with(uint32_t base_edges, int levels, const CoderParams& params,
                                              const std::vector<std::vector<uint8_t>>& planes,
                                              const ContextConfig& cfg);

}  // namespace zt
}  // namespace nmc
