// The nmc curve of the benchmark (issue 7 item 1): one encode of the original
// mesh, then decodes of no fewer than 12 prefixes from about 0.25 to 16 bits
// per input vertex and, where the file is longer, a few more up to the whole
// file, so the curve reaches the stream's own floor (the prefixes past 16 bpv
// are marked in their setting: kPastMaxMark). The benchmark measures every
// returned point against the original with metro, exactly as it measures the
// peers (bench/peers.h).
#pragma once

#include <optional>
#include <vector>

#include "bench/peers.h"
#include "nmc/remesh/encode_mesh.h"

namespace nmc::bench {

struct NmcCurve {
  // One point per decoded prefix: codec "nmc", setting e.g. "prefix=12345",
  // or "prefix=12345 past-max" past max_bpv; bytes = prefix length (whole file up to there, header included),
  // encode_s = the one encode (remesh + encode) shared by all prefixes,
  // decode_s = decoding that prefix.
  std::vector<CodecPoint> points;
  // The full normal mesh before quantization, to report the remesher's own
  // PSNR floor (issue 7 item 3); empty when not available.
  std::optional<TriMesh> remesh_floor;
  size_t base_vertices = 0;  // of the one encode
  int levels = 0;
  double encode_cpu_s = 0;   // process CPU seconds (all threads) of the one encode
  // What the encoder's base search tried (EncodeMeshResult::base_candidates),
  // each with its per-plane curve measured by the encoder's own (coarser) metro.
  std::vector<BaseCandidate> candidates;
};

struct NmcCurveOptions {
  int levels = 4;             // quadrisection levels of the one encode
  size_t base_vertices = 0;   // base mesh size; 0: automatic (the encoder's base search)
  int base_search_steps = BaseSearchOptions().steps;  // 0: the remesher's automatic base only
  double area_cap = BaseDomainOptions().area_cap;      // the base simplification's (0: none)
  double retry_area_cap = BaseSearchOptions().retry_area_cap;  // the search's capped retry (0: none)
  bool retry_base_split = BaseSearchOptions().retry_base_split;  // the search's split retry
  int gamma_eighths = ZerotreeOptions().gamma_eighths;  // level weight exponent ×8
  bool tangential = true;  // code the tangential components of non-normal vertices
  int tangential_eighths = ZerotreeOptions().tangential_eighths;              // tangential weight 8τ_0
  int tangential_slope_eighths = ZerotreeOptions().tangential_slope_eighths;  // 8τ_1
  double tolerance = EncodeMeshOptions().remesh.adaptive_tolerance;  // adaptive refinement (0: uniform)
  FinestFitOptions finest_fit = EncodeMeshOptions().remesh.finest_fit;  // least-squares finest level
  BaseSplitOptions base_split = EncodeMeshOptions().remesh.base_split;  // base edge splits
  // 27: every 2^(6/26) ≈ 1.17× in rate, the 14 of sessions 1–9 and one between each pair
  // (denser sampling moved camel's rate at 75 dB from 9.97 to 9.70 bpv: the sparse
  // curve's interpolation, not the file).
  int prefixes = 27;          // decoded prefixes (at least 12 whenever the file allows)
  double min_bpv = 0.25, max_bpv = 16;  // their range, in bits per input vertex
  // Past max_bpv: up to this many more prefixes, spaced geometrically from
  // max_bpv to the whole file (which is the last); 0: none.
  int past_max_prefixes = 12;
};

// Suffix of the setting of a prefix past NmcCurveOptions::max_bpv.
inline constexpr const char* kPastMaxMark = " past-max";

// Throws std::runtime_error with a one-line message when the mesh cannot be
// coded; the benchmark reports it and goes on.
NmcCurve nmc_curve(const TriMesh& original, const NmcCurveOptions& options = {});

}  // namespace nmc::bench
