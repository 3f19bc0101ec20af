// The nmc curve of the benchmark — HOOK, see nmc_curve.h.
#include "bench/nmc_curve.h"

namespace nmc::bench {

NmcCurve nmc_curve(const TriMesh& original) {
  // TODO(lead): remesh + encode `original` once (time it: encode_s), then for
  // each prefix size (≥ 12 sizes, ~0.25 to 16 bpv of original.points.size())
  // decode the prefix (time it: decode_s) and push
  //   CodecPoint{"nmc", "prefix=<bytes>", <bytes>, <decoded TriMesh>, encode_s, decode_s}
  // into curve.points; set curve.remesh_floor to the unquantized normal mesh.
  (void)original;
  return {};
}

}  // namespace nmc::bench
