// Fuzz target: the streaming decoder fed in pieces whose sizes come from the
// input's tail (after zstd's stream_decompress.c and libjxl's fuzzing doc).
// Layout: the last byte n gives n % 16 piece-size bytes just before it; the
// stream is everything before those, with its checksums repaired. Piece i has size
// 1 + (size_byte[i % k] ^ 2) (pieces of 1 byte appear often; k = 0 feeds the
// stream in 1-byte pieces).
// Property: the result is identical to decode_buffer on the same bytes — same
// success or failure and status code, and on success the same stream status,
// level, planes, and the same mesh bit for bit — and events come in order.
#include <cstdint>
#include <cstring>
#include <vector>

#include "fuzz_limits.h"
#include "fuzz_support.h"
#include "nmc/codec/decoder.h"

using namespace nmc;

namespace {

bool same_mesh(const TriMesh& a, const TriMesh& b) {
  return a.faces == b.faces && a.points.size() == b.points.size() &&
         (a.points.empty() || std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(Vec3)) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const size_t k = std::min<size_t>(data[size - 1] % 16, size - 1);
  const uint8_t* sizes = data + size - 1 - k;
  const size_t stream_size = size - 1 - k;
  // The stream in its own exact-size allocation, so reads past it are caught.
  std::vector<uint8_t> stream(data, data + stream_size);
  // Checksums repaired, so mutations reach the decoders behind them (the
  // checksum checks themselves are fuzzed by decode_fuzzer).
  fuzz::fix_checksums(stream);

  const DecoderOptions options = fuzz::fuzz_decoder_options();
  StreamDecoder dec(options);
  Status fed = Status::ok();
  int last_event = 0;
  size_t pos = 0;
  for (size_t i = 0; pos < stream_size && fed.is_ok(); ++i) {
    const size_t piece = k == 0 ? 1 : 1 + (sizes[i % k] ^ 2);
    const size_t n = std::min(piece, stream_size - pos);
    // Each piece in its own allocation too.
    std::vector<uint8_t> chunk(stream.begin() + pos, stream.begin() + pos + n);
    fed = dec.feed(chunk.data(), chunk.size());
    pos += n;
    DecodeEvent ev;
    bool mesh_event = false;
    while (dec.next_event(&ev)) {
      // kHeader, kBaseMesh, kPlaneComplete..., kEnd: never backwards.
      FUZZ_CHECK(static_cast<int>(ev) > last_event || (ev == DecodeEvent::kPlaneComplete && last_event == 3));
      last_event = static_cast<int>(ev);
      mesh_event |= ev == DecodeEvent::kBaseMesh || ev == DecodeEvent::kPlaneComplete;
    }
    // The mesh after each event is valid (checked per event, not per piece, to keep executions fast).
    if (fed.is_ok() && mesh_event) FUZZ_CHECK(fuzz::is_closed_oriented_finite(dec.current_mesh()));
  }
  Status end = fed.is_ok() ? dec.finish() : fed;

  StatusOr<DecodeResult> whole = decode_buffer(stream.data(), stream.size(), options);
  // decode_buffer's rule applied to the streamed decoder.
  const bool stream_ok = fed.is_ok() && dec.has_mesh() &&
                         (end.is_ok() || end.code() == StatusCode::kTruncated || options.salvage);
  FUZZ_CHECK(stream_ok == whole.is_ok());
  if (!whole.is_ok()) {
    const Status& s = fed.is_ok() ? end : fed;
    // No mesh and a clean end is reported by decode_buffer as kCorrupt.
    const StatusCode expect = (fed.is_ok() && !dec.has_mesh() && end.is_ok()) ? StatusCode::kCorrupt : s.code();
    FUZZ_CHECK(whole.status().code() == expect);
    return 0;
  }
  FUZZ_CHECK(whole->stream_status.code() == end.code());
  FUZZ_CHECK(whole->level == dec.output_level());
  FUZZ_CHECK(whole->planes_done == dec.planes_done());
  FUZZ_CHECK(whole->plane_count == dec.plane_count());
  FUZZ_CHECK(same_mesh(whole->mesh, dec.current_mesh()));
  return 0;
}
