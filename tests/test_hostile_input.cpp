// Table-driven hostile .nmc input (issue 8; conventions practice 11). Every
// case is a file built from a real encoder-made stream by a byte-level writer
// written from spec/01 independently of format/container.cpp, fed to
// decode_buffer and (one byte at a time) to StreamDecoder; its expected
// outcome — Status code and message words — is asserted. Then: truncation at
// every chunk boundary, salvage of the prefix before a corrupt chunk,
// DecodeLimits, and the command line (mesh-side hostile input, no partial or
// overwritten output, truncated stdin vs --bytes).
#include <catch2/catch.hpp>

#include "temp_dir.h"
#include <dirent.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "nmc/codec.h"
#include "nmc/format/byte_io.h"
#include "normal_mesh_fixture.h"
#include "shapes.h"

using namespace nmc;
using nmc::test::TempDir;
using nmc::test::slurp;
using nmc::test::spit;
using Bytes = std::vector<uint8_t>;

namespace {

// ------------------------------------------------------------ valid streams

struct Encoded {
  EncodedStream stream;
  Bytes file;
};

Encoded encode(const TriMesh& raw, int levels, int planes = 6, uint64_t budget = 0) {
  const EncodeInput in = test::make_exact_encode_input(raw, levels, 16, 0.1, test::smooth_offset(0.05, 3.0)).input;
  EncodeOptions o;
  o.coder.planes = planes;
  StatusOr<EncodedStream> s = encode_stream(in, o);
  REQUIRE(s.is_ok());
  StatusOr<Bytes> f = write_stream(*s, budget);
  REQUIRE(f.is_ok());
  return {std::move(s).value(), std::move(f).value()};
}

const Encoded& ico() {  // icosahedron, L = 2, 6 bit-planes
  static const Encoded e = encode(test::icosahedron(), 2);
  return e;
}

// ------------------------------------------------------------ raw writer (spec/01)

struct RawChunk {
  uint8_t type = 0;
  uint8_t flags = 0;
  Bytes payload;
  bool bad_checksum = false;
};

struct RawFile {
  Bytes preamble;                   // magic, major, minor, file flags (11 bytes)
  FileHeader header;                // serialized by head_body() unless body is set
  std::optional<Bytes> body;        // a hand-made Head_Body
  std::optional<Bytes> size_field;  // a hand-made Head_Size varint
  std::optional<Bytes> toc_fields;  // hand-made TOC fields at the end of the head body
  bool bad_head_checksum = false;
  std::vector<RawChunk> chunks;     // in file order, the rd table chunk included
  Bytes trailing;
};

uint64_t zigzag(int64_t v) { return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63); }

// spec/01 §5: chunk 0's size (its type is implicit), the run of bit-plane
// chunks after it (Partial from the last one's flag), then every other chunk
// with its type — whatever that type is, so the reader's checks are reached.
Bytes toc_fields(const std::vector<RawChunk>& chunks) {
  ByteWriter w;
  size_t planes = 0;
  while (1 + planes < chunks.size() && chunks[1 + planes].type == 2) ++planes;
  w.write_varint(chunks.empty() ? 0 : chunks[0].payload.size());
  w.write_varint(2 * planes + (planes > 0 && (chunks[planes].flags & kChunkFlagPartial) ? 1 : 0));
  for (size_t k = 1; k <= planes; ++k) w.write_varint(chunks[k].payload.size());
  w.write_varint(chunks.size() - std::min(chunks.size(), 1 + planes));
  for (size_t i = 1 + planes; i < chunks.size(); ++i) {
    w.write_u8(chunks[i].type);
    w.write_varint(chunks[i].payload.size());
  }
  return w.take();
}

// spec/01 §4: the header fields of the head body (the rd table is a chunk).
Bytes header_fields(const FileHeader& h) {
  ByteWriter w;
  w.write_varint(h.input_vertex_count);
  w.write_varint(zigzag(int64_t(h.input_face_count) - int64_t(2 * h.input_vertex_count)));
  for (double v : h.box_min) w.write_f32(static_cast<float>(v));
  for (double v : h.box_max) w.write_f32(static_cast<float>(v));
  w.write_u8(static_cast<uint8_t>(h.levels | h.predictor_id << 5));
  w.write_u8(static_cast<uint8_t>(h.position_bits | h.normal_id << 5));
  w.write_varint(h.coder_params.size());
  w.write_bytes(h.coder_params);
  return w.take();
}

Bytes head_body(const RawFile& f) {
  Bytes b = header_fields(f.header);
  const Bytes t = f.toc_fields ? *f.toc_fields : toc_fields(f.chunks);
  b.insert(b.end(), t.begin(), t.end());
  return b;
}

