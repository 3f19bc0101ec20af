// The .nmc container (spec/01-container.md): round trip, every prefix, byte-
// at-a-time streaming, and a table of hostile files, each with its expected
// status code (conventions practices 6, 7, 11; issue 8).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "nmc/format/byte_io.h"
#include "nmc/format/container.h"

using namespace nmc;

namespace {

using Bytes = std::vector<uint8_t>;

Bytes pattern(size_t n, uint8_t seed) {
  Bytes b(n);
  for (size_t i = 0; i < n; ++i) b[i] = static_cast<uint8_t>(seed * 31 + i * 7 + (i >> 3));
  return b;
}

FileHeader sample_header() {
  FileHeader h;
  h.input_vertex_count = 34834;
  h.input_face_count = 69664;
  h.box_min = {-1.25, -0.5, 0.0};  // binary32 values
  h.box_max = {1.0, 2.5, 0.75};
  h.levels = 4;
  h.position_bits = 14;
  h.predictor_id = 1;
  h.normal_id = 2;
  h.coder_params = {9, 8, 7, 6, 5};
  // Ends of chunks 0, 1 and 3 (payload bytes 37, 37+20, 37+20+0+300).
  h.rd_table = {{37, 2012}, {57, 3050}, {357, 4100}};
  return h;
}

std::vector<ChunkPayload> sample_chunks() {
  return {
      {ChunkType::kBaseMesh, pattern(37, 1)},
      {ChunkType::kBitPlane, pattern(20, 2)},
      {ChunkType::kBitPlane, pattern(0, 3)},  // an empty chunk is legal
      {ChunkType::kBitPlane, pattern(300, 5)},
      {static_cast<ChunkType>(77), pattern(9, 4)},  // unknown: skipped by size
      {ChunkType::kMetadata, pattern(6, 6)},
  };
}

Bytes sample_file() {
  StatusOr<Bytes> f = write_container(sample_header(), sample_chunks());
  REQUIRE(f.is_ok());
  return *f;
}

uint32_t load_u32_le(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

uint64_t zz(int64_t v) { return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63); }

// An independent serializer written from spec/01, with every field open to
// tampering. Checksums are recomputed unless told otherwise, so a test can
// reach the check it aims at.
struct RawFile {
  Bytes magic{kMagic.begin(), kMagic.end()};
  uint8_t major = kFormatMajor, minor = kFormatMinor, flags = 0;
  // Header fields of the head body.
  uint64_t vcount = 1000, face_delta = zz(1996 - 2000);
  float box[6] = {0, 0, 0, 1, 2, 3};
  uint8_t levels_predictor = 3, bits_normal = 12;
  Bytes params = {1, 2};
  int64_t params_size_override = -1;
  // TOC fields: base size, Plane_Field (2 × planes + Partial), plane sizes,
  // then the extra chunks (the rd table chunk is appended to them).
  uint64_t base_size = 12;
  std::vector<uint64_t> planes = {8, 30};
  bool partial = false;
  int64_t plane_field_override = -1;
  struct Extra {
    uint8_t type;
    uint64_t size;
  };
  std::vector<Extra> extras;
  int64_t extra_count_override = -1;
  // Rate–distortion chunk: (Rd_Chunk_Step, PSNR delta) pairs; empty: no chunk.
  std::vector<std::pair<uint64_t, int64_t>> rd = {{1, 1000}, {2, 1000}};  // chunk 0: 10 dB, chunk 2: 20 dB
  int64_t rd_count_override = -1;
  Bytes rd_extra;             // appended to the rd payload
  Bytes head_extra;           // appended to the head body
  bool head_size_override = false;
  uint64_t head_size = 0;
  std::vector<Bytes> payloads;  // per chunk; default: pattern(size); the rd chunk: its fields
  std::vector<size_t> bad_checksums;
  Bytes trailing;
  bool corrupt_head_checksum = false;

