// The .nmc container (spec/01-container.md): round trip, every prefix, byte-
// at-a-time streaming, and a table of hostile files, each with its expected
// status code (conventions practices 6, 7, 11; issue 8).
#include <catch2/catch.hpp>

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
  h.box_min = {-1.25, -0.5, 0.0};
  h.box_max = {1.0, 2.5, 0.75};
  h.levels = 4;
  h.position_bits = 14;
  h.predictor_id = 1;
  h.normal_id = 2;
  h.coder_params = {9, 8, 7, 6, 5};
  h.rd_table = {{40, 2012}, {100, 3050}, {260, 4100}};
  return h;
}

std::vector<ChunkPayload> sample_chunks() {
  return {
      {ChunkType::kBaseMesh, pattern(37, 1)},
      {ChunkType::kBitPlane, pattern(20, 2)},
      {ChunkType::kBitPlane, pattern(0, 3)},  // an empty chunk is legal
      {static_cast<ChunkType>(77), pattern(9, 4)},  // unknown: skipped by size
      {ChunkType::kBitPlane, pattern(300, 5)},
      {ChunkType::kMetadata, pattern(6, 6)},
  };
}

Bytes sample_file() {
  StatusOr<Bytes> f = write_container(sample_header(), sample_chunks());
  REQUIRE(f.is_ok());
  return *f;
}

// An independent serializer written from spec/01, with every field open to
// tampering. Checksums are recomputed unless told otherwise, so a test can
// reach the check it aims at.
struct RawFile {
  Bytes magic{kMagic.begin(), kMagic.end()};
  uint8_t major = kFormatMajor, minor = kFormatMinor, flags = 0;
  // Header body fields.
  uint64_t vcount = 1000, fcount = 1996;
  double box[6] = {0, 0, 0, 1, 2, 3};
  uint8_t levels = 3, bits = 12, predictor = 0, normal = 0;
  Bytes params = {1, 2};
  std::vector<std::pair<uint64_t, uint32_t>> rd = {{5, 1000}, {10, 2000}};  // (delta, psnr)
  Bytes header_extra;      // appended to the header body
  int64_t params_size_override = -1, rd_count_override = -1;
  bool header_size_override = false;
  uint64_t header_size = 0;
  // TOC.
  struct Entry {
    uint8_t type, flags;
    uint64_t size;
    bool bad_checksum;
  };
  std::vector<Entry> entries = {{1, 0, 12, false}, {2, 0, 8, false}, {2, 0, 30, false}};
  bool count_override = false;
  uint64_t count = 0;
  std::vector<Bytes> payloads;  // default: pattern(size)
  Bytes trailing;
  bool corrupt_header_checksum = false, corrupt_toc_checksum = false;

