// Peer codecs of the rate–distortion benchmark (issue 7), run in-process:
// Draco (google/draco, positions only, quantization bits × compression level)
// and meshoptimizer (zeux/meshoptimizer: quantized positions through its
// vertex and index codecs, optionally followed by zstd). Each point of a
// curve is one encode + decode with its size, decoded mesh and times.
// Only the nmc tool links Draco, meshoptimizer and zstd through this file's
// implementation; no library does.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc::bench {

// One rate–distortion point of one codec: what the codec produced.
struct CodecPoint {
  std::string codec;    // e.g. "draco-cl7", "meshopt+zstd", "nmc"
  std::string setting;  // e.g. "q=11", "prefix=12345"
  size_t bytes = 0;     // whole compressed file, connectivity included
  TriMesh decoded;
  double encode_s = 0, decode_s = 0;  // wall-clock seconds (best of PeerOptions::timing_repeats)
};

struct PeerOptions {
  std::vector<int> draco_bits = {6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};  // position quantization (-qp)
  std::vector<int> draco_levels = {7, 10};                                 // compression level (-cl); speed = 10 − level
  std::vector<int> meshopt_bits = {6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};  // position bits on the bbox grid
  bool meshopt_raw = true;   // the "meshopt" codec: vertex + index codec output as is
  bool meshopt_zstd = true;  // the "meshopt+zstd" codec: the same bytes through zstd
  int zstd_level = 19;
  int timing_repeats = 3;    // times are the minimum over this many encode/decode runs
};

// Draco, positions only: quantization_bits on Draco's own grid (bounding-box
// minimum, largest side), compression level 0–10. Throws std::runtime_error
// if Draco fails.
CodecPoint draco_point(const TriMesh& mesh, int quantization_bits, int level, int timing_repeats = 1);

// meshoptimizer as a user would run it: optimizeVertexCache and
// optimizeVertexFetch, positions quantized to `bits` (≤ 16) per coordinate on
// a cubic grid over the bounding box (origin at the minimum, step = largest
// side / (2^bits − 1), as Draco does), stored as 4 × uint16 per vertex, then
// meshopt_encodeVertexBuffer + meshopt_encodeIndexBuffer; with_zstd
// compresses the result with zstd. The byte count includes a 28-byte header
// (vertex, index and stream byte counts, grid origin and step as float32). Throws std::runtime_error on failure.
CodecPoint meshopt_point(const TriMesh& mesh, int bits, bool with_zstd, int zstd_level = 19,
                         int timing_repeats = 1);

// One point to compute: the codec and setting names are known before it runs,
// so a progress display can count them.
struct PeerJob {
  std::string codec, setting;
  std::function<CodecPoint(const TriMesh&)> run;
};
std::vector<PeerJob> peer_jobs(const PeerOptions& options = {});

}  // namespace nmc::bench