  std::vector<Extra> all_extras() const {
    std::vector<Extra> x = extras;
    if (!rd.empty() || rd_count_override >= 0) x.push_back({4, rd_payload().size()});
    return x;
  }
  size_t chunk_count() const { return 1 + planes.size() + all_extras().size(); }
  uint64_t size_of(size_t i) const {
    if (i == 0) return base_size;
    if (i <= planes.size()) return planes[i - 1];
    return all_extras()[i - 1 - planes.size()].size;
  }
  Bytes rd_payload() const {
    ByteWriter w;
    w.write_varint(rd_count_override >= 0 ? uint64_t(rd_count_override) : rd.size());
    for (auto& e : rd) {
      w.write_varint(e.first);
      w.write_varint(zz(e.second));
    }
    w.write_bytes(rd_extra);
    return w.take();
  }
  Bytes head_body() const {
    ByteWriter w;
    w.write_varint(vcount);
    w.write_varint(face_delta);
    for (float v : box) w.write_f32(v);
    w.write_u8(levels_predictor);
    w.write_u8(bits_normal);
    w.write_varint(params_size_override >= 0 ? uint64_t(params_size_override) : params.size());
    w.write_bytes(params);
    w.write_varint(base_size);
    w.write_varint(plane_field_override >= 0 ? uint64_t(plane_field_override) : 2 * planes.size() + (partial ? 1 : 0));
    for (uint64_t p : planes) w.write_varint(p);
    const std::vector<Extra> x = all_extras();
    w.write_varint(extra_count_override >= 0 ? uint64_t(extra_count_override) : x.size());
    for (const Extra& e : x) {
      w.write_u8(e.type);
      w.write_varint(e.size);
    }
    w.write_bytes(head_extra);
    return w.take();
  }
  Bytes payload(size_t i) const {
    if (i < payloads.size()) return payloads[i];
    if (i + 1 == chunk_count() && (!rd.empty() || rd_count_override >= 0)) return rd_payload();
    return pattern(static_cast<size_t>(size_of(i)), static_cast<uint8_t>(i + 1));
  }
  Bytes bytes() const {
    ByteWriter w;
    w.write_bytes(magic);
    w.write_u8(major);
    w.write_u8(minor);
    w.write_u8(flags);
    const Bytes body = head_body();
    w.write_varint(head_size_override ? head_size : body.size());
    w.write_bytes(body);
    w.write_u32(checksum32(w.bytes().data(), w.size()) ^ (corrupt_head_checksum ? 1u : 0u));
    for (size_t i = 0; i < chunk_count(); ++i) {
      const Bytes p = payload(i);
      const bool bad = std::find(bad_checksums.begin(), bad_checksums.end(), i) != bad_checksums.end();
      w.write_u32(checksum32(p.data(), p.size()) ^ (bad ? 0x100u : 0u));
      // Payloads shorter than the TOC says model a file that is too short.
      w.write_bytes(p);
    }
    w.write_bytes(trailing);
    return w.take();
  }
};

// Everything a ContainerReader reported, for comparing feeding strategies.
struct Trace {
  std::vector<ContainerEvent> events;  // without kChunkData
  std::vector<Bytes> chunk_data;       // concatenated kChunkData bytes per chunk
  std::vector<Bytes> chunk_end;        // chunk_bytes() at kChunkEnd
  StatusCode final_code = StatusCode::kOk;
  std::string final_message;
  bool operator==(const Trace& o) const {
    return events == o.events && chunk_data == o.chunk_data && chunk_end == o.chunk_end &&
           final_code == o.final_code && final_message == o.final_message;
  }
};

// Feeds `file` in pieces of the sizes `piece(i)` returns, draining events after
// each piece; closes; returns the trace and the final status.
Trace run_reader(const Bytes& file, const std::function<size_t(size_t)>& piece, const DecodeLimits& limits = {}) {
  Trace t;
  ContainerReader r(limits);
  size_t pos = 0, i = 0;
  bool failed = false;
  auto drain = [&]() {
    for (;;) {
      ContainerEvent ev;
      Status s = r.next(&ev);
      if (s.code() == StatusCode::kNeedMoreInput) return;
      if (!s) {
        t.final_code = s.code();
        t.final_message = s.message();
        failed = true;
        return;
      }
      if (ev == ContainerEvent::kChunkData) {
        const ByteSpan nb = r.new_bytes();
        REQUIRE(nb.size > 0);
        t.chunk_data.back().insert(t.chunk_data.back().end(), nb.data, nb.data + nb.size);
        continue;
      }
      t.events.push_back(ev);
      if (ev == ContainerEvent::kChunkBegin) t.chunk_data.emplace_back();
      if (ev == ContainerEvent::kChunkEnd) {
        const ByteSpan cb = r.chunk_bytes();
        t.chunk_end.emplace_back(cb.data, cb.data + cb.size);
      }
      if (ev == ContainerEvent::kEnd) return;
    }
  };
  while (pos < file.size() && !failed) {
    const size_t n = std::min(std::max<size_t>(1, piece(i++)), file.size() - pos);
    Bytes chunk(file.begin() + static_cast<std::ptrdiff_t>(pos), file.begin() + static_cast<std::ptrdiff_t>(pos + n));
    Status s = r.feed(chunk.data(), chunk.size());
    pos += n;
    if (!s) {
      t.final_code = s.code();
      t.final_message = s.message();
      return t;
    }
    drain();
  }
  if (!failed) {
    Status s = r.finish();
    t.final_code = s.code();
    t.final_message = s.message();
  }
  return t;
}

Status parse(const Bytes& file, ParsedContainer* out, const DecodeLimits& limits = {}) {
  Bytes copy = file;  // own allocation: ASan sees over-reads
  Status s = parse_container(copy.data(), copy.size(), limits, out);
  // Views must not outlive `copy`: re-point them at `file` for the caller.
  for (ByteSpan& c : out->chunks) c.data = file.data() + (c.data - copy.data());
  return s;
}

}  // namespace

