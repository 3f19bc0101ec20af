// The .nmc container (spec/01-container.md): magic, format version, flags,
// one checksummed head block (the header fields, then the table of contents),
// then the chunks in TOC order, each preceded by the XXH32 of its payload. An incremental reader (explicit state
// machine, after zstd's ZSTD_dStage and libjxl's event API), a one-shot parser
// and a writer.
//
// Safe on untrusted input: every count is checked against the bytes it needs
// and against DecodeLimits before anything is allocated; memory held by the
// reader is bounded by the header + TOC + the current chunk.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "nmc/format/byte_io.h"
#include "nmc/format/status.h"

namespace nmc {

// 0x8B (not ASCII, not a valid UTF-8 lead byte sequence), "NMC", CR LF, ^Z, LF:
// PNG's trick, so text-mode transfers and `cat`-to-terminal damage is detected.
inline constexpr std::array<uint8_t, 8> kMagic = {0x8B, 'N', 'M', 'C', 0x0D, 0x0A, 0x1A, 0x0A};
// The container format version (independent of the library version). While
// the major is 0 the format is unstable: a decoder accepts exactly this pair.
inline constexpr uint8_t kFormatMajor = 0;
inline constexpr uint8_t kFormatMinor = 4;  // 0.4: the tangential weight of spec/04 part 0.5 (0.3: the lean container)

// Chunk types. On-disk values: never renumber, never reuse.
enum class ChunkType : uint8_t {
  kReserved = 0,   // invalid on disk
  kBaseMesh = 1,   // codec/base_mesh.h; exactly one, before every bit-plane chunk
  kBitPlane = 2,   // one coefficient bit-plane (spec/04); k-th such chunk = plane k
  kMetadata = 3,   // informative key/value bytes; decoders may ignore
  kRdTable = 4,    // the rate–distortion table (FileHeader::rd_table), written last
  // 5..255: unknown to this version; a decoder skips them by size.
};
const char* chunk_type_name(ChunkType type);  // "base mesh", "bit-plane", ..., "unknown"

// TOC chunk flags. On-disk bits: never renumber. All others are reserved.
// kChunkFlagPartial, allowed on bit-plane chunks only: the encoder cut the
// plane to meet a byte budget, so its tail is absent by design; a decoder
// feeds it but never ends the plane, and it must be the last bit-plane chunk.
inline constexpr uint8_t kChunkFlagPartial = 0x01;

// Every chunk starts with the XXH32 of its payload (u32), then the payload:
// the checksum of chunk k is paid by a prefix only once chunk k is in it.
inline constexpr uint64_t kChunkChecksumSize = 4;

// The header stores the bounding box in binary32 (spec/01 §4): the encoder
// rounds each coordinate outward with these and derives its grid from the
// result, so encoder and decoder use the same box. Finite doubles beyond the
// binary32 range become ±infinity (which the writer rejects).
double round_down_f32(double v);
double round_up_f32(double v);

// Resource limits a decoder enforces before allocating. Defaults are well
// above the minimums spec/01 §7 requires every decoder to support.
struct DecodeLimits {
  uint64_t max_file_bytes = uint64_t(1) << 32;      // 4 GiB: header + TOC + all chunks
  uint32_t max_header_bytes = 1u << 16;             // 64 KiB head body (header fields + TOC)
  uint32_t max_chunk_count = 1u << 12;              // 4096 TOC entries
  uint64_t max_chunk_bytes = uint64_t(1) << 30;     // 1 GiB per chunk
  uint32_t max_base_vertices = 1u << 20;            // V0 (base mesh chunk)
  uint32_t max_levels = 10;                         // L
  uint64_t max_output_vertices = uint64_t(1) << 26; // V_L, checked by the codec
  uint32_t max_valence = 32;                        // base-mesh vertex valence (≤ kMaxValence)
};

// One point of the rate–distortion table (informative): the file prefix that
// ends with chunk `chunk` (toc[chunk].offset + toc[chunk].size) decodes to
// `psnr_centi_db` hundredths of a dB as measured by the encoder. On disk a
// point names its chunk (spec/01 §5.4); in memory the writer takes
// `chunk_bytes`, the payload bytes of chunks 0..chunk (checksums not counted:
// the sum of the encoder's base and plane sizes), which must be reached
// exactly by a base mesh or bit-plane chunk (the first one, after a chunk of
// 0 bytes); the reader fills both.
struct RdPoint {
  uint64_t chunk_bytes = 0;
  uint32_t psnr_centi_db = 0;
  uint32_t chunk = 0;  // derived when read: the index of the chunk it ends with (the writer ignores it)
  bool operator==(const RdPoint& o) const { return chunk_bytes == o.chunk_bytes && psnr_centi_db == o.psnr_centi_db; }
};

// The header (spec/01 §4). Fields the container does not interpret
// (predictor_id, normal_id, coder_params) are validated by the codec.
struct FileHeader {
  uint8_t format_major = kFormatMajor;  // as read; the writer always writes the current version
  uint8_t format_minor = kFormatMinor;
  uint64_t input_vertex_count = 0;      // vertices of the encoder's input (for bits per input vertex)
  uint64_t input_face_count = 0;
  std::array<double, 3> box_min{};      // input bounding box, binary32 values; finite, min ≤ max, largest side > 0
  std::array<double, 3> box_max{};
  uint8_t levels = 0;                   // L, 0..31 on disk, ≤ DecodeLimits::max_levels
  uint8_t position_bits = 12;           // B, 1..31: base-mesh grid bits (codec/base_mesh.h)
  uint8_t predictor_id = 0;             // spec/03 enum, 0..7 on disk
  uint8_t normal_id = 0;                // spec/03 enum, 0..7 on disk
  std::vector<uint8_t> coder_params;    // opaque, defined by spec/04 (≤ max_header_bytes)
  std::vector<RdPoint> rd_table;        // may be empty; chunk_bytes strictly increasing, each a chunk end.
                                        // Stored in the last chunk (kRdTable): the reader fills it when
                                        // that chunk is verified, not at kHeader.
};

// A TOC entry, plus values derived while parsing (offset, ordinal).
struct ChunkInfo {
  ChunkType type = ChunkType::kReserved;  // may hold an unknown on-disk value
  uint8_t flags = 0;                      // kChunkFlagPartial on the last bit-plane only
  uint64_t size = 0;                      // payload bytes
  uint32_t checksum = 0;                  // XXH32 (seed 0) of the payload; the reader knows it once
                                          // the chunk's first 4 bytes arrived
  uint64_t offset = 0;                    // derived: absolute file offset of the payload (after its checksum)
  uint32_t ordinal = 0;                   // derived: index among chunks of the same type
};
// "chunk 3 (bit-plane 2)" — used in every error that names a chunk.
std::string describe_chunk(const std::vector<ChunkInfo>& toc, size_t index);

// XXH32 with seed 0 (checksum.cpp wraps Debian's libxxhash).
uint32_t checksum32(const uint8_t* data, size_t size);

// ---------------------------------------------------------------- writer

struct ChunkPayload {
  ChunkType type = ChunkType::kReserved;
  std::vector<uint8_t> bytes;
  uint8_t flags = 0;  // TOC flags (kChunkFlagPartial on a cut bit-plane)
};

// Builds a complete file. Deterministic. `chunks` must be the base mesh, then
// the bit-planes, then any other chunks (not kRdTable: a non-empty
// header.rd_table is written as the last chunk). Fails with kInvalidArgument
// when the header or chunk list breaks a format rule of spec/01 (field
// ranges, box not in binary32, chunk order, an rd point not at a chunk end);
// DecodeLimits are a decoder's choice and not applied.
StatusOr<std::vector<uint8_t>> write_container(const FileHeader& header, const std::vector<ChunkPayload>& chunks);
// Exact size write_container produces for these chunk sizes (the encode bound).
uint64_t container_size(const FileHeader& header, const std::vector<ChunkPayload>& chunks);

// ---------------------------------------------------------------- incremental reader

enum class ContainerEvent : int {
  kNone = 0,
  kHeader = 1,      // header() is valid (head checksum verified); rd_table comes with its chunk
  kToc = 2,         // toc() is valid (right after kHeader: the same block; counts and limits checked)
  kChunkBegin = 3,  // chunk_index() names the chunk now starting
  kChunkData = 4,   // new bytes of the current chunk: new_bytes(); unverified until kChunkEnd
  kChunkEnd = 5,    // chunk complete, checksum verified: chunk_bytes() holds all of it
                    // (after a kRdTable chunk: header().rd_table is filled)
  kEnd = 6,         // every chunk in the TOC is complete; call finish() to reject trailing bytes
};
const char* container_event_name(ContainerEvent e);

struct ContainerReaderOptions {
  bool verify_checksums = true;  // false: chunk checksum mismatches are ignored (salvage tools only;
                                 // the head checksum is always verified)
};

// Usage:
//   ContainerReader r(limits);
//   while (have input) {
//     NMC_RETURN_IF_ERROR(r.feed(buf, n));
//     for (;;) {
//       ContainerEvent ev; Status s = r.next(&ev);
//       if (s.code() == StatusCode::kNeedMoreInput) break;
//       if (!s.is_ok()) return s;   // kCorrupt names the chunk; earlier events stand
//       handle(ev);                 // kEnd is the last event: stop calling next()
//     }
//   }
//   Status end = r.finish();  // kOk, kTruncated ("in chunk 4 (bit-plane 3): 12 of 900 bytes"), kCorrupt
//
// Determinism: for any split of the input into feed() calls, the sequence of
// events other than kChunkData is identical, and the concatenation of the
// new_bytes() of each chunk is identical. Errors are sticky.
// Thread safety: one reader per thread. Safe on untrusted input.
class ContainerReader {
 public:
  explicit ContainerReader(const DecodeLimits& limits = DecodeLimits(),
                           const ContainerReaderOptions& options = ContainerReaderOptions());

