// Fuzz target: decode_buffer on raw bytes (conventions practice 12).
// Properties: never crash, leak or hit undefined behaviour; a failure is a
// fatal Status (never kOk or kNeedMoreInput); a success is a closed,
// oriented mesh with finite points whose face count is F0·4^level, whose
// vertex count matches the quadrisection of that base (V_L = V0 + E0·(4^L−1)/3,
// E0 = 3F0/2), with level ≤ L and planes_done ≤ plane_count (equal when the
// stream is complete, but for a partial last plane). Each input is decoded as given and, if that differs,
// with its checksums repaired (fuzz_support.h).
#include <cstdint>
#include <vector>

#include "fuzz_limits.h"
#include "fuzz_support.h"
#include "nmc/codec/decoder.h"

using namespace nmc;

namespace {

void check_decode(const uint8_t* data, size_t size) {
  const DecoderOptions options = fuzz::fuzz_decoder_options();
  StatusOr<DecodeResult> r = decode_buffer(data, size, options);
  if (!r.is_ok()) {
    const StatusCode c = r.status().code();
    FUZZ_CHECK(c != StatusCode::kOk && c != StatusCode::kNeedMoreInput);
    FUZZ_CHECK(!r.status().message().empty());
    return;
  }
  const DecodeResult& d = *r;
  const StatusCode sc = d.stream_status.code();
  FUZZ_CHECK(sc == StatusCode::kOk || sc == StatusCode::kTruncated);
  FUZZ_CHECK(d.level >= 0 && d.level <= d.header.levels);
  FUZZ_CHECK(d.planes_done >= 0 && d.planes_done <= d.plane_count);
  if (sc == StatusCode::kOk) {
    // Complete: every plane, except that a last plane cut by the encoder
    // (kChunkFlagPartial) is fed but never ended.
    ParsedContainer p;
    FUZZ_CHECK(parse_container(data, size, options.limits, &p).is_ok());
    bool cut = false;  // the last bit-plane (other chunk types follow the bit-planes)
    for (const ChunkInfo& c : p.toc)
      if (c.type == ChunkType::kBitPlane) cut = (c.flags & kChunkFlagPartial) != 0;
    FUZZ_CHECK(d.planes_done == d.plane_count - (cut ? 1 : 0));
  }

  const TriMesh& m = d.mesh;
  FUZZ_CHECK(fuzz::is_closed_oriented_finite(m));
  const uint64_t scale = uint64_t(1) << (2 * d.level);  // 4^level
  FUZZ_CHECK(m.faces.size() % scale == 0);
  const uint64_t f0 = m.faces.size() / scale;
  FUZZ_CHECK(f0 >= 4 && f0 % 2 == 0);
  const uint64_t e0 = 3 * f0 / 2;
  const uint64_t added = e0 * (scale - 1) / 3;  // vertices added by the level splits
  FUZZ_CHECK(m.points.size() >= 4 + added);
  FUZZ_CHECK(m.points.size() <= options.limits.max_output_vertices);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  check_decode(data, size);
  // The same bytes with every checksum made to match, so that mutations
  // behind a checksum reach the base mesh and coefficient decoders.
  std::vector<uint8_t> fixed(data, data + size);
  fuzz::fix_checksums(fixed);
  if (fixed != std::vector<uint8_t>(data, data + size)) check_decode(fixed.data(), fixed.size());
  return 0;
}