TEST_CASE("spec/01: write_container output parses back to the same header and chunks", "[container]") {
  const Bytes file = sample_file();
  const std::vector<ChunkPayload> chunks = sample_chunks();
  CHECK(container_size(sample_header(), chunks) == file.size());
  CHECK(std::equal(kMagic.begin(), kMagic.end(), file.begin()));
  // The magic is not text: its first byte is not ASCII and not a UTF-8 lead byte.
  CHECK(kMagic[0] >= 0x80);
  CHECK((kMagic[0] & 0xC0) == 0x80);

  ParsedContainer p;
  REQUIRE(parse(file, &p).is_ok());
  REQUIRE(p.have_header);
  REQUIRE(p.have_toc);
  const FileHeader want = sample_header();
  CHECK(p.header.input_vertex_count == want.input_vertex_count);
  CHECK(p.header.input_face_count == want.input_face_count);
  CHECK(p.header.box_min == want.box_min);
  CHECK(p.header.box_max == want.box_max);
  CHECK(p.header.levels == want.levels);
  CHECK(p.header.position_bits == want.position_bits);
  CHECK(p.header.predictor_id == want.predictor_id);
  CHECK(p.header.normal_id == want.normal_id);
  CHECK(p.header.coder_params == want.coder_params);
  CHECK(p.header.rd_table == want.rd_table);
  REQUIRE(p.header.rd_table.size() == 3);
  CHECK(p.header.rd_table[0].chunk == 0);  // points name the chunk they end with
  CHECK(p.header.rd_table[1].chunk == 1);
  CHECK(p.header.rd_table[2].chunk == 3);
  // The chunks as given, then the rate–distortion table as the last chunk.
  REQUIRE(p.toc.size() == chunks.size() + 1);
  REQUIRE(p.chunks.size() == chunks.size() + 1);
  CHECK(p.toc.back().type == ChunkType::kRdTable);
  uint64_t offset = p.chunk_area_offset;
  for (size_t i = 0; i < p.toc.size(); ++i) {
    const Bytes payload(p.chunks[i].data, p.chunks[i].data + p.chunks[i].size);
    if (i < chunks.size()) {
      CHECK(p.toc[i].type == chunks[i].type);
      CHECK(payload == chunks[i].bytes);
    }
    CHECK(p.toc[i].size == payload.size());
    // Each payload follows its XXH32.
    CHECK(p.toc[i].offset == offset + kChunkChecksumSize);
    CHECK(p.toc[i].checksum == checksum32(payload.data(), payload.size()));
    CHECK(p.toc[i].checksum == load_u32_le(file.data() + offset));
    offset += kChunkChecksumSize + payload.size();
  }
  CHECK(offset == file.size());
  // Ordinals are derived per type: the third bit-plane chunk is plane 2.
  CHECK(p.toc[3].ordinal == 2);
  CHECK(describe_chunk(p.toc, 3) == "chunk 3 (bit-plane 2)");
  CHECK(describe_chunk(p.toc, 4) == "chunk 4 (unknown type 77)");
  CHECK(describe_chunk(p.toc, 6) == "chunk 6 (rd table)");
  // Deterministic.
  CHECK(sample_file() == file);
}

TEST_CASE("spec/01: the independent serializer and write_container agree byte for byte", "[container][golden]") {
  RawFile raw;
  raw.extras = {{3, 5}};  // a metadata chunk before the rd table
  FileHeader h;
  h.input_vertex_count = raw.vcount;
  h.input_face_count = 1996;
  h.box_min = {raw.box[0], raw.box[1], raw.box[2]};
  h.box_max = {raw.box[3], raw.box[4], raw.box[5]};
  h.levels = 3;
  h.position_bits = 12;
  h.coder_params = raw.params;
  h.rd_table = {{12, 1000}, {12 + 8 + 30, 2000}};  // chunks 0 and 2: steps 1, 2
  std::vector<ChunkPayload> chunks;
  for (size_t i = 0; i + 1 < raw.chunk_count(); ++i)
    chunks.push_back({i == 0 ? ChunkType::kBaseMesh : i <= raw.planes.size() ? ChunkType::kBitPlane : ChunkType::kMetadata,
                      raw.payload(i)});
  StatusOr<Bytes> w = write_container(h, chunks);
  REQUIRE(w.is_ok());
  CHECK(*w == raw.bytes());
  // Partial on the last plane is the low bit of Plane_Field; predictor and
  // normal ids share bytes with Levels and Position_Bits.
  raw.partial = true;
  raw.levels_predictor = 3 | 5 << 5;
  raw.bits_normal = 12 | 7 << 5;
  chunks[2].flags = kChunkFlagPartial;
  h.predictor_id = 5;
  h.normal_id = 7;
  w = write_container(h, chunks);
  REQUIRE(w.is_ok());
  CHECK(*w == raw.bytes());
}

TEST_CASE("spec/01 §8: every prefix parses to kTruncated with exactly the complete parts", "[container][hostile]") {
  const Bytes file = sample_file();
  ParsedContainer full;
  REQUIRE(parse(file, &full).is_ok());
  // File offsets where the header and TOC become complete.
  const uint64_t toc_end = full.chunk_area_offset;
  for (size_t n = 0; n <= file.size(); ++n) {
    INFO("prefix " << n << " of " << file.size());
    const Bytes prefix(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(n));
    ParsedContainer p;
    Status s = parse(prefix, &p);
    if (n == file.size()) {
      CHECK(s.is_ok());
    } else {
      CHECK(s.code() == StatusCode::kTruncated);
    }
    // The header and the TOC are one block: both or neither.
    CHECK(p.have_header == (n >= toc_end));
    CHECK(p.have_toc == (n >= toc_end));
    // The rate–distortion table comes with its chunk, the last.
    CHECK(p.header.rd_table.empty() == (n < file.size()));
    size_t complete = 0;
    for (const ChunkInfo& c : full.toc)
      if (c.offset + c.size <= n) ++complete;
    if (!p.have_toc) complete = 0;
    CHECK(p.chunks.size() == complete);
    for (size_t i = 0; i < p.chunks.size(); ++i) {
      REQUIRE(p.chunks[i].size == full.chunks[i].size);
      CHECK(std::memcmp(p.chunks[i].data, full.chunks[i].data, p.chunks[i].size) == 0);
    }
    // The same prefix on an open stream is "need more input", never an error.
    ContainerReader r;
    REQUIRE(r.feed(prefix.data(), prefix.size()).is_ok());
    Status last;
    for (int guard = 0; guard < 1000; ++guard) {
      ContainerEvent ev;
      last = r.next(&ev);
      if (!last || ev == ContainerEvent::kEnd) break;
    }
    if (n < file.size()) CHECK(last.code() == StatusCode::kNeedMoreInput);
  }
}