  // Copies the bytes (only what the current stage still needs is kept).
  // Fails with kLimitExceeded past max_file_bytes, kInvalidArgument after
  // close(), or the sticky error.
  Status feed(const uint8_t* data, size_t size);
  // No more input will come: next() then returns kTruncated instead of kNeedMoreInput.
  void close();
  // Advances to the next event. kOk with *event set; kNeedMoreInput (not an
  // error) when the bytes so far produce no further event; kTruncated after
  // close(); otherwise a fatal, sticky error. After kEnd, a further call
  // returns kCorrupt if any byte follows the last chunk, else kNeedMoreInput
  // (still open) or kOk with kEnd again (closed).
  Status next(ContainerEvent* event);
  // close(), then drains events (discarding them) and returns the final
  // status: kOk only if every chunk is complete and no byte follows.
  Status finish();

  const FileHeader& header() const { return header_; }    // after kHeader
  const std::vector<ChunkInfo>& toc() const { return toc_; }  // after kToc
  size_t chunk_index() const { return chunk_; }            // kChunkBegin..kChunkEnd
  // All bytes of the current chunk received so far (contiguous). Valid until
  // the next call to feed() or next().
  ByteSpan chunk_bytes() const { return {chunk_buf_.data(), chunk_buf_.size()}; }
  // The bytes a kChunkData event announced (a suffix of chunk_bytes()).
  ByteSpan new_bytes() const { return {chunk_buf_.data() + new_from_, chunk_buf_.size() - new_from_}; }
  size_t complete_chunks() const { return complete_; }     // verified chunks so far
  uint64_t chunk_area_offset() const { return chunk_area_offset_; }  // after kToc
  uint64_t bytes_fed() const { return fed_; }