Bytes serialize(const RawFile& f) {
  ByteWriter w;
  w.write_bytes(f.preamble);
  const Bytes body = f.body ? *f.body : head_body(f);
  if (f.size_field) {
    w.write_bytes(*f.size_field);
  } else {
    w.write_varint(body.size());
  }
  w.write_bytes(body);
  w.write_u32(checksum32(w.bytes().data(), w.size()) ^ (f.bad_head_checksum ? 1u : 0u));
  for (const RawChunk& c : f.chunks) {
    w.write_u32(checksum32(c.payload.data(), c.payload.size()) ^ (c.bad_checksum ? 1u : 0u));
    w.write_bytes(c.payload);
  }
  w.write_bytes(f.trailing);
  return w.take();
}

RawFile from_file(const Bytes& file) {
  ParsedContainer p;
  REQUIRE(parse_container(file.data(), file.size(), DecodeLimits(), &p).is_ok());
  RawFile r;
  r.preamble.assign(file.begin(), file.begin() + 11);
  r.header = p.header;
  for (size_t i = 0; i < p.toc.size(); ++i) {
    RawChunk c;
    c.type = static_cast<uint8_t>(p.toc[i].type);
    c.flags = p.toc[i].flags;
    c.payload.assign(p.chunks[i].data, p.chunks[i].data + p.chunks[i].size);
    r.chunks.push_back(c);
  }
  return r;
}

// A raw (method 0) base mesh chunk (spec/02 §3) from integer positions and
// arbitrary faces.
Bytes raw_base_chunk(const std::vector<std::array<uint32_t, 3>>& q, const std::vector<Face>& faces, int bits) {
  ByteWriter w;
  w.write_varint(q.size());
  w.write_varint(faces.size());
  w.write_u8(0);
  w.write_u8(0);  // Refine_Bits (format 0.3)
  int b = 0;
  while ((uint64_t(1) << b) < q.size()) ++b;
  BitWriter bw;
  for (const auto& p : q)
    for (int i = 0; i < 3; ++i) bw.write_bits(p[i], bits);
  for (const Face& f : faces)
    for (int k = 0; k < 3; ++k) bw.write_bits(f[k], b);
  w.write_bytes(bw.finish());
  return w.take();
}

bool same_mesh(const TriMesh& a, const TriMesh& b) {
  return a.faces == b.faces && a.points.size() == b.points.size() &&
         (a.points.empty() || std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(Vec3)) == 0);
}

bool has_words(const std::string& message, const std::vector<std::string>& words) {
  for (const std::string& w : words)
    if (message.find(w) == std::string::npos) return false;
  return true;
}

// The stream fed one byte at a time, each byte in its own allocation.
Status decode_bytewise(const Bytes& file, const DecoderOptions& options) {
  StreamDecoder dec(options);
  for (uint8_t b : file) {
    std::vector<uint8_t> one(1, b);
    NMC_RETURN_IF_ERROR(dec.feed(one.data(), 1));
  }
  Status end = dec.finish();
  if (!dec.has_mesh() && end.is_ok()) return NMC_FAILURE(kCorrupt, "the stream has no base mesh");
  return end;
}

struct HostileCase {
  const char* name;
  std::function<Bytes()> make;
  StatusCode code;                 // decode_buffer's result; kOk: decodes
  std::vector<std::string> words;  // all in the message
  std::function<void(DecoderOptions&)> options = nullptr;
};

}  // namespace

TEST_CASE("the raw writer reproduces the encoder's bytes (so the hostile files differ only where intended)",
          "[hostile]") {
  CHECK(serialize(from_file(ico().file)) == ico().file);
  const Encoded tet = encode(test::tetrahedron(), 0);
  CHECK(serialize(from_file(tet.file)) == tet.file);
}

