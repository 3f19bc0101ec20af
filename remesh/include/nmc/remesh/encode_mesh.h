// nmc/remesh/encode_mesh.h — the whole encoder for a closed input mesh:
// remesh into a normal mesh (or take one already in canonical order), code it
// (nmc/codec/encoder.h), measure every bit-plane against the input for the
// header's rate–distortion table, and cut the stream at a byte, bit-rate or
// PSNR target.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "nmc/codec/encoder.h"
#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/metro.h"
#include "nmc/remesh/normal_remesh.h"

namespace nmc {

// A reference surface measured against many meshes: its AABB tree and its
// samples are built once.
class MeshReference {
 public:
  explicit MeshReference(TriMesh mesh, const MetroOptions& options = MetroOptions());
  MetroResult measure(const TriMesh& other) const;
  const TriMesh& mesh() const { return mesh_; }
  double diagonal() const { return diagonal_; }

 private:
  TriMesh mesh_;
  MetroOptions options_;
  SurfaceDistance tree_;
  std::vector<Vec3> samples_;
  double diagonal_ = 0;
};

// Sampling used for the encoder's rate–distortion table: cheaper than the
// `nmc metro` default; the figures are informative.
MetroOptions rd_table_metro_options();

// Rate–distortion score of one stream from its per-plane table: the mean PSNR
// over log(rate) from min_bpv to max_bpv bits per input vertex (a BD-PSNR-style
// integral over a fixed rate window), the PSNR interpolated linearly in
// log(rate) between plane ends, held at the last plane's value after it, and
// 0 dB below the first plane (nothing better than the base is decodable
// there). `plane_psnr` is (stream bytes at plane end, PSNR), as in
// EncodeMeshResult; a plane that does not raise the PSNR is skipped.
double rd_window_score(const std::vector<std::pair<uint64_t, double>>& plane_psnr, uint64_t input_vertices,
                       double min_bpv, double max_bpv);

// Automatic base size by measurement (issue 7): the remesher's automatic base
// (BaseDomainOptions::base_vertices = 0, about V/250) gives the lowest base
// cost, but on small or detailed inputs its patches are too large for a
// faithful parameterization and the full normal mesh stops at 55–64 dB; a
// base 2–4 times larger raises that floor by 8–17 dB (development set,
// docs/benchmark/benchmark.md) for more bits below ~55 dB. At equal output
// vertex count a larger base with fewer levels has the higher floor, so the
// parameterization, not the sampling, limits it; more levels (5) raise it
// too but cost more bits at every PSNR. A search costs 3–4× the encode time.
struct BaseSearchOptions {
  // Bases tried after the automatic one, each `factor` times the previous
  // size, `steps` more remeshes (0: the automatic base only); the one with the
  // best rd_window_score is kept.
  int steps = 2;
  double factor = 2.0;
  // No search when the automatic base's full stream already reaches this PSNR.
  double enough_psnr = 75.0;
  // No base above input vertices / min_input_per_base (the simplification needs room).
  double min_input_per_base = 8.0;
  double score_min_bpv = 2.0, score_max_bpv = 16.0;  // rd_window_score's window
  // Then one level more at half the best base (about twice its output
  // vertices), kept if it scores better. Measured (session 6, fandisk): 5
  // levels over 80 base vertices beat 4 over 160 at every PSNR from 50 to
  // 75 dB (floor 72.6 -> 75.8 dB); on elephant it loses at every PSNR, and the
  // score keeps 4 levels. Costs about two more 4-level remeshes.
  bool try_finer_level = true;
  // ... and also at the best base itself (unless the half stalled there).
  // Measured (session 11, nmc bench --base-search-steps 0, bench metro,
  // score = mean PSNR over 2-16 bpv): knot1 40 base vertices at 5 levels
  // 67.67 dB against 4 levels' 67.06 (floor 72.3 -> 79.3 dB), homer 160 at
  // 5 levels 65.23 against 80 at 5 levels' 64.72 (floor 75.5 -> 79.4 dB);
  // the search did not try either.
  bool finer_at_best_base = true;
  // No finer-level try whose finest level would have more vertices than
  // this (predicted from the best base: V_L + 3/2·F_L at the same base, in
  // proportion for the half base); 0: no cap. Its remesh and measurement
  // cost grows with that count and no dev-set stream that large was kept:
  // camel's 288-base 5-level try (292866 vertices, 57 of camel's 84 CPU s,
  // session 11) scored 70.62 against the kept 144-base 5-level 70.88; the
  // largest kept streams are homer's and fandisk's 160-base 5-level tries
  // (161794 vertices).
  size_t max_finer_output_vertices = size_t{1} << 18;
  // Last, when the kept stream does not reach enough_psnr within
  // score_max_bpv (draco-cl7 reaches 75 dB at 9.5-17.6 bpv on the
  // development set), the kept base and levels once more with
  // BaseDomainOptions::area_cap = retry_area_cap (when the domain has no cap
  // of its own), kept if it scores better; 0: no retry. Homer 160 base
  // vertices at 5 levels: cap 4 raises the floor 79.4 -> 80.1 dB, 75 dB at
  // 17.8 -> 15.3 bpv (draco-cl7 16.2), BD-rate -57.8 -> -58.9 %, score
  // 65.23 -> 66.03: smaller than draco-cl7 at every PSNR from 50 to 75 dB.
  // Measured (session 11, nmc bench
  // --base-search-steps 0, BD-rate vs draco-cl7 / floor / score over 2-16
  // bpv with the bench's metro): homer 80 base vertices at 5 levels -58.4 %
  // / 75.5 dB / 64.72 -> cap 4 -62.7 % / 76.4 dB / 66.16 (21.9 bpv at 75 dB
  // against 34.5); elephant 192 at 4 levels -37.0 -> -35.0 %, score 59.07 ->
  // 58.42; femur 108 at 4 levels -59.3 % -> -52.0 % (cap 4), -55.4 % (2),
  // -57.3 % (16), scores 59.81 -> 57.8, 56.7, 59.1; knot1 40 at 4 levels:
  // the same base. The score ranks the capped tries as the BD-rate does.
  double retry_area_cap = 4;
  // Then, under the same condition, the kept base and levels once more with
  // base edge splits (NormalRemeshOptions::base_split enabled, chord measure,
  // when the options do not split already), kept if it scores better. Where
  // no base face is crowded the pass adds nothing: the same stream, the same
  // score, not kept. Off by default (nmc encode/bench --base-split-retry):
  // measured (session 15, nmc bench --no-meshopt --draco-levels 7, base
  // 29571e0 vs on, docs/benchmark/split-retry.md) it is kept on femur only
  // (108 -> 162 base vertices at 4 levels, score 60.20 -> 60.50, floor 65.0
  // -> 68.6 dB, 65 dB at 26.1 -> 10.3 bpv, draco-cl7 12.7), but femur's
  // BD-rate vs draco-cl7 goes -59.2 -> -54.7 % (its curve now reaches 67 dB,
  // where the overlap with draco-cl7 costs more), so the dev set's average
  // -60.69 -> -60.11 %; tried and not kept on knot1, homer, elephant (the
  // same bytes, +5 to +23 CPU s); camel, armadillo, bunny00, fandisk reach
  // 75 dB within 16 bpv and do not try it.
  bool retry_base_split = false;
  // Candidates are measured only up to the first plane past score_max_bpv
  // (and at their last plane); the kept one is then measured in full. The
  // score and the file are the same either way (test_base_search); true
  // measures every plane of every candidate.
  bool measure_all_planes = false;
  // The candidates' base domains come from one simplification
  // (build_base_domains) instead of one each; the same domains either way.
  bool share_simplification = true;
};

// One base size the encoder tried.
struct BaseCandidate {
  size_t requested = 0;      // BaseDomainOptions::base_vertices (0: automatic)
  int levels = 0;            // quadrisection levels of the attempt
  size_t base_vertices = 0;  // what the remesher made
  double area_cap = 0;       // BaseDomainOptions::area_cap of the attempt
  bool base_split = false;   // NormalRemeshOptions::base_split.enabled of the attempt
  bool ok = false;           // remeshed and coded
  double full_psnr = 0;      // PSNR of the full stream (the rd metric), when ok
  double score = 0;          // rd_window_score, when ok
  double seconds = 0;
  // (stream bytes, PSNR) of the planes measured, when ok: all for the kept
  // attempt; for the others those the score reads (up to the first plane past
  // score_max_bpv) and the last.
  std::vector<std::pair<uint64_t, double>> plane_psnr;
  bool kept = false;         // the attempt the encoder wrote
};

// The encoder's base options: BaseDomainOptions with the automatic size not
// grown by deviation (automatic_max_deviation 0): the base search starts from
// max(40, V/250) and measures rate–distortion itself. Its candidates are the
// eager heap's, unchecked (lazy_legality off, clean_fallback 0). Measured
// with lazy legality and the checks (session 21, nmc bench, 8 meshes):
// average BD-rate against draco-cl7 -60.7 -> -61.3 %, elephant -37.6 ->
// -42.1 %, encode CPU lower on 7 of 8 (homer 55.0 -> 18.6 s), but remesher
// floors lower on 6 (homer 80.1 -> 76.1 dB, elephant 78.1 -> 73.3 dB, so
// no 75 dB point) and homer no longer smaller than draco-cl7 at 75 dB
// (5 -> 4 of 8 meshes smaller from 50 to 75 dB).
inline BaseDomainOptions encoder_domain_defaults() {
  BaseDomainOptions o;
  o.automatic_max_deviation = 0;
  o.lazy_legality = false;
  o.clean_fallback = 0;
  return o;
}

struct EncodeMeshOptions {
  int levels = 4;                  // quadrisection levels (ignored for a recognised semi-regular input)
  BaseDomainOptions domain = encoder_domain_defaults();  // base size etc. (base_vertices > 0: that size, no search)
  BaseSearchOptions base_search;   // when domain.base_vertices == 0 and the input is remeshed
  // κ schedule, base_bits (also the header's position grid). The encoder
  // refines adaptively with a tolerance of 1e-4 of the diagonal (about 80 dB;
  // `nmc remesh` stays uniform): details the codec would spend late bit-planes
  // on are not made. Measured (session 6, nmc bench): fandisk at 5 levels
  // BD-rate vs Draco -43.2 -> -44.7 %, bpv at 70 dB 6.23 -> 6.04; at 4 levels
  // knot1, camel, homer, femur, elephant unchanged to 0.02 %, armadillo at
  // 75 dB +0.6 % bpv.
  //
  // The encoder also fits the finest level in the least-squares sense
  // (FinestFitOptions; `nmc remesh` leaves it interpolating unless asked).
  // Measured (session 10, nmc bench --base-search-steps 0 on fandisk, knot1,
  // homer, femur): remesh floor +1.3 to +2.6 dB, PSNR at equal rate within
  // 0.05 dB below 3 bpv and up to +2.4 dB above; with --base-vertices 160
  // floor +1.2 to +1.7 dB, knot1 at 75 dB 28.5 -> 25.7 bpv. It fits the two
  // finest levels jointly (FinestFitOptions::levels = 2). Measured (session 13,
  // nmc bench --base-search-steps 0, development set, finest only -> two
  // levels): floor +0.3 to +1.7 dB on every mesh (knot1 72.27 -> 73.01, femur
  // 64.77 -> 65.03, elephant 61.70 -> 62.50); bpv at 60 dB equal or lower on
  // all eight (fandisk 3.46 -> 2.66, elephant 9.57 -> 8.95). Only on tries
  // of at most 4 levels (FinestFitOptions::joint_max_levels): with the
  // search's own bases the 5-level streams got larger at high rates.
  //
  // The finest-level line fallback (NormalRemeshOptions::finest_line_tolerance,
  // off by default) stays off here too: it makes a few more finest vertices
  // normal, but the coder gains nothing from them (session 12, nmc bench
  // --base-search-steps 0: BD-rate knot1 -58.11 -> -58.11 %, femur -59.26 ->
  // -59.21 %, elephant -32.72 -> -32.53 %).
  NormalRemeshOptions remesh = [] {
    NormalRemeshOptions r;
    r.adaptive_tolerance = 1e-4;
    r.finest_fit.enabled = true;
    r.finest_fit.outer_iterations = 2;  // the remesher's default is 1, for its speed
    r.finest_fit.levels = 2;
    r.finest_fit.joint_max_levels = 4;
    r.finest_line_tolerance = 0;
    // The finest-level untangling (NormalRemeshOptions::finest_untangle,
    // the remesher's default of session 16) stays off here: the coder gains
    // at most 0.3 points of BD-rate and femur's stream loses its floor by
    // 0.05 dB. Measured (session 17, nmc bench --meshes
    // knot1,femur,elephant,camel --no-meshopt --draco-levels 7, the same
    // binary with sweeps 0 -> 4 and the remesher's other untangle defaults):
    // BD-rate vs draco-cl7 knot1 -55.87 -> -55.87 % (same stream), femur
    // -59.22 -> -59.28 % (floor 65.03 -> 64.98 dB, so no 65 dB point),
    // elephant -37.63 -> -37.64 %, camel -52.39 -> -52.71 % (70 dB at 4.72
    // -> 4.35 bpv); median encode s femur +19 %, elephant +17 % (both runs
    // side by side under load 4-7, noisy).
    r.finest_untangle.sweeps = 0;
    return r;
  }();
  ZerotreeOptions coder;           // planes, γ, tangential
  bool semi_regular = false;       // the input is already a normal mesh in canonical order
  bool rd_table = true;            // measure each bit-plane, store the table in the header
  // Drop the trailing bit-planes that no longer bring the decoded mesh closer
  // to the input (they refine the remesh below its own distance to the input):
  // the stream ends at the first plane within trim_tolerance_db of the best.
  bool trim_planes = true;
  double trim_tolerance_db = 0.02;
  uint64_t target_bytes = 0;       // cut the stream to at most this many bytes (0: all)
  double target_bpv = 0;           // ... or to this many bits per input vertex
  double target_psnr = 0;          // ... or where it first reaches this PSNR (dB) against the input
  size_t max_input_vertices = 5000000;  // refuse larger inputs (kLimitExceeded) instead of exhausting memory
  MetroOptions rd_metro = rd_table_metro_options();
};

struct EncodeMeshResult {
  std::vector<uint8_t> file;
  EncodedStream stream;
  TriMesh normal_mesh;             // the finest level before quantization (the remesher's own floor)
  bool remeshed_input = false;     // true: the input was taken as a normal mesh
  int levels = 0;
  size_t base_vertices = 0, base_faces = 0, output_vertices = 0;
  size_t non_normal_vertices = 0, flipped_faces = 0;
  std::vector<std::pair<std::string, double>> stage_seconds;  // remesher stages
  std::vector<std::pair<uint64_t, double>> plane_psnr;        // (chunk bytes at plane end, PSNR), kept planes
  size_t trimmed_planes = 0;                                  // planes dropped by trim_planes
  std::vector<BaseCandidate> base_candidates;                 // in the order tried; empty: one fixed base
  double remesh_seconds = 0, code_seconds = 0, rd_seconds = 0, seconds = 0;
};

// Precondition: `input` is a validated closed manifold (validate_closed_manifold).
// Errors: kLimitExceeded for inputs above max_input_vertices, kInvalidArgument
// when the remesher or the coder cannot handle the input (message says why).
StatusOr<EncodeMeshResult> encode_mesh(const TriMesh& input, const EncodeMeshOptions& options = {});

}  // namespace nmc