TEST_CASE("spec/01 §8: one byte at a time, random pieces and all at once give the same events", "[container]") {
  const Bytes file = sample_file();
  const Trace all = run_reader(file, [&](size_t) { return file.size(); });
  CHECK(all.final_code == StatusCode::kOk);
  // header, toc, 7 × (begin, end) (6 chunks and the rd table), end
  REQUIRE(all.events.size() == 2 + 2 * 7 + 1);
  CHECK(all.events.front() == ContainerEvent::kHeader);
  CHECK(all.events.back() == ContainerEvent::kEnd);
  CHECK(all.chunk_data == all.chunk_end);
  const Trace bytewise = run_reader(file, [](size_t) { return 1; });
  CHECK(bytewise == all);
  std::mt19937 rng(3);
  const Trace random = run_reader(file, [&](size_t) { return rng() % 23; });
  CHECK(random == all);

  // The same holds for hostile input: a corrupt chunk and trailing garbage.
  Bytes bad = file;
  ParsedContainer full;
  REQUIRE(parse(file, &full).is_ok());
  bad[static_cast<size_t>(full.toc[3].offset + 100)] ^= 0x10;  // inside the 300-byte bit-plane chunk
  const Trace bad_all = run_reader(bad, [&](size_t) { return bad.size(); });
  CHECK(bad_all.final_code == StatusCode::kCorrupt);
  CHECK(bad_all.final_message.find("chunk 3 (bit-plane 2)") != std::string::npos);
  CHECK(run_reader(bad, [](size_t) { return 1; }) == bad_all);
  Bytes trailing = file;
  trailing.push_back(0);
  const Trace tr_all = run_reader(trailing, [&](size_t) { return trailing.size(); });
  CHECK(tr_all.final_code == StatusCode::kCorrupt);
  CHECK(run_reader(trailing, [](size_t) { return 1; }) == tr_all);
}

TEST_CASE("spec/01 §8: kNeedMoreInput until close(), then kTruncated naming the chunk", "[container]") {
  const Bytes file = sample_file();
  ParsedContainer full;
  REQUIRE(parse(file, &full).is_ok());
  const uint64_t cut = full.toc[3].offset + 10;  // 10 bytes into chunk 3
  ContainerReader r;
  REQUIRE(r.feed(file.data(), static_cast<size_t>(cut)).is_ok());
  ContainerEvent ev;
  Status s;
  size_t ends = 0;
  while ((s = r.next(&ev)).is_ok())
    if (ev == ContainerEvent::kChunkEnd) ++ends;
  CHECK(s.code() == StatusCode::kNeedMoreInput);
  CHECK(ends == 3);
  CHECK(r.complete_chunks() == 3);
  CHECK(r.chunk_index() == 3);
  CHECK(r.chunk_bytes().size == 10);  // partial chunk bytes are available
  CHECK(r.toc()[3].checksum == full.toc[3].checksum);  // read with the chunk's first 4 bytes
  Status f = r.finish();
  CHECK(f.code() == StatusCode::kTruncated);
  CHECK(f.message().find("chunk 3 (bit-plane 2): 10 of 300 bytes") != std::string::npos);
  // Errors are sticky; feeding after close is a caller error.
  CHECK(r.next(&ev).code() == StatusCode::kTruncated);
  // Cut inside a chunk's checksum: the message says so.
  ContainerReader r2;
  REQUIRE(r2.feed(file.data(), static_cast<size_t>(full.toc[3].offset - 2)).is_ok());
  Status f2 = r2.finish();
  CHECK(f2.code() == StatusCode::kTruncated);
  CHECK(f2.message().find("checksum of chunk 3 (bit-plane 2)") != std::string::npos);
}

TEST_CASE("spec/01: a corrupt chunk is named; the verified chunks before it are kept", "[container][hostile]") {
  const Bytes file = sample_file();
  ParsedContainer full;
  REQUIRE(parse(file, &full).is_ok());
  for (size_t k = 0; k < full.toc.size(); ++k) {
    if (full.toc[k].size == 0) continue;
    Bytes bad = file;
    bad[static_cast<size_t>(full.toc[k].offset + full.toc[k].size / 2)] ^= 0x01;
    ParsedContainer p;
    Status s = parse(bad, &p);
    INFO(s.to_string());
    CHECK(s.code() == StatusCode::kCorrupt);
    CHECK(s.message().find(describe_chunk(full.toc, k) + ": checksum mismatch") != std::string::npos);
    CHECK(p.chunks.size() == k);
  }
}

TEST_CASE("spec/01: kChunkFlagPartial is allowed on the last bit-plane chunk only", "[container]") {
  std::vector<ChunkPayload> chunks = sample_chunks();
  chunks[3].flags = kChunkFlagPartial;  // the last bit-plane
  StatusOr<Bytes> ok = write_container(sample_header(), chunks);
  REQUIRE(ok.is_ok());
  ParsedContainer p;
  REQUIRE(parse(*ok, &p).is_ok());
  for (size_t i = 0; i < p.toc.size(); ++i) CHECK(p.toc[i].flags == (i == 3 ? kChunkFlagPartial : 0));
  chunks[3].flags = 0;
  chunks[1].flags = kChunkFlagPartial;  // a bit-plane follows it
  CHECK(write_container(sample_header(), chunks).status().code() == StatusCode::kInvalidArgument);
  chunks[1].flags = 0;
  chunks[0].flags = kChunkFlagPartial;  // not a bit-plane
  CHECK(write_container(sample_header(), chunks).status().code() == StatusCode::kInvalidArgument);
  chunks[0].flags = 0;
  chunks[5].flags = 2;  // no flags on other chunks
  CHECK(write_container(sample_header(), chunks).status().code() == StatusCode::kInvalidArgument);
}