TEST_CASE("hostile .nmc input: each kind gives its expected status and message", "[hostile]") {
  const Bytes valid = ico().file;
  const RawFile base = from_file(valid);
  REQUIRE(base.chunks.size() == 7);  // base mesh + 6 bit-planes
  auto edit = [&](std::function<void(RawFile&)> f) {
    return [&base, f] {
      RawFile r = base;
      f(r);
      return serialize(r);
    };
  };
  const PositionGrid grid = position_grid(base.header);
  std::vector<std::array<uint32_t, 3>> q;
  {
    StatusOr<TriMesh> b = decode_base_mesh(base.chunks[0].payload.data(), base.chunks[0].payload.size(), grid, DecodeLimits());
    REQUIRE(b.is_ok());
    for (const Vec3& p : b->points) q.push_back(quantize_position(grid, p));
  }
  const std::vector<Face> ico_faces = test::icosahedron().faces;
  std::vector<ChunkInfo> valid_toc;
  {
    ParsedContainer pv;
    REQUIRE(parse_container(valid.data(), valid.size(), DecodeLimits(), &pv).is_ok());
    valid_toc = pv.toc;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  std::vector<HostileCase> cases = {
      {"valid stream", [&] { return valid; }, StatusCode::kOk, {}},
      {"empty file", [] { return Bytes(); }, StatusCode::kTruncated, {"input ends"}},
      {"wrong magic", edit([](RawFile& r) { r.preamble[1] = 'X'; }), StatusCode::kCorrupt, {"magic"}},
      {"text file", [] { return Bytes{'O', 'F', 'F', '\n', '4', ' ', '4', ' ', '0', '\n', '0', ' ', '0'}; },
       StatusCode::kCorrupt, {"magic"}},
      {"future major version", edit([](RawFile& r) { r.preamble[8] = 1; }), StatusCode::kUnsupportedVersion,
       {"format version 1."}},
      // The previous minor version (0.2: the container of spec/01 part 0.1).
      {"other minor version", edit([](RawFile& r) { r.preamble[9] = 2; }), StatusCode::kUnsupportedVersion,
       {"format version 0.2"}},
      {"head checksum mismatch", edit([](RawFile& r) { r.bad_head_checksum = true; }), StatusCode::kCorrupt,
       {"head", "checksum mismatch"}},
      {"head size varint overflows 32 bits", edit([](RawFile& r) { r.size_field = Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0x7F}; }),
       StatusCode::kCorrupt, {"head size", "varint"}},
      {"head size varint never ends",
       edit([](RawFile& r) { r.size_field = Bytes{0x80, 0x80, 0x80, 0x80, 0x80, 0x80}; }), StatusCode::kCorrupt,
       {"head size", "varint"}},
      {"head size below the minimum", edit([](RawFile& r) { r.body = Bytes(20, 0); }), StatusCode::kCorrupt,
       {"head is 20 bytes"}},
      {"plane count of 2^31-1", edit([](RawFile& r) { r.toc_fields = Bytes{0x05, 0xFE, 0xFF, 0xFF, 0xFF, 0x0F}; }),
       StatusCode::kCorrupt, {"toc", "bit-plane sizes need"}},
      {"plane field varint overflows", edit([](RawFile& r) { r.toc_fields = Bytes{0x05, 0xFF, 0xFF, 0xFF, 0xFF, 0x1F, 0}; }),
       StatusCode::kCorrupt, {"Plane_Field"}},
      {"extra count of 2^32-1", edit([](RawFile& r) { r.toc_fields = Bytes{0x05, 0x00, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F}; }),
       StatusCode::kCorrupt, {"toc", "extra chunks need"}},
      {"base size varint overflows 64 bits",
       edit([](RawFile& r) {
         Bytes t;
         for (int i = 0; i < 10; ++i) t.push_back(0xFF);
         t.push_back(0x01);
         t.push_back(0);
         t.push_back(0);
         r.toc_fields = t;
       }),
       StatusCode::kCorrupt, {"Base_Size"}},
      {"chunk sizes that overflow 64 bits together",
       edit([](RawFile& r) {
         ByteWriter t;
         t.write_varint(uint64_t(1) << 63);
         t.write_varint(2);  // one bit-plane
         t.write_varint(uint64_t(1) << 63);
         t.write_varint(0);
         r.toc_fields = t.take();
       }),
       StatusCode::kLimitExceeded, {"toc"}},
      {"a chunk cut inside its checksum",
       [&, valid_toc] { return Bytes(valid.begin(), valid.begin() + static_cast<std::ptrdiff_t>(valid_toc[2].offset - 2)); },
       StatusCode::kTruncated, {"checksum of chunk 2 (bit-plane 1)"}},
      {"NaN in the box", edit([nan](RawFile& r) { r.header.box_min[1] = nan; }), StatusCode::kCorrupt, {"header"}},
      {"infinite box", edit([inf](RawFile& r) { r.header.box_max[2] = inf; }), StatusCode::kCorrupt, {"header"}},
      {"box min > max", edit([](RawFile& r) { std::swap(r.header.box_min[0], r.header.box_max[0]); }),
       StatusCode::kCorrupt, {"header"}},
      {"Input_Face_Delta below -2V", edit([](RawFile& r) {
         r.header.input_vertex_count = 12;
         r.header.input_face_count = 20;
         Bytes h = header_fields(r.header);  // 12 vertices: one byte; delta zigzag(-4) = 7: one byte
         h[1] = 0x7F;                        // zigzag 127 = -64: 24 - 64 faces
         const Bytes t = toc_fields(r.chunks);
         h.insert(h.end(), t.begin(), t.end());
         r.body = h;
       }),
       StatusCode::kCorrupt, {"Input_Face_Delta"}},
      {"huge level count (31 > limit 10)", edit([](RawFile& r) { r.header.levels = 31; }), StatusCode::kLimitExceeded,
       {"31 levels"}},
      {"position bits 0", edit([](RawFile& r) { r.header.position_bits = 0; }), StatusCode::kCorrupt, {"header"}},
      {"unknown predictor id", edit([](RawFile& r) { r.header.predictor_id = 7; }),
       StatusCode::kUnsupportedFeature, {"predictor id 7"}},
      {"unknown normal id", edit([](RawFile& r) { r.header.normal_id = 5; }), StatusCode::kUnsupportedFeature,
       {"normal id 5"}},
      {"coder step NaN",
       edit([nan](RawFile& r) {
         uint64_t bits;
         std::memcpy(&bits, &nan, 8);
         for (int i = 0; i < 8; ++i) r.header.coder_params[i] = static_cast<uint8_t>(bits >> (8 * i));
       }),
       StatusCode::kCorrupt, {}},
      {"coder params of the wrong size", edit([](RawFile& r) { r.header.coder_params.push_back(0); }),
       StatusCode::kCorrupt, {}},
      {"coder params of format 0.3 (12 bytes)", edit([](RawFile& r) { r.header.coder_params.resize(12); }),
       StatusCode::kCorrupt, {"12 bytes"}},
      {"tangential weight above 64 eighths", edit([](RawFile& r) { r.header.coder_params[12] = 65; }),
       StatusCode::kCorrupt, {"tangential_eighths 65"}},
      {"tangential slope above 32 eighths", edit([](RawFile& r) { r.header.coder_params[13] = 33; }),
       StatusCode::kCorrupt, {"tangential_slope_eighths 33"}},
      {"tangential weight without tangential components", edit([](RawFile& r) {
         r.header.coder_params[11] = 0;
         r.header.coder_params[12] = 1;
       }),
       StatusCode::kCorrupt, {"tangential weight"}},
      {"tangential step overflows where the normal one does not",
       edit([](RawFile& r) {
         // Δ = 2^985, γ = 0: 2^31·s_j = 2^1016 is finite, 2^31·s_j^t = 2^(1016 + 8) is not.
         const double big = std::ldexp(1.0, 985);
         uint64_t bits;
         std::memcpy(&bits, &big, 8);
         for (int i = 0; i < 8; ++i) r.header.coder_params[i] = static_cast<uint8_t>(bits >> (8 * i));
         r.header.coder_params[8] = 0;
         r.header.coder_params[11] = 1;
         r.header.coder_params[12] = 64;
         r.header.coder_params[13] = 0;
       }),
       StatusCode::kCorrupt, {"tangential step overflows"}},
      {"head with extra bytes",
       edit([](RawFile& r) {
         Bytes b = head_body(r);
         b.push_back(0);
         r.body = b;
       }),
       StatusCode::kCorrupt, {"head"}},
      {"more bit-planes than the coder parameters announce", edit([](RawFile& r) { r.chunks.push_back(r.chunks.back()); }),
       StatusCode::kCorrupt, {"bit-plane chunks but the coder parameters announce"}},
      {"reserved chunk type 0", edit([](RawFile& r) { r.chunks.push_back(RawChunk{0, 0, {1, 2}}); }),
       StatusCode::kCorrupt, {"type 0"}},
      {"a second base mesh after the bit-planes", edit([](RawFile& r) { r.chunks.push_back(r.chunks[0]); }),
       StatusCode::kCorrupt, {"implicit"}},
      {"a bit-plane after another chunk type",
       edit([](RawFile& r) { r.chunks.push_back(RawChunk{3, 0, {1}}); r.chunks.push_back(r.chunks[1]); }),
       StatusCode::kCorrupt, {"implicit"}},
      {"a bit-plane in place of the base mesh", edit([](RawFile& r) { r.chunks[0] = r.chunks[1]; }),
       StatusCode::kCorrupt, {"base mesh"}},
      {"partial last bit-plane whose bytes are a prefix", edit([](RawFile& r) {
         r.chunks.back().flags = kChunkFlagPartial;
         r.chunks.back().payload.resize(r.chunks.back().payload.size() / 2);
       }),
       StatusCode::kOk, {}},
      {"base mesh checksum mismatch", edit([](RawFile& r) { r.chunks[0].bad_checksum = true; }), StatusCode::kCorrupt,
       {"chunk 0 (base mesh", "checksum mismatch"}},
      {"bit-plane checksum mismatch names the chunk", edit([](RawFile& r) { r.chunks[3].bad_checksum = true; }),
       StatusCode::kCorrupt, {"chunk 3 (bit-plane 2)", "checksum mismatch"}},
      {"flipped bit in a bit-plane payload", edit([](RawFile& r) { r.chunks[5].payload[0] ^= 0x40; r.chunks[5].bad_checksum = false; }),
       StatusCode::kOk, {}},  // checksum recomputed: valid container, different (still safe) coefficients
      {"trailing garbage", [&] { Bytes b = valid; b.push_back(0); return b; }, StatusCode::kCorrupt,
       {"1 trailing bytes"}},
      {"a second file appended", [&] { Bytes b = valid; b.insert(b.end(), valid.begin(), valid.end()); return b; },
       StatusCode::kCorrupt, {"trailing bytes"}},
      {"unknown chunk type is skipped", edit([](RawFile& r) { r.chunks.push_back(RawChunk{200, 0, {9, 9, 9}}); }),
       StatusCode::kOk, {}},
      {"rate-distortion table chunk is ignored", edit([](RawFile& r) { r.chunks.push_back(RawChunk{4, 0, {1, 1, 2}}); }),
       StatusCode::kOk, {}},
      {"malformed rate-distortion table", edit([](RawFile& r) { r.chunks.push_back(RawChunk{4, 0, {1, 0, 2}}); }),
       StatusCode::kCorrupt, {"Rd_Chunk_Step"}},
      {"metadata chunk is ignored", edit([](RawFile& r) { r.chunks.push_back(RawChunk{3, 0, {'k', '=', 'v'}}); }),
       StatusCode::kOk, {}},
      {"base mesh with an out-of-range index",
       edit([&](RawFile& r) {
         std::vector<Face> f = ico_faces;
         f[3][1] = 13;  // 12 vertices; 4 index bits hold 13
         r.chunks[0].payload = raw_base_chunk(q, f, r.header.position_bits);
       }),
       StatusCode::kCorrupt, {"13"}},
      {"non-manifold base mesh (a face repeated with its orientation flipped)",
       edit([&](RawFile& r) {
         std::vector<Face> f = ico_faces;
         f[0] = {f[1][0], f[1][2], f[1][1]};
         r.chunks[0].payload = raw_base_chunk(q, f, r.header.position_bits);
       }),
       StatusCode::kCorrupt, {}},
      {"base mesh with a vertex count above the limit", [&] { return valid; }, StatusCode::kLimitExceeded, {},
       [](DecoderOptions& o) { o.limits.max_base_vertices = 8; }},
      {"levels x base above max_output_vertices", [&] { return valid; }, StatusCode::kLimitExceeded,
       {"2 levels over a 12-vertex base give 162 vertices"}, [](DecoderOptions& o) { o.limits.max_output_vertices = 100; }},
      {"levels above the configured limit", [&] { return valid; }, StatusCode::kLimitExceeded, {"2 levels"},
       [](DecoderOptions& o) { o.limits.max_levels = 1; }},
      {"file larger than the byte limit", [&] { return valid; }, StatusCode::kLimitExceeded, {"exceed"},
       [](DecoderOptions& o) { o.limits.max_file_bytes = 100; }},
      {"chunk larger than the limit", [&] { return valid; }, StatusCode::kLimitExceeded, {"limit"},
       [](DecoderOptions& o) { o.limits.max_chunk_bytes = 8; }},
      {"head larger than the limit", [&] { return valid; }, StatusCode::kLimitExceeded, {"head is"},
       [](DecoderOptions& o) { o.limits.max_header_bytes = 40; }},
      {"more chunks than the limit", [&] { return valid; }, StatusCode::kLimitExceeded, {"chunks, limit 3"},
       [](DecoderOptions& o) { o.limits.max_chunk_count = 3; }},
  };
  // Every reserved bit on its own: 8 file flag bits, 7 coder-parameter flag
  // bits (chunk flags have no reserved bits on disk any more: Partial is the
  // low bit of Plane_Field).
  for (int bit = 0; bit < 8; ++bit) {
    cases.push_back({"reserved file flag bit", edit([bit](RawFile& r) { r.preamble[10] = uint8_t(1u << bit); }),
                     StatusCode::kCorrupt, {"reserved file flag"}});
    if (bit == 0) continue;
    cases.push_back({"reserved coder flag bit",
                     edit([bit](RawFile& r) { r.header.coder_params[11] |= uint8_t(1u << bit); }), StatusCode::kCorrupt,
                     {}});
  }

  StatusOr<DecodeResult> reference = decode_buffer(valid.data(), valid.size());
  REQUIRE(reference.is_ok());
  for (const HostileCase& c : cases) {
    DecoderOptions options;
    if (c.options) c.options(options);
    const Bytes file = c.make();
    StatusOr<DecodeResult> d = decode_buffer(file.data(), file.size(), options);
    const Status s = d.is_ok() ? d->stream_status : d.status();
    INFO(c.name << ": " << s.to_string());
    CHECK(s.code() == c.code);
    CHECK(has_words(s.message(), c.words));
    // The byte-at-a-time streaming decoder agrees.
    const Status b = decode_bytewise(file, options);
    INFO("bytewise: " << b.to_string());
    CHECK(b.code() == c.code);
    if (d.is_ok() && c.code == StatusCode::kOk && std::string(c.name).find("skipped") != std::string::npos)
      CHECK(same_mesh(d->mesh, reference->mesh));
    if (d.is_ok() && std::string(c.name).find("ignored") != std::string::npos) CHECK(same_mesh(d->mesh, reference->mesh));
  }
}

