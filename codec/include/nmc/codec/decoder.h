// nmc/codec/decoder.h — the streaming .nmc decoder (nmc_decoder: no OpenMesh,
// no Eigen). Feed bytes as they arrive, in pieces of any size down to one
// byte; ask for the best mesh for the bytes so far at any time.
//
// An explicit state machine over the container reader (format/container.h):
// bytes are parsed once, never re-parsed, and coefficient bits are decoded as
// soon as they are determined by the bytes received (zerotree.h). "Need more
// input" is not an error; finish() on a short stream reports kTruncated and
// keeps the best mesh so far.
//
// Safe on untrusted input: every count is checked against DecodeLimits before
// anything is allocated, and memory is bounded by the output the limits allow.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "nmc/codec/hierarchy.h"
#include "nmc/codec/mesh.h"
#include "nmc/codec/zerotree.h"
#include "nmc/format/container.h"

namespace nmc {

// 1 + the highest level with a non-zero detail (0 if none): the levels that
// carry information.
int levels_with_data(const std::vector<std::vector<Vec3>>& details);

struct DecoderOptions {
  DecodeLimits limits;
  // Output level: -1 = automatic (the levels that carry information at the
  // current prefix plus one level of Butterfly subdivision, so 200 bytes never
  // give a million triangles); otherwise that level, clamped to the stream's L.
  int force_level = -1;
  // Largest output face count (0 = none): the level is lowered until it fits.
  uint64_t max_output_faces = 0;
  // On a corrupt chunk, keep decoding results up to the last verified chunk
  // instead of failing (the error is still reported by finish()).
  bool salvage = false;
};

enum class DecodeEvent : int {
  kHeader = 1,        // header() is valid
  kBaseMesh = 2,      // the base mesh is decoded: current_mesh() is level 0
  kPlaneComplete = 3, // one more coefficient bit-plane is complete
  kEnd = 4,           // the whole stream is decoded
};
const char* decode_event_name(DecodeEvent e);

class StreamDecoder {
 public:
  explicit StreamDecoder(const DecoderOptions& options = DecoderOptions());
  StreamDecoder(StreamDecoder&&) noexcept;
  StreamDecoder& operator=(StreamDecoder&&) noexcept;
  ~StreamDecoder();

  // Consumes the bytes and decodes as far as they allow. kOk (including "need
  // more input"), or a fatal error (sticky). In salvage mode a corrupt chunk
  // stops decoding but feed() returns kOk; finish() reports it.
  Status feed(const uint8_t* data, size_t size);
  // No more input: kOk if the stream was complete, kTruncated (with the best
  // mesh so far still available) if it ended early, or the error.
  Status finish();

  // Events in order since the last call (each reported once).
  bool next_event(DecodeEvent* event);

  bool has_header() const;
  const FileHeader& header() const;
  bool has_mesh() const;          // true once the base mesh is decoded
  int planes_done() const;        // complete bit-planes
  int plane_count() const;        // bit-planes in the stream (0 before the header)
  int output_level() const;       // level current_mesh() returns now
  uint64_t bytes_consumed() const;
  // The best mesh for the bytes so far at output_level() (empty before the
  // base mesh). Deterministic: depends only on the bytes fed, not on how they
  // were split.
  TriMesh current_mesh() const;
  // The same at an explicit level (clamped to [0, L]).
  TriMesh mesh_at_level(int level) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// One-shot decode of a whole buffer or a prefix of it.
struct DecodeResult {
  TriMesh mesh;
  Status stream_status;  // kOk, or kTruncated (the mesh is still the best for the prefix)
  FileHeader header;
  int level = 0;
  int planes_done = 0, plane_count = 0;
};
// Fails (no mesh) on invalid data, or when the prefix ends before the base mesh.
StatusOr<DecodeResult> decode_buffer(const uint8_t* data, size_t size, const DecoderOptions& options = DecoderOptions());

}  // namespace nmc