TEST_CASE("spec/01: the writer refuses what the format cannot say", "[container]") {
  const FileHeader h = sample_header();
  auto code = [](const FileHeader& hd, const std::vector<ChunkPayload>& c) { return write_container(hd, c).status().code(); };
  CHECK(code(h, sample_chunks()) == StatusCode::kOk);
  std::vector<ChunkPayload> c = sample_chunks();
  std::swap(c[0], c[1]);  // the base mesh must come first
  CHECK(code(h, c) == StatusCode::kInvalidArgument);
  c = sample_chunks();
  std::swap(c[3], c[4]);  // a bit-plane after another type
  CHECK(code(h, c) == StatusCode::kInvalidArgument);
  c = sample_chunks();
  c.push_back({ChunkType::kRdTable, {1, 0, 0}});  // the writer makes the rd chunk
  CHECK(code(h, c) == StatusCode::kInvalidArgument);
  c = sample_chunks();
  c.push_back({ChunkType::kReserved, {}});
  CHECK(code(h, c) == StatusCode::kInvalidArgument);
  CHECK(code(h, {}) == StatusCode::kInvalidArgument);
  FileHeader b = h;
  b.box_max[1] = 2.5000001;  // not a binary32: storable_box rounds it first
  CHECK(code(b, sample_chunks()) == StatusCode::kInvalidArgument);
  b.box_max[1] = round_up_f32(2.5000001);
  CHECK(code(b, sample_chunks()) == StatusCode::kOk);
  b = h;
  b.box_max[0] = std::numeric_limits<double>::infinity();
  CHECK(code(b, sample_chunks()) == StatusCode::kInvalidArgument);
  b = h;
  b.predictor_id = 8;  // three bits on disk
  CHECK(code(b, sample_chunks()) == StatusCode::kInvalidArgument);
  b = h;
  b.levels = 32;
  CHECK(code(b, sample_chunks()) == StatusCode::kInvalidArgument);
  b = h;
  b.input_vertex_count = uint64_t(1) << 62;
  CHECK(code(b, sample_chunks()) == StatusCode::kInvalidArgument);
  // Rate–distortion points must end with a base mesh or bit-plane chunk.
  b = h;
  b.rd_table = {{36, 100}};
  CHECK(code(b, sample_chunks()) == StatusCode::kInvalidArgument);
  b.rd_table = {{57 + 300 + 9, 100}};  // the end of the unknown chunk
  CHECK(code(b, sample_chunks()) == StatusCode::kInvalidArgument);
  b.rd_table = {{57, 100}, {57, 200}};  // not increasing
  CHECK(code(b, sample_chunks()) == StatusCode::kInvalidArgument);
  // After a chunk of 0 bytes the first chunk reaching the sum is named.
  b.rd_table = {{57, 100}};
  StatusOr<Bytes> f = write_container(b, sample_chunks());
  REQUIRE(f.is_ok());
  ParsedContainer p;
  REQUIRE(parse(*f, &p).is_ok());
  REQUIRE(p.header.rd_table.size() == 1);
  CHECK(p.header.rd_table[0].chunk == 1);
  // No table: no rd chunk.
  b.rd_table.clear();
  f = write_container(b, sample_chunks());
  REQUIRE(f.is_ok());
  REQUIRE(parse(*f, &p).is_ok());
  CHECK(p.toc.size() == sample_chunks().size());
}

TEST_CASE("spec/01 §4: the box is rounded outward to binary32", "[container]") {
  for (double v : {0.1, -0.1, 1.0, -3.0, 1e-40, -1e-40, 123456.789, 0.0, 3.0e38, -3.0e38}) {
    const double lo = round_down_f32(v), hi = round_up_f32(v);
    INFO(v);
    CHECK(lo <= v);
    CHECK(hi >= v);
    CHECK(double(float(lo)) == lo);
    CHECK(double(float(hi)) == hi);
    // The nearest binary32 values: no representable value strictly between.
    if (lo != v) CHECK(double(std::nextafter(float(lo), std::numeric_limits<float>::infinity())) > v);
    if (hi != v) CHECK(double(std::nextafter(float(hi), -std::numeric_limits<float>::infinity())) < v);
    // Idempotent.
    CHECK(round_down_f32(lo) == lo);
    CHECK(round_up_f32(hi) == hi);
  }
  // Beyond the binary32 range the outward value is infinite (the writer refuses it).
  CHECK(std::isinf(round_up_f32(1e39)));
  CHECK(round_down_f32(1e39) == double(std::numeric_limits<float>::max()));
  CHECK(std::isinf(round_down_f32(-1e39)));
}