TEST_CASE("truncation at every chunk boundary: nothing before the base mesh, then the best mesh so far",
          "[hostile][truncation]") {
  const Bytes& file = ico().file;
  ParsedContainer p;
  REQUIRE(parse_container(file.data(), file.size(), DecodeLimits(), &p).is_ok());
  // Cut points: the end of the header, inside and at the end of the TOC, and
  // for each chunk its first byte, its middle and its end (± 1 byte).
  std::vector<size_t> cuts = {0, 1, 11, 12, static_cast<size_t>(p.chunk_area_offset) - 1,
                              static_cast<size_t>(p.chunk_area_offset)};
  for (const ChunkInfo& c : p.toc) {
    const size_t begin = static_cast<size_t>(c.offset), end = static_cast<size_t>(c.offset + c.size);
    for (size_t cut : {begin + 1, (begin + end) / 2, end - 1, end, end + 1})
      if (cut <= file.size()) cuts.push_back(cut);
  }
  const size_t base_end = static_cast<size_t>(p.toc[0].offset + p.toc[0].size);
  int last_planes = -1;
  for (size_t cut : cuts) {
    INFO("prefix of " << cut << " bytes of " << file.size());
    const Bytes prefix(file.begin(), file.begin() + cut);  // own allocation: over-reads are caught
    StatusOr<DecodeResult> d = decode_buffer(prefix.data(), prefix.size());
    if (cut < base_end) {
      REQUIRE_FALSE(d.is_ok());
      CHECK(d.status().code() == StatusCode::kTruncated);
      CHECK(has_words(d.status().message(), {"input ends"}));
      continue;
    }
    REQUIRE(d.is_ok());
    if (cut == file.size()) {
      CHECK(d->stream_status.is_ok());
    } else {
      CHECK(d->stream_status.code() == StatusCode::kTruncated);
    }
    // The planes complete in the prefix, never fewer than before.
    int complete = 0;
    for (size_t i = 1; i < p.toc.size(); ++i)
      if (p.toc[i].offset + p.toc[i].size <= cut) ++complete;
    CHECK(d->planes_done == complete);
    CHECK(d->planes_done >= last_planes);
    last_planes = d->planes_done;
    CHECK(d->mesh.faces.size() == 20u << (2 * d->level));
    // A stream streamed and closed at the same point agrees.
    CHECK(decode_bytewise(prefix, DecoderOptions()).code() == d->stream_status.code());
  }
}