 private:
  enum class Stage { kPreamble, kHeadSize, kHeadBody, kTocEvent, kChunkBegin, kChunkChecksum, kChunkBody, kEnd, kFailed };
  Status fail(Status s);
  Status step(ContainerEvent* event);  // one transition; kNeedMoreInput if blocked
  size_t available() const { return in_.size() - in_pos_; }
  const uint8_t* avail_data() const { return in_.data() + in_pos_; }
  void consume(size_t n);

  DecodeLimits limits_;
  ContainerReaderOptions options_;
  Stage stage_ = Stage::kPreamble;
  Status error_;
  bool closed_ = false;
  uint64_t fed_ = 0;
  uint64_t consumed_ = 0;                  // absolute file offset of in_[in_pos_]
  std::vector<uint8_t> in_;                // unconsumed input (compacted lazily)
  size_t in_pos_ = 0;
  std::vector<uint8_t> prefix_;            // preamble + head-size varint + head body, for its checksum
  uint64_t block_size_ = 0;                // head body size being awaited
  FileHeader header_;
  std::vector<ChunkInfo> toc_;
  uint64_t chunk_area_offset_ = 0;
  size_t chunk_ = 0;
  size_t next_chunk_ = 0;
  bool end_emitted_ = false;
  std::vector<uint8_t> chunk_buf_;
  size_t new_from_ = 0;
  size_t complete_ = 0;
};

// ---------------------------------------------------------------- one-shot parser

struct ParsedContainer {
  FileHeader header;                 // valid if have_header (rd_table: if its chunk is complete)
  bool have_header = false;
  std::vector<ChunkInfo> toc;        // valid if have_toc
  bool have_toc = false;
  uint64_t chunk_area_offset = 0;
  std::vector<ByteSpan> chunks;      // the complete, verified chunks, in TOC order (views into the input)
};

// Parses a whole buffer (a ContainerReader fed everything, then closed).
// Returns kOk only for a complete, valid file with no trailing bytes. On any
// error, *out still holds everything complete before it (header, TOC, the
// verified chunks before a corrupt or truncated one), so a decoder can keep
// the valid prefix. Safe on untrusted input.
Status parse_container(const uint8_t* data, size_t size, const DecodeLimits& limits, ParsedContainer* out,
                       const ContainerReaderOptions& options = ContainerReaderOptions());

}  // namespace nmc
