// Internal: the encoder with a non-default context model, for measurements only.
#pragma once

#include "nmc/codec/zerotree.h"
#include "zerotree_scan.h"

namespace nmc {
namespace zt {

StatusOr<EncodedCoefficients> encode_quantized_with(uint32_t base_edges, int levels, const QuantizedPyramid& q,
                                                    CoderParams params, int min_plane, const ContextConfig& cfg);

}  // namespace zt
}  // namespace nmc