TEST_CASE("spec/01 §7: hostile files, each with its expected status", "[container][hostile]") {
  struct Case {
    const char* name;
    std::function<Bytes()> make;
    StatusCode want;
    const char* message_part;  // "" = any
    DecodeLimits limits;
  };
  const DecodeLimits def;
  DecodeLimits tiny = def;
  tiny.max_file_bytes = 100;
  DecodeLimits few_chunks = def;
  few_chunks.max_chunk_count = 2;
  DecodeLimits small_chunks = def;
  small_chunks.max_chunk_bytes = 20;
  DecodeLimits small_header = def;
  small_header.max_header_bytes = 36;
  DecodeLimits huge = def;  // huge limits must not make a small file allocate
  huge.max_file_bytes = std::numeric_limits<uint64_t>::max();
  huge.max_chunk_bytes = std::numeric_limits<uint64_t>::max();
  huge.max_chunk_count = std::numeric_limits<uint32_t>::max();
  huge.max_header_bytes = std::numeric_limits<uint32_t>::max();
  huge.max_levels = 255;

  auto raw = [](std::function<void(RawFile&)> edit) {
    return [edit]() {
      RawFile f;
      edit(f);
      return f.bytes();
    };
  };
  const float fnan = std::numeric_limits<float>::quiet_NaN();
  const float finf = std::numeric_limits<float>::infinity();
  const float fmax = std::numeric_limits<float>::max();
  std::vector<Case> cases = {
      {"valid raw file", raw([](RawFile&) {}), StatusCode::kOk, "", def},
      {"valid raw file, huge limits", raw([](RawFile&) {}), StatusCode::kOk, "", huge},
      {"valid raw file without an rd table", raw([](RawFile& f) { f.rd.clear(); }), StatusCode::kOk, "", def},
      {"valid raw file with no bit-plane", raw([](RawFile& f) { f.planes.clear(); f.rd = {{1, 5}}; }), StatusCode::kOk, "", def},
      {"empty file", [] { return Bytes(); }, StatusCode::kTruncated, "head", def},
      {"text file", [] { std::string s = "solid cube\nfacet normal 0 0 1\n"; return Bytes(s.begin(), s.end()); },
       StatusCode::kCorrupt, "magic", def},
      {"wrong magic byte 0", raw([](RawFile& f) { f.magic[0] = 0x89; }), StatusCode::kCorrupt, "magic", def},
      {"magic with CRLF converted to LF", raw([](RawFile& f) { f.magic.erase(f.magic.begin() + 4); }),
       StatusCode::kCorrupt, "magic", def},
      {"future major version", raw([](RawFile& f) { f.major = 1; }), StatusCode::kUnsupportedVersion, "version 1.", def},
      // Files of the previous minor versions (0.2: the old container layout;
      // 0.3: the same layout, 12-byte Coder_Params without the tangential weight).
      {"other minor version", raw([](RawFile& f) { f.minor = 2; }), StatusCode::kUnsupportedVersion, "0.2", def},
      {"previous minor version 0.3", raw([](RawFile& f) { f.minor = 3; }), StatusCode::kUnsupportedVersion, "0.3", def},
      {"head checksum mismatch", raw([](RawFile& f) { f.corrupt_head_checksum = true; }),
       StatusCode::kCorrupt, "head: checksum", def},
      {"head size varint overflows", raw([](RawFile& f) { f.head_size_override = true; f.head_size = 1ull << 40; }),
       StatusCode::kCorrupt, "head size", def},
      {"head larger than the limit", raw([](RawFile&) {}), StatusCode::kLimitExceeded, "head is", small_header},
      {"head size larger than the file", raw([](RawFile& f) { f.head_size_override = true; f.head_size = 5000; }),
       StatusCode::kTruncated, "head", def},
      {"head size below the minimum", raw([](RawFile& f) { f.head_size_override = true; f.head_size = 31; }),
       StatusCode::kCorrupt, "at least", def},
      {"head with extra bytes", raw([](RawFile& f) { f.head_extra = {0}; }), StatusCode::kCorrupt, "trailing", def},
      {"input vertex count of 2^62", raw([](RawFile& f) { f.vcount = 1ull << 62; }), StatusCode::kCorrupt,
       "Input_Vertex_Count", def},
      {"input face delta below -2V", raw([](RawFile& f) { f.face_delta = zz(-2001); }), StatusCode::kCorrupt,
       "Input_Face_Delta", def},
      {"input face delta of exactly -2V", raw([](RawFile& f) { f.face_delta = zz(-2000); }), StatusCode::kOk, "", def},
      {"input face count of 2^63", raw([](RawFile& f) { f.vcount = (1ull << 62) - 1; f.face_delta = zz(2); }),
       StatusCode::kCorrupt, "Input_Face_Delta", def},
      {"input face delta of INT64_MIN", raw([](RawFile& f) { f.face_delta = UINT64_MAX; }), StatusCode::kCorrupt,
       "Input_Face_Delta", def},
      {"NaN in the bounding box", raw([fnan](RawFile& f) { f.box[1] = fnan; }), StatusCode::kCorrupt, "box", def},
      {"infinite bounding box", raw([finf](RawFile& f) { f.box[5] = finf; }), StatusCode::kCorrupt, "box", def},
      {"bounding box of the whole binary32 range", raw([fmax](RawFile& f) { f.box[0] = -fmax; f.box[3] = fmax; }),
       StatusCode::kOk, "", def},
      {"bounding box min > max", raw([](RawFile& f) { f.box[0] = 5; }), StatusCode::kCorrupt, "min > max", def},
      {"flat-point bounding box", raw([](RawFile& f) { f.box[3] = 0; f.box[4] = 0; f.box[5] = 0; }),
       StatusCode::kCorrupt, "extent", def},
      {"31 levels, huge limits", raw([](RawFile& f) { f.levels_predictor = 31; }), StatusCode::kOk, "", huge},
      {"huge level count", raw([](RawFile& f) { f.levels_predictor = 11; }), StatusCode::kLimitExceeded, "levels", def},
      {"position bits 0", raw([](RawFile& f) { f.bits_normal = 0 | 1 << 5; }), StatusCode::kCorrupt, "Position_Bits", def},
      {"predictor and normal ids 7 (the codec judges them)",
       raw([](RawFile& f) { f.levels_predictor = 3 | 7 << 5; f.bits_normal = 12 | 7 << 5; }), StatusCode::kOk, "", def},
      {"coder params longer than the head", raw([](RawFile& f) { f.params_size_override = 200; }),
       StatusCode::kCorrupt, "Coder_Params", def},
      {"partial with no bit-plane", raw([](RawFile& f) { f.planes.clear(); f.rd = {{1, 5}}; f.partial = true; }),
       StatusCode::kCorrupt, "Partial", def},
      {"plane count overflows the head", raw([](RawFile& f) { f.plane_field_override = 2 * 1000; }),
       StatusCode::kCorrupt, "bit-plane sizes need", def},
      {"plane count of 2^31-1", raw([](RawFile& f) { f.plane_field_override = 0xFFFFFFFEu; }),
       StatusCode::kCorrupt, "bit-plane sizes need", huge},
      {"plane field varint overflow", raw([](RawFile& f) { f.plane_field_override = int64_t(1) << 33; }),
       StatusCode::kCorrupt, "Plane_Field", def},
      {"chunk count above the limit", raw([](RawFile&) {}), StatusCode::kLimitExceeded, "chunks", few_chunks},
      {"extra count overflows the head", raw([](RawFile& f) { f.extra_count_override = 1000; }),
       StatusCode::kCorrupt, "extra chunks need", def},
      {"extra count of 2^32-1", raw([](RawFile& f) { f.extra_count_override = 0xFFFFFFFFu; }),
       StatusCode::kCorrupt, "extra chunks need", huge},
      {"reserved chunk type 0", raw([](RawFile& f) { f.extras = {{0, 3}}; }), StatusCode::kCorrupt, "type 0", def},
      {"a base mesh among the extra chunks", raw([](RawFile& f) { f.extras = {{1, 3}}; }), StatusCode::kCorrupt,
       "implicit", def},
      {"a bit-plane among the extra chunks", raw([](RawFile& f) { f.extras = {{2, 3}}; }), StatusCode::kCorrupt,
       "implicit", def},
      {"two rd table chunks", raw([](RawFile& f) { f.extras = {{4, 3}}; }), StatusCode::kCorrupt,
       "second rate-distortion", def},
      {"toc chunk size larger than the file", raw([](RawFile& f) { f.rd.clear(); f.planes[1] = 5000; f.payloads = {
         pattern(12, 1), pattern(8, 2), pattern(30, 3)}; }), StatusCode::kTruncated, "chunk 2", def},
      {"chunk larger than the limit", raw([](RawFile&) {}), StatusCode::kLimitExceeded, "chunk 2", small_chunks},
      {"chunk sizes that overflow 64 bits",
       raw([](RawFile& f) { f.rd.clear(); f.planes[0] = UINT64_MAX - 5; f.payloads = {pattern(12, 1), pattern(8, 2), pattern(30, 3)}; }),
       StatusCode::kLimitExceeded, "", huge},
      {"file larger than the limit", raw([](RawFile&) {}), StatusCode::kLimitExceeded, "", tiny},
      {"chunk checksum mismatch", raw([](RawFile& f) { f.bad_checksums = {1}; }), StatusCode::kCorrupt,
       "chunk 1 (bit-plane 0): checksum", def},
      {"rd chunk checksum mismatch", raw([](RawFile& f) { f.bad_checksums = {3}; }), StatusCode::kCorrupt,
       "chunk 3 (rd table): checksum", def},
      {"rd count 0", raw([](RawFile& f) { f.rd.clear(); f.rd_count_override = 0; }), StatusCode::kCorrupt, "Rd_Count", def},
      {"rd count above the coded chunks", raw([](RawFile& f) { f.rd_count_override = 4; }), StatusCode::kCorrupt,
       "Rd_Count", def},
      {"rd count beyond its payload", raw([](RawFile& f) { f.rd_count_override = 3; }), StatusCode::kCorrupt,
       "rate-distortion table: Rd_", def},
      {"rd chunk step 0", raw([](RawFile& f) { f.rd[1].first = 0; }), StatusCode::kCorrupt, "Rd_Chunk_Step", def},
      {"rd point past the last bit-plane", raw([](RawFile& f) { f.rd[1].first = 3; }), StatusCode::kCorrupt,
       "Rd_Chunk_Step", def},
      {"rd chunk step of 2^32-1", raw([](RawFile& f) { f.rd[1].first = 0xFFFFFFFFu; }), StatusCode::kCorrupt,
       "Rd_Chunk_Step", def},
      {"rd PSNR below 0", raw([](RawFile& f) { f.rd[1].second = -1001; }), StatusCode::kCorrupt, "PSNR", def},
      {"rd PSNR of 2^32", raw([](RawFile& f) { f.rd[1].second = (int64_t(1) << 32) - 1000; }), StatusCode::kCorrupt,
       "PSNR", def},
      {"rd PSNR falling is allowed", raw([](RawFile& f) { f.rd[1].second = -1000; }), StatusCode::kOk, "", def},
      {"rd table with extra bytes", raw([](RawFile& f) { f.rd_extra = {0}; }), StatusCode::kCorrupt, "trailing", def},
      {"trailing garbage", raw([](RawFile& f) { f.trailing = {0}; }), StatusCode::kCorrupt, "trailing", def},
      {"a second file appended", [] { Bytes a = RawFile().bytes(); Bytes b = a; a.insert(a.end(), b.begin(), b.end()); return a; },
       StatusCode::kCorrupt, "trailing", def},
      {"unknown chunk type is skipped", raw([](RawFile& f) { f.extras = {{200, 4}}; }), StatusCode::kOk, "", def},
      {"partial last bit-plane", raw([](RawFile& f) { f.partial = true; }), StatusCode::kOk, "", def},
  };
  for (int bit = 0; bit < 8; ++bit)
    cases.push_back({"reserved file flag bit", raw([bit](RawFile& f) { f.flags = uint8_t(1u << bit); }),
                     StatusCode::kCorrupt, "reserved file flag", def});
  REQUIRE(cases.size() >= 20);
  for (const Case& c : cases) {
    const Bytes file = c.make();
    ParsedContainer p;
    Status s = parse(file, &p, c.limits);
    INFO(c.name << " -> " << s.to_string());
    CHECK(s.code() == c.want);
    CHECK(s.message().find(c.message_part) != std::string::npos);
    // Streaming byte by byte reaches the same verdict.
    const Trace t = run_reader(file, [](size_t) { return 1; }, c.limits);
    CHECK(t.final_code == c.want);
  }
}