TEST_CASE("a corrupt chunk is named, and salvage keeps the verified prefix", "[hostile][salvage]") {
  ParsedContainer p;
  REQUIRE(parse_container(ico().file.data(), ico().file.size(), DecodeLimits(), &p).is_ok());
  for (size_t bad = 1; bad < p.toc.size(); ++bad) {
    // One flipped bit in the middle of the chunk; its stored checksum kept.
    Bytes file = ico().file;
    file[static_cast<size_t>(p.toc[bad].offset + p.toc[bad].size / 2)] ^= 0x01;
    const std::string name = describe_chunk(p.toc, bad);
    INFO("flipped a bit in " << name);
    StatusOr<DecodeResult> strict = decode_buffer(file.data(), file.size());
    REQUIRE_FALSE(strict.is_ok());
    CHECK(strict.status().code() == StatusCode::kCorrupt);
    CHECK(has_words(strict.status().message(), {name, "checksum mismatch"}));

    DecoderOptions salvage;
    salvage.salvage = true;
    StatusOr<DecodeResult> kept = decode_buffer(file.data(), file.size(), salvage);
    REQUIRE(kept.is_ok());
    CHECK(kept->stream_status.code() == StatusCode::kCorrupt);
    CHECK(kept->planes_done == static_cast<int>(bad) - 1);
    // Identical to decoding the prefix that ends just before the corrupt chunk.
    const Bytes prefix(ico().file.begin(), ico().file.begin() + static_cast<size_t>(p.toc[bad].offset));
    StatusOr<DecodeResult> cut = decode_buffer(prefix.data(), prefix.size());
    REQUIRE(cut.is_ok());
    CHECK(same_mesh(kept->mesh, cut->mesh));
  }
}