  Bytes header_body() const {
    ByteWriter w;
    w.write_varint(vcount);
    w.write_varint(fcount);
    for (double d : box) w.write_f64(d);
    w.write_u8(levels);
    w.write_u8(bits);
    w.write_u8(predictor);
    w.write_u8(normal);
    w.write_varint(params_size_override >= 0 ? uint64_t(params_size_override) : params.size());
    w.write_bytes(params);
    w.write_varint(rd_count_override >= 0 ? uint64_t(rd_count_override) : rd.size());
    for (auto& p : rd) {
      w.write_varint(p.first);
      w.write_varint(p.second);
    }
    w.write_bytes(header_extra);
    return w.take();
  }
  Bytes payload(size_t i) const {
    if (i < payloads.size()) return payloads[i];
    return pattern(static_cast<size_t>(entries[i].size), static_cast<uint8_t>(i + 1));
  }
  Bytes bytes() const {
    ByteWriter w;
    w.write_bytes(magic);
    w.write_u8(major);
    w.write_u8(minor);
    w.write_u8(flags);
    const Bytes body = header_body();
    w.write_varint(header_size_override ? header_size : body.size());
    w.write_bytes(body);
    w.write_u32(checksum32(w.bytes().data(), w.size()) ^ (corrupt_header_checksum ? 1u : 0u));
    ByteWriter toc;
    toc.write_varint(count_override ? count : entries.size());
    for (size_t i = 0; i < entries.size(); ++i) {
      toc.write_u8(entries[i].type);
      toc.write_u8(entries[i].flags);
      toc.write_varint(entries[i].size);
      const Bytes p = payload(i);
      toc.write_u32(checksum32(p.data(), p.size()) ^ (entries[i].bad_checksum ? 0x100u : 0u));
    }
    const size_t toc_start = w.size();
    w.write_varint(toc.size());
    w.write_bytes(toc.bytes());
    w.write_u32(checksum32(w.bytes().data() + toc_start, w.size() - toc_start) ^ (corrupt_toc_checksum ? 1u : 0u));
    for (size_t i = 0; i < entries.size(); ++i) {
      const Bytes p = payload(i);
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
  REQUIRE(p.toc.size() == chunks.size());
  REQUIRE(p.chunks.size() == chunks.size());
  uint64_t offset = p.chunk_area_offset;
  for (size_t i = 0; i < chunks.size(); ++i) {
    CHECK(p.toc[i].type == chunks[i].type);
    CHECK(p.toc[i].size == chunks[i].bytes.size());
    CHECK(p.toc[i].offset == offset);
    CHECK(Bytes(p.chunks[i].data, p.chunks[i].data + p.chunks[i].size) == chunks[i].bytes);
    offset += chunks[i].bytes.size();
  }
  CHECK(offset == file.size());
  // Ordinals are derived per type: the third bit-plane chunk is plane 2.
  CHECK(p.toc[4].ordinal == 2);
  CHECK(describe_chunk(p.toc, 4) == "chunk 4 (bit-plane 2)");
  CHECK(describe_chunk(p.toc, 3) == "chunk 3 (unknown type 77)");
  // Deterministic.
  CHECK(sample_file() == file);
}

TEST_CASE("spec/01: the independent serializer and write_container agree byte for byte", "[container][golden]") {
  RawFile raw;
  FileHeader h;
  h.input_vertex_count = raw.vcount;
  h.input_face_count = raw.fcount;
  h.box_min = {raw.box[0], raw.box[1], raw.box[2]};
  h.box_max = {raw.box[3], raw.box[4], raw.box[5]};
  h.levels = raw.levels;
  h.position_bits = raw.bits;
  h.coder_params = raw.params;
  h.rd_table = {{5, 1000}, {15, 2000}};  // stored as deltas 5, 10
  std::vector<ChunkPayload> chunks;
  for (size_t i = 0; i < raw.entries.size(); ++i)
    chunks.push_back({static_cast<ChunkType>(raw.entries[i].type), raw.payload(i)});
  StatusOr<Bytes> w = write_container(h, chunks);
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
    if (n >= toc_end) CHECK(p.have_toc);
    if (n < toc_end) CHECK_FALSE(p.have_toc);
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
  // header, toc, 6 × (begin, end), end
  REQUIRE(all.events.size() == 2 + 2 * 6 + 1);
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
  bad[bad.size() - 200] ^= 0x10;  // inside the 300-byte bit-plane chunk
  const Trace bad_all = run_reader(bad, [&](size_t) { return bad.size(); });
  CHECK(bad_all.final_code == StatusCode::kCorrupt);
  CHECK(bad_all.final_message.find("chunk 4 (bit-plane 2)") != std::string::npos);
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
  const uint64_t cut = full.toc[4].offset + 10;  // 10 bytes into chunk 4
  ContainerReader r;
  REQUIRE(r.feed(file.data(), static_cast<size_t>(cut)).is_ok());
  ContainerEvent ev;
  Status s;
  size_t ends = 0;
  while ((s = r.next(&ev)).is_ok())
    if (ev == ContainerEvent::kChunkEnd) ++ends;
  CHECK(s.code() == StatusCode::kNeedMoreInput);
  CHECK(ends == 4);
  CHECK(r.complete_chunks() == 4);
  CHECK(r.chunk_index() == 4);
  CHECK(r.chunk_bytes().size == 10);  // partial chunk bytes are available
  Status f = r.finish();
  CHECK(f.code() == StatusCode::kTruncated);
  CHECK(f.message().find("chunk 4 (bit-plane 2): 10 of 300 bytes") != std::string::npos);
  // Errors are sticky; feeding after close is a caller error.
  CHECK(r.next(&ev).code() == StatusCode::kTruncated);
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
  chunks[4].flags = kChunkFlagPartial;  // the last bit-plane
  StatusOr<Bytes> ok = write_container(sample_header(), chunks);
  REQUIRE(ok.is_ok());
  ParsedContainer p;
  REQUIRE(parse(*ok, &p).is_ok());
  CHECK(p.toc[4].flags == kChunkFlagPartial);
  chunks[4].flags = 0;
  chunks[1].flags = kChunkFlagPartial;  // a bit-plane follows it
  CHECK(write_container(sample_header(), chunks).status().code() == StatusCode::kInvalidArgument);
  chunks[1].flags = 0;
  chunks[0].flags = kChunkFlagPartial;  // not a bit-plane
  CHECK(write_container(sample_header(), chunks).status().code() == StatusCode::kInvalidArgument);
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
  small_header.max_header_bytes = 60;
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
  std::vector<Case> cases = {
      {"valid raw file", raw([](RawFile&) {}), StatusCode::kOk, "", def},
      {"valid raw file, huge limits", raw([](RawFile&) {}), StatusCode::kOk, "", huge},
      {"empty file", [] { return Bytes(); }, StatusCode::kTruncated, "header", def},
      {"text file", [] { std::string s = "solid cube\nfacet normal 0 0 1\n"; return Bytes(s.begin(), s.end()); },
       StatusCode::kCorrupt, "magic", def},
      {"wrong magic byte 0", raw([](RawFile& f) { f.magic[0] = 0x89; }), StatusCode::kCorrupt, "magic", def},
      {"magic with CRLF converted to LF", raw([](RawFile& f) { f.magic.erase(f.magic.begin() + 4); }),
       StatusCode::kCorrupt, "magic", def},
      {"future major version", raw([](RawFile& f) { f.major = 1; }), StatusCode::kUnsupportedVersion, "version 1.", def},
      // A file of the previous minor version (0.1: the coefficient coding differs).
      {"other minor version", raw([](RawFile& f) { f.minor = 1; }), StatusCode::kUnsupportedVersion, "0.1", def},
      {"header checksum mismatch", raw([](RawFile& f) { f.corrupt_header_checksum = true; }),
       StatusCode::kCorrupt, "header: checksum", def},
      {"header size varint overflows", raw([](RawFile& f) { f.header_size_override = true; f.header_size = 1ull << 40; }),
       StatusCode::kCorrupt, "header size", def},
      {"header larger than the limit", raw([](RawFile&) {}), StatusCode::kLimitExceeded, "header is", small_header},
      {"header size larger than the file", raw([](RawFile& f) { f.header_size_override = true; f.header_size = 5000; }),
       StatusCode::kTruncated, "header", def},
      {"header size below the minimum", raw([](RawFile& f) { f.header_size_override = true; f.header_size = 10; }),
       StatusCode::kCorrupt, "at least", def},
      {"header with extra bytes", raw([](RawFile& f) { f.header_extra = {0}; }), StatusCode::kCorrupt, "trailing", def},
      {"NaN in the bounding box", raw([](RawFile& f) { f.box[1] = std::nan(""); }), StatusCode::kCorrupt, "box", def},
      {"infinite bounding box", raw([](RawFile& f) { f.box[5] = INFINITY; }), StatusCode::kCorrupt, "box", def},
      {"bounding box beyond 2^1000", raw([](RawFile& f) { f.box[3] = 1e302; }), StatusCode::kCorrupt, "box", def},
      {"bounding box min > max", raw([](RawFile& f) { f.box[0] = 5; }), StatusCode::kCorrupt, "min > max", def},
      {"flat-point bounding box", raw([](RawFile& f) { f.box[3] = 0; f.box[4] = 0; f.box[5] = 0; }),
       StatusCode::kCorrupt, "extent", def},
      {"levels beyond the format", raw([](RawFile& f) { f.levels = 32; }), StatusCode::kCorrupt, "Levels", huge},
      {"huge level count", raw([](RawFile& f) { f.levels = 11; }), StatusCode::kLimitExceeded, "levels", def},
      {"position bits 0", raw([](RawFile& f) { f.bits = 0; }), StatusCode::kCorrupt, "Position_Bits", def},
      {"position bits 32", raw([](RawFile& f) { f.bits = 32; }), StatusCode::kCorrupt, "Position_Bits", def},
      {"coder params longer than the header", raw([](RawFile& f) { f.params_size_override = 200; }),
       StatusCode::kCorrupt, "Coder_Params", def},
      {"rd count overflows the header", raw([](RawFile& f) { f.rd_count_override = 1000000; }),
       StatusCode::kCorrupt, "Rd_Count", huge},
      {"rd table with a zero delta", raw([](RawFile& f) { f.rd[1].first = 0; }), StatusCode::kCorrupt, "zero", def},
      {"rd table beyond the chunk bytes", raw([](RawFile& f) { f.rd[1].first = 1000; }), StatusCode::kCorrupt,
       "rd table", def},
      {"toc checksum mismatch", raw([](RawFile& f) { f.corrupt_toc_checksum = true; }), StatusCode::kCorrupt,
       "toc: checksum", def},
      {"chunk count above the limit", raw([](RawFile&) {}), StatusCode::kLimitExceeded, "chunks", few_chunks},
      {"chunk count overflows the toc", raw([](RawFile& f) { f.count_override = true; f.count = 1000; }),
       StatusCode::kCorrupt, "entries need", def},
      {"chunk count of 2^32-1", raw([](RawFile& f) { f.count_override = true; f.count = 0xFFFFFFFFu; }),
       StatusCode::kCorrupt, "entries need", huge},
      {"chunk count varint overflow", raw([](RawFile& f) { f.count_override = true; f.count = 1ull << 33; }),
       StatusCode::kCorrupt, "Chunk_Count", def},
      {"toc chunk size larger than the file", raw([](RawFile& f) { f.entries[2].size = 5000; f.payloads = {
         pattern(12, 1), pattern(8, 2), pattern(30, 3)}; }), StatusCode::kTruncated, "chunk 2", def},
      {"chunk larger than the limit", raw([](RawFile&) {}), StatusCode::kLimitExceeded, "chunk 2", small_chunks},
      {"chunk sizes that overflow 64 bits",
       raw([](RawFile& f) { f.entries[1].size = UINT64_MAX - 5; f.payloads = {pattern(12, 1), pattern(8, 2), pattern(30, 3)}; }),
       StatusCode::kLimitExceeded, "", huge},
      {"file larger than the limit", raw([](RawFile&) {}), StatusCode::kLimitExceeded, "", tiny},
      {"reserved chunk type 0", raw([](RawFile& f) { f.entries[2].type = 0; }), StatusCode::kCorrupt, "type 0", def},
      {"no base mesh chunk", raw([](RawFile& f) { for (auto& e : f.entries) e.type = 3; }), StatusCode::kCorrupt, "no base mesh", def},
      {"bit-plane before the base mesh", raw([](RawFile& f) { std::swap(f.entries[0], f.entries[1]); }),
       StatusCode::kCorrupt, "precedes", def},
      {"two base mesh chunks", raw([](RawFile& f) { f.entries[2].type = 1; }), StatusCode::kCorrupt, "second base", def},
      {"partial flag on the base mesh", raw([](RawFile& f) { f.entries[0].flags = kChunkFlagPartial; }),
       StatusCode::kCorrupt, "reserved flag", def},
      {"bit-plane after a partial bit-plane", raw([](RawFile& f) { f.entries[1].flags = kChunkFlagPartial; }),
       StatusCode::kCorrupt, "partial", def},
      {"chunk checksum mismatch", raw([](RawFile& f) { f.entries[1].bad_checksum = true; }), StatusCode::kCorrupt,
       "chunk 1 (bit-plane 0): checksum", def},
      {"trailing garbage", raw([](RawFile& f) { f.trailing = {0}; }), StatusCode::kCorrupt, "trailing", def},
      {"a second file appended", [] { Bytes a = RawFile().bytes(); Bytes b = a; a.insert(a.end(), b.begin(), b.end()); return a; },
       StatusCode::kCorrupt, "trailing", def},
      {"unknown chunk type is skipped", raw([](RawFile& f) { f.entries.push_back({200, 0, 4, false}); }),
       StatusCode::kOk, "", def},
  };
  for (int bit = 0; bit < 8; ++bit) {
    cases.push_back({"reserved file flag bit", raw([bit](RawFile& f) { f.flags = uint8_t(1u << bit); }),
                     StatusCode::kCorrupt, "reserved file flag", def});
    // TOC flag bits: bit 0 on a bit-plane chunk is kChunkFlagPartial, legal
    // only on the last bit-plane chunk (entry 2 here).
    cases.push_back({"reserved toc flag bit", raw([bit](RawFile& f) { f.entries[2].flags = uint8_t(1u << bit); }),
                     bit == 0 ? StatusCode::kOk : StatusCode::kCorrupt, bit == 0 ? "" : "reserved flag", def});
    cases.push_back({"reserved toc flag bit on the base", raw([bit](RawFile& f) { f.entries[0].flags = uint8_t(1u << bit); }),
                     StatusCode::kCorrupt, "reserved flag", def});
  }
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

TEST_CASE("spec/01, spec/02 golden v0.2: a tetrahedron file, byte for byte", "[container][golden]") {
  // Annotated per spec/01 §3–§5 and spec/02 §3. A deliberate format change
  // must update this blob (and the spec's change log).
  const Bytes golden = {
      0x8b, 0x4e, 0x4d, 0x43, 0x0d, 0x0a, 0x1a, 0x0a,  // Magic
      0x00, 0x02, 0x00,                                // Format 0.2, File_Flags
      0x3c,                                            // Header_Size = 60
      0x04, 0x04,                                      // Input_Vertex_Count, Input_Face_Count
      0, 0, 0, 0, 0, 0, 0, 0,  0, 0, 0, 0, 0, 0, 0, 0,  0, 0, 0, 0, 0, 0, 0, 0,  // Box_Min = 0, 0, 0
      0, 0, 0, 0, 0, 0, 0xf0, 0x3f,  0, 0, 0, 0, 0, 0, 0xf0, 0x3f,  0, 0, 0, 0, 0, 0, 0xf0, 0x3f,  // Box_Max = 1, 1, 1
      0x00, 0x04, 0x00, 0x00,                          // Levels 0, Position_Bits 4, Predictor_Id, Normal_Id
      0x01, 0xab,                                      // Coder_Params_Size 1, Coder_Params
      0x01, 0x0d, 0xe1, 0x21,                          // Rd_Count 1: delta 13 bytes, 43.21 dB
      0x98, 0xff, 0x30, 0xa6,                          // Header_Checksum
      0x0f,                                            // Toc_Size = 15
      0x02,                                            // Chunk_Count
      0x01, 0x00, 0x0c, 0x3c, 0x14, 0xd0, 0x93,        // Base_Mesh, flags 0, 12 bytes, checksum
      0x03, 0x00, 0x02, 0x64, 0xa5, 0xa7, 0xda,        // Metadata, flags 0, 2 bytes, checksum
      0x33, 0xc4, 0xd2, 0x53,                          // Toc_Checksum
      0x04, 0x04, 0x00,                                // base: V0 4, F0 4, Method raw
      0x00, 0xf0, 0x00, 0xf0, 0x00, 0xf0,              // Q: (0,0,0) (15,0,0) (0,15,0) (0,0,15), 4 bits LSB first
      0x18, 0xcd, 0xe6,                                // faces (0,2,1) (0,1,3) (0,3,2) (1,2,3), 2 bits each
      0x68, 0x69,                                      // metadata "hi"
  };
  ParsedContainer p;
  REQUIRE(parse(golden, &p).is_ok());
  CHECK(p.header.input_vertex_count == 4);
  CHECK(p.header.box_max == std::array<double, 3>{1, 1, 1});
  CHECK(p.header.position_bits == 4);
  CHECK(p.header.coder_params == Bytes{0xab});
  CHECK(p.header.rd_table == std::vector<RdPoint>{{13, 4321}});
  REQUIRE(p.chunks.size() == 2);
  CHECK(p.chunk_area_offset == golden.size() - 14);
  // The writer reproduces it from the parsed parts.
  std::vector<ChunkPayload> chunks;
  for (size_t i = 0; i < p.chunks.size(); ++i)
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