TEST_CASE("spec/README: the specified format version is the one the library writes", "[container][spec]") {
  // Code and spec change together: bumping kFormatMinor without the spec (or
  // the reverse) fails here.
  const std::string want = std::to_string(kFormatMajor) + "." + std::to_string(kFormatMinor);
  for (const char* part : {"/spec/README.md", "/spec/01-container.md"}) {
    std::FILE* f = std::fopen((std::string(NMC_SOURCE_DIR) + part).c_str(), "rb");
    REQUIRE(f != nullptr);
    std::string text;
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    std::fclose(f);
    INFO(part);
    const std::string key = std::string(part).find("README") != std::string::npos ? "**Format version: " : "format\nversion **";
    const size_t at = text.find(key);
    REQUIRE(at != std::string::npos);
    CHECK(text.compare(at + key.size(), want.size(), want) == 0);
  }
  // The writer stamps that version.
  const Bytes file = sample_file();
  CHECK(file[8] == kFormatMajor);
  CHECK(file[9] == kFormatMinor);
}

TEST_CASE("spec/01 golden v0.4: a tetrahedron file, byte for byte", "[container][golden]") {
  // Annotated per spec/01 §3–§6 (the payloads are opaque here). A deliberate
  // format change must update this blob (and the spec's change log).
  const Bytes golden = {
      0x8b, 0x4e, 0x4d, 0x43, 0x0d, 0x0a, 0x1a, 0x0a,  // Magic
      0x00, 0x04, 0x00,                                // Format 0.4, File_Flags
      0x25,                                            // Head_Size = 37
      0x04, 0x07,                                      // Input_Vertex_Count 4, Input_Face_Delta zigzag(4 - 8)
      0, 0, 0, 0,  0, 0, 0, 0,  0, 0, 0, 0,            // Box_Min = 0, 0, 0 (binary32)
      0, 0, 0x80, 0x3f,  0, 0, 0x80, 0x3f,  0, 0, 0x80, 0x3f,  // Box_Max = 1, 1, 1
      0x00, 0x04,                                      // Levels 0 | Predictor_Id 0, Position_Bits 4 | Normal_Id 0
      0x01, 0xab,                                      // Coder_Params_Size 1, Coder_Params
      0x0c,                                            // Base_Size 12
      0x00,                                            // Plane_Field: no bit-plane, not partial
      0x02, 0x03, 0x02, 0x04, 0x04,                    // Extra_Count 2: Metadata 2 bytes, Rd_Table 4 bytes
      0x85, 0x51, 0x6f, 0x36,                          // Head_Checksum
      0x3c, 0x14, 0xd0, 0x93,                          // chunk 0 checksum, then the base mesh payload:
      0x04, 0x04, 0x00, 0x00, 0xf0, 0x00, 0xf0, 0x00, 0xf0, 0x18, 0xcd, 0xe6,
      0x64, 0xa5, 0xa7, 0xda,                          // chunk 1 checksum, metadata "hi"
      0x68, 0x69,
      0xd6, 0x60, 0xcf, 0x33,                          // chunk 2 checksum, rd table:
      0x01, 0x01, 0xc2, 0x43,                          // Rd_Count 1: chunk 0 (step 1), 43.21 dB (zigzag 8642)
  };
  ParsedContainer p;
  REQUIRE(parse(golden, &p).is_ok());
  CHECK(p.header.input_vertex_count == 4);
  CHECK(p.header.input_face_count == 4);
  CHECK(p.header.box_max == std::array<double, 3>{1, 1, 1});
  CHECK(p.header.position_bits == 4);
  CHECK(p.header.coder_params == Bytes{0xab});
  CHECK(p.header.rd_table == std::vector<RdPoint>{{12, 4321}});
  REQUIRE(p.chunks.size() == 3);
  CHECK(p.chunk_area_offset == 53);
  CHECK(p.toc[0].offset == 57);
  // The writer reproduces it from the parsed parts (the rd chunk from the header).
  std::vector<ChunkPayload> chunks;
  for (size_t i = 0; i + 1 < p.chunks.size(); ++i)
    chunks.push_back({p.toc[i].type, Bytes(p.chunks[i].data, p.chunks[i].data + p.chunks[i].size)});
  StatusOr<Bytes> again = write_container(p.header, chunks);
  REQUIRE(again.is_ok());
  CHECK(*again == golden);
}

TEST_CASE("spec/01 §6: every single-bit flip anywhere in a file is rejected", "[container][hostile]") {
  // Issue 8: "a flipped bit anywhere is detected". The checksums cover every
  // byte except the magic and version, which are checked by value.
  const Bytes file = sample_file();
  ParsedContainer full;
  REQUIRE(parse(file, &full).is_ok());
  for (size_t bit = 0; bit < file.size() * 8; ++bit) {
    Bytes bad = file;
    bad[bit / 8] ^= uint8_t(1u << (bit % 8));
    ParsedContainer p;
    Status s = parse(bad, &p);
    INFO("bit " << bit << ": " << s.to_string());
    CHECK_FALSE(s.is_ok());
    // What was kept is a verified prefix of the original.
    CHECK(p.chunks.size() <= full.chunks.size());
    for (size_t i = 0; i < p.chunks.size(); ++i) {
      REQUIRE(p.chunks[i].size == full.chunks[i].size);
      CHECK(std::memcmp(p.chunks[i].data, full.chunks[i].data, p.chunks[i].size) == 0);
    }
    if (bit % 13 == 0) CHECK(run_reader(bad, [](size_t) { return 1; }).final_code == s.code());
  }
}