// ------------------------------------------------------------ the command line

#ifdef NMC_EXE
namespace {


void spit(const std::string& path, const Bytes& bytes) { nmc::test::spit(path, std::string(bytes.begin(), bytes.end())); }
using nmc::test::exists;
using nmc::test::list_dir;

struct Run {
  int exit_code = -1;
  std::string err;
};
// Runs `nmc ARGS` (stdin from `in` if given), capturing stderr.
Run run_nmc(const TempDir& dir, const std::string& args, const std::string& in = "") {
  const std::string err = dir.file(".stderr");
  std::string cmd = std::string("'") + NMC_EXE + "' " + args + " >/dev/null 2>'" + err + "'";
  if (!in.empty()) cmd += " <'" + in + "'";
  const int rc = std::system(cmd.c_str());
  Run r;
  r.exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.err = slurp(err);
  std::remove(err.c_str());
  return r;
}
bool one_line(const std::string& s) { return !s.empty() && s.back() == '\n' && s.find('\n') == s.size() - 1; }

}  // namespace

TEST_CASE("hostile meshes through the CLI: exit 1, one line, no output, existing output untouched", "[hostile][cli]") {
  struct MeshCase {
    const char* name;
    const char* file;
    std::string text;
    std::vector<std::string> words;
  };
  const std::vector<MeshCase> cases = {
      {"non-manifold edge (two tetrahedra sharing an edge)", "fin.off",
       "OFF\n6 8 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n0 -1 0\n0 0 -1\n"
       "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n3 0 4 1\n3 0 1 5\n3 0 5 4\n3 1 4 5\n",
       {"non-manifold"}},
      {"boundary (an open tetrahedron)", "open.off", "OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n",
       {"boundary edge"}},
      {"empty mesh", "empty.off", "OFF\n0 0 0\n", {"empty"}},
      {"NaN coordinate", "nan.off", "OFF\n4 4 0\n0 0 0\nnan 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
       {"non-finite"}},
      {"polygon soup (triangles sharing no vertex)", "soup.off",
       "OFF\n6 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 1\n0 1 1\n3 0 1 2\n3 3 4 5\n", {"boundary edge"}},
      {"index out of range", "index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n", {"references vertex 9"}},
      {"not a mesh at all", "garbage.obj", std::string("\x8bNMC\x01\x02 binary junk\n"), {}},
  };
  TempDir dir("nmc-test-hostile");
  for (const MeshCase& c : cases) {
    INFO(c.name);
    const std::string in = dir.file(c.file);
    spit(in, c.text);
    // A fresh output name: nothing may appear.
    const std::vector<std::string> before = list_dir(dir.path);
    Run r = run_nmc(dir, "encode '" + in + "' '" + dir.file("out.nmc") + "'");
    INFO("stderr: " << r.err);
    CHECK(r.exit_code == 1);
    CHECK(one_line(r.err));
    CHECK(r.err.rfind("nmc encode: ", 0) == 0);
    CHECK(has_words(r.err, c.words));
    CHECK(list_dir(dir.path) == before);  // no output, no temporary left behind
    // A pre-existing output stays byte-identical.
    const std::string precious = dir.file("precious.nmc");
    spit(precious, std::string("precious bytes\n"));
    r = run_nmc(dir, "encode '" + in + "' '" + precious + "'");
    CHECK(r.exit_code == 1);
    CHECK(slurp(precious) == "precious bytes\n");
    std::remove(precious.c_str());
  }
  // Polygon soup that only needs its coincident STL vertices merged is handled.
  const std::string stl = dir.file("soup.stl");
  spit(stl,
       "solid t\nfacet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\n"
       "facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\n"
       "facet normal -1 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\nvertex 0 1 0\nendloop\nendfacet\n"
       "facet normal 1 1 1\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid t\n");
  const Run ok = run_nmc(dir, "check '" + stl + "'");
  INFO("check stderr: " << ok.err);
  CHECK(ok.exit_code == 0);
}

// CLI11 reads "nan" and "inf" as doubles and its range checks let NaN through,
// so main refuses every non-finite value of a floating-point option itself
// (cli.h non_finite_option_value): a usage error naming the option, before
// any input is read or output written.
TEST_CASE("non-finite option values: exit 2, one line naming the option, no output", "[hostile][cli]") {
  TempDir dir("nmc-test-nonfinite");
  const std::string in = dir.file("tet.off");
  spit(in, "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  const std::string obj = dir.file("out.obj"), nmc = dir.file("out.nmc");
  struct OptionCase {
    std::string args, option;
  };
  const std::vector<OptionCase> cases = {
      {"remesh '" + in + "' '" + obj + "' --untangle-max-shift nan", "--untangle-max-shift"},
      {"remesh '" + in + "' '" + obj + "' --finest-line-tolerance -inf", "--finest-line-tolerance"},
      {"encode '" + in + "' '" + nmc + "' --kappa 0.3,nan", "--kappa"},
      {"encode '" + in + "' '" + nmc + "' --bpv inf", "--bpv"},
  };
  const std::vector<std::string> before = list_dir(dir.path);
  for (const OptionCase& c : cases) {
    INFO(c.args);
    const Run r = run_nmc(dir, c.args);
    INFO("stderr: " << r.err);
    CHECK(r.exit_code == 2);
    CHECK(one_line(r.err));
    CHECK(has_words(r.err, {c.option, "not a finite number"}));
    CHECK(list_dir(dir.path) == before);
  }
  // A finite value of the same option still runs.
  const Run ok = run_nmc(dir, "remesh '" + in + "' '" + obj + "' --levels 1 --untangle-max-shift 0.5");
  INFO("stderr: " << ok.err);
  CHECK(ok.exit_code == 0);
}

TEST_CASE("hostile .nmc through nmc decode: no partial output; truncated stdin equals --bytes", "[hostile][cli]") {
  TempDir dir("nmc-test-hostile");
  const Bytes& file = ico().file;
  const std::string full = dir.file("ico.nmc");
  spit(full, file);
  ParsedContainer p;
  REQUIRE(parse_container(file.data(), file.size(), DecodeLimits(), &p).is_ok());

  // A corrupt bit-plane: exit 1 naming the chunk, no output; --salvage writes the prefix.
  Bytes bad = file;
  bad[static_cast<size_t>(p.toc[3].offset)] ^= 0x80;
  const std::string corrupt = dir.file("corrupt.nmc");
  spit(corrupt, bad);
  const std::string precious = dir.file("precious.off");
  spit(precious, std::string("keep me\n"));
  const std::vector<std::string> before = list_dir(dir.path);
  Run r = run_nmc(dir, "decode '" + corrupt + "' '" + dir.file("out.off") + "'");
  INFO("stderr: " << r.err);
  CHECK(r.exit_code == 1);
  CHECK(one_line(r.err));
  CHECK(has_words(r.err, {"nmc decode: ", "chunk 3 (bit-plane 2)", "checksum mismatch"}));
  r = run_nmc(dir, "decode '" + corrupt + "' '" + precious + "'");
  CHECK(r.exit_code == 1);
  CHECK(slurp(precious) == "keep me\n");
  CHECK(list_dir(dir.path) == before);
  r = run_nmc(dir, "decode --salvage '" + corrupt + "' '" + dir.file("salvaged.off") + "'");
  CHECK(r.exit_code == 0);
  CHECK(has_words(r.err, {"warning"}));
  CHECK(exists(dir.file("salvaged.off")));

  // Not a .nmc file at all; an empty one.
  spit(dir.file("text.nmc"), std::string("OFF\n3 1 0\n"));
  r = run_nmc(dir, "decode '" + dir.file("text.nmc") + "' '" + dir.file("t.off") + "'");
  CHECK(r.exit_code == 1);
  CHECK(has_words(r.err, {"magic"}));
  CHECK_FALSE(exists(dir.file("t.off")));
  spit(dir.file("empty.nmc"), std::string());
  r = run_nmc(dir, "decode '" + dir.file("empty.nmc") + "' '" + dir.file("e.off") + "'");
  CHECK(r.exit_code == 1);
  CHECK(one_line(r.err));
  CHECK_FALSE(exists(dir.file("e.off")));

  // A stream truncated in the middle of a bit-plane, through stdin, against --bytes N.
  const size_t n = static_cast<size_t>(p.toc[4].offset + p.toc[4].size / 2);
  const std::string head = dir.file("head.nmc");
  spit(head, Bytes(file.begin(), file.begin() + n));
  r = run_nmc(dir, "decode - '" + dir.file("stdin.off") + "'", head);
  INFO("stdin stderr: " << r.err);
  CHECK(r.exit_code == 0);
  CHECK(has_words(r.err, {"warning", "truncated"}));
  const Run cut = run_nmc(dir, "decode --bytes " + std::to_string(n) + " '" + full + "' '" + dir.file("bytes.off") + "'");
  CHECK(cut.exit_code == 0);
  const std::string a = slurp(dir.file("stdin.off")), b = slurp(dir.file("bytes.off"));
  CHECK(!a.empty());
  CHECK(a == b);
}
#endif
