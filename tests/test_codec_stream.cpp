// End-to-end codec tests on exact normal meshes (no remesher): encode →
// container → streaming decode, every prefix, byte-at-a-time feeding, budget
// cuts, determinism, and the encoder's reconstruction against the decoder's.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "normal_mesh_fixture.h"
#include "nmc/codec.h"
#include "shapes.h"

using namespace nmc;

namespace {

struct Fixture {
  test::ExactNormalMesh exact;
  EncodeInput input;
};

Fixture make_fixture(const TriMesh& raw_base, int levels, int bits = 16) {
  BoundingBox box = bounding_box(raw_base.points);
  const Vec3 pad = (box.max - box.min) * 0.1;
  box.min -= pad;
  box.max += pad;
  TriMesh base = raw_base;
  quantize_mesh_positions(base, make_position_grid(box, bits));
  Fixture f{test::make_exact_normal_mesh(base, levels, test::smooth_offset(0.03, 3.0)), {}};
  f.input.base = base;
  f.input.finest_points = f.exact.finest_points;
  f.input.levels = levels;
  f.input.input_vertices = f.exact.finest_points.size();
  f.input.input_faces = f.exact.hierarchy.finest().faces.size();
  f.input.input_box = box;
  f.input.position_bits = bits;
  return f;
}

double max_distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  REQUIRE(a.size() == b.size());
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, norm(a[i] - b[i]));
  return m;
}

bool same_mesh(const TriMesh& a, const TriMesh& b) {
  return a.faces == b.faces && a.points.size() == b.points.size() &&
         (a.points.empty() || std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(Vec3)) == 0);
}

// The first a.size() points of b... the base vertices lead every level's points.
bool same_points_prefix(const std::vector<Vec3>& level_points, const std::vector<Vec3>& base) {
  if (level_points.size() < base.size()) return false;
  return std::memcmp(level_points.data(), base.data(), base.size() * sizeof(Vec3)) == 0;
}

std::vector<uint8_t> encode_file(const Fixture& f, const EncodeOptions& o = {}, uint64_t max_bytes = 0) {
  StatusOr<EncodedStream> s = encode_stream(f.input, o);
  REQUIRE(s.is_ok());
  StatusOr<std::vector<uint8_t>> file = write_stream(*s, max_bytes);
  REQUIRE(file.is_ok());
  return *file;
}

}  // namespace

TEST_CASE("full decode reproduces the normal mesh within the finest quantization step", "[codec]") {
  // The default tangential weight, and none (tangential steps equal to the normal one).
  for (const int slope_eighths : {ZerotreeOptions().tangential_slope_eighths, 0})
  for (const TriMesh& base : {test::icosahedron(), test::torus(6, 4)}) {
    Fixture f = make_fixture(base, 4);
    EncodeOptions o;
    o.coder.tangential_slope_eighths = slope_eighths;
    StatusOr<EncodedStream> s = encode_stream(f.input, o);
    REQUIRE(s.is_ok());
    StatusOr<std::vector<uint8_t>> file = write_stream(*s);
    REQUIRE(file.is_ok());
    StatusOr<DecodeResult> d = decode_buffer(file->data(), file->size());
    REQUIRE(d.is_ok());
    CHECK(d->stream_status.is_ok());
    CHECK(d->level == 4);
    CHECK(d->mesh.faces == f.exact.hierarchy.finest().faces);
    // Closed loop: every vertex is off by its own quantization error only,
    // half a step in each component of its frame, and the finest level has the
    // largest steps: normal s_3, tangential s_3^t (spec/04 §2).
    const double normal_step = level_step(s->coefficients.params, 3);
    const double tangential_step = component_step(s->coefficients.params, 3, 1);
    const double bound = 0.5 * std::sqrt(normal_step * normal_step + 2 * tangential_step * tangential_step);
    const double err = max_distance(d->mesh.points, f.exact.finest_points);
    INFO("max vertex error " << err << ", finest steps " << normal_step << ", " << tangential_step);
    CHECK(err <= bound);
    // Base is bit-exact.
    for (size_t v = 0; v < f.input.base.points.size(); ++v) CHECK(d->mesh.points[v] == f.input.base.points[v]);
  }
}

TEST_CASE("the encoder is deterministic", "[codec]") {
  Fixture f = make_fixture(test::icosahedron(), 3);
  CHECK(encode_file(f) == encode_file(f));
}

TEST_CASE("decoder output at each bit-plane equals the encoder's own reconstruction", "[codec]") {
  Fixture f = make_fixture(test::icosahedron(), 3);
  StatusOr<EncodedStream> s = encode_stream(f.input);
  REQUIRE(s.is_ok());
  std::vector<uint8_t> file = *write_stream(*s);
  ParsedContainer parsed;
  REQUIRE(parse_container(file.data(), file.size(), DecodeLimits(), &parsed).is_ok());
  const std::vector<uint64_t> ends = plane_end_offsets(*s);
  REQUIRE(ends.size() == s->coefficients.planes.size());
  REQUIRE(ends.size() > 3);
  for (size_t k = 0; k < ends.size(); ++k) {
    // The file through chunk k + 1 (ends[k] counts payload bytes; the TOC has the offsets).
    REQUIRE(ends[k] == parsed.toc[k + 1].offset + parsed.toc[k + 1].size - parsed.chunk_area_offset - 4 * (k + 2));
    const size_t prefix = static_cast<size_t>(parsed.toc[k + 1].offset + parsed.toc[k + 1].size);
    std::vector<uint8_t> cut(file.begin(), file.begin() + prefix);
    StatusOr<DecodeResult> d = decode_buffer(cut.data(), cut.size());
    REQUIRE(d.is_ok());
    CHECK(d->planes_done == static_cast<int>(k + 1));
    const TriMesh expect = reconstruct_at_planes(*s, f.exact.hierarchy, static_cast<int>(k + 1), d->level);
    CHECK(same_mesh(d->mesh, expect));
  }
}

TEST_CASE("every prefix decodes: nothing before the base mesh, a valid coarser mesh after", "[codec][prefix]") {
  Fixture f = make_fixture(test::torus(6, 4), 3);
  const std::vector<uint8_t> file = encode_file(f);
  const size_t faces0 = f.input.base.faces.size();
  bool seen_mesh = false;
  size_t last_planes = 0;
  for (size_t n = 0; n <= file.size(); ++n) {
    std::vector<uint8_t> cut(file.begin(), file.begin() + n);  // own allocation: ASan sees over-reads
    StatusOr<DecodeResult> d = decode_buffer(cut.data(), cut.size());
    if (!d.is_ok()) {
      INFO("prefix " << n << ": " << d.status().to_string());
      CHECK(d.status().code() == StatusCode::kTruncated);
      CHECK_FALSE(seen_mesh);
      continue;
    }
    seen_mesh = true;
    CHECK((n == file.size()) == d->stream_status.is_ok());
    CHECK(d->mesh.faces.size() == (faces0 << (2 * d->level)));
    for (const Vec3& p : d->mesh.points) REQUIRE(std::isfinite(p.x + p.y + p.z));
    CHECK(static_cast<size_t>(d->planes_done) >= last_planes);
    last_planes = d->planes_done;
  }
  CHECK(seen_mesh);
}

TEST_CASE("feeding one byte at a time gives the same meshes at every event as all at once", "[codec][stream]") {
  Fixture f = make_fixture(test::icosahedron(), 3);
  const std::vector<uint8_t> file = encode_file(f);
  auto run = [&](size_t piece) {
    std::vector<std::pair<DecodeEvent, TriMesh>> seen;
    StreamDecoder dec;
    for (size_t at = 0; at < file.size(); at += piece) {
      REQUIRE(dec.feed(file.data() + at, std::min(piece, file.size() - at)).is_ok());
      DecodeEvent ev;
      while (dec.next_event(&ev)) seen.emplace_back(ev, dec.has_mesh() ? dec.current_mesh() : TriMesh());
    }
    CHECK(dec.finish().is_ok());
    return seen;
  };
  const auto whole = run(file.size());
  const auto bytes = run(1);
  // All at once, every event fires after the whole input, so compare the
  // event sequence and the final meshes; byte-wise, each event's mesh must
  // equal a decode of exactly the bytes up to that point, which the prefix
  // test covers. Here: same events, same last mesh.
  REQUIRE(whole.size() == bytes.size());
  for (size_t i = 0; i < whole.size(); ++i) CHECK(whole[i].first == bytes[i].first);
  CHECK(same_mesh(whole.back().second, bytes.back().second));
  CHECK(whole.back().first == DecodeEvent::kEnd);
}

TEST_CASE("a byte-at-a-time mesh equals the one-shot decode of the same prefix", "[codec][stream]") {
  Fixture f = make_fixture(test::icosahedron(), 3);
  const std::vector<uint8_t> file = encode_file(f);
  StreamDecoder dec;
  size_t checked = 0;
  for (size_t n = 0; n < file.size(); ++n) {
    REQUIRE(dec.feed(file.data() + n, 1).is_ok());
    if (!dec.has_mesh() || n % 37 != 0) continue;
    std::vector<uint8_t> cut(file.begin(), file.begin() + n + 1);
    StatusOr<DecodeResult> d = decode_buffer(cut.data(), cut.size());
    REQUIRE(d.is_ok());
    CHECK(same_mesh(dec.current_mesh(), d->mesh));
    ++checked;
  }
  CHECK(checked > 10);
}

TEST_CASE("an encode cut to a byte budget is a complete file within the budget", "[codec]") {
  Fixture f = make_fixture(test::icosahedron(), 4);
  const std::vector<uint8_t> full = encode_file(f);
  double last_err = 1e300;
  for (uint64_t budget : {full.size() / 8, full.size() / 4, full.size() / 2, full.size() - 7, full.size() + 100}) {
    const std::vector<uint8_t> file = encode_file(f, {}, budget);
    CHECK(file.size() <= std::max<uint64_t>(budget, 0));
    StatusOr<DecodeResult> d = decode_buffer(file.data(), file.size());
    REQUIRE(d.is_ok());
    CHECK(d->stream_status.is_ok());  // complete, not truncated
    const TriMesh m = d->mesh;
    DecoderOptions force;
    force.force_level = 4;
    StatusOr<DecodeResult> full_level = decode_buffer(file.data(), file.size(), force);
    REQUIRE(full_level.is_ok());
    const double err = max_distance(full_level->mesh.points, f.exact.finest_points);
    CHECK(err <= last_err * 1.0000001);
    last_err = err;
  }
}

TEST_CASE("an already remeshed mesh is recognised with its base and levels", "[codec]") {
  Fixture f = make_fixture(test::torus(6, 4), 3);
  TriMesh fine{f.exact.finest_points, f.exact.hierarchy.finest().faces};
  int levels = -1;
  StatusOr<RemeshedInput> r = recognize_semi_regular_any(fine, &levels);
  REQUIRE(r.is_ok());
  CHECK(levels == 3);
  CHECK(r->base.faces == f.input.base.faces);
  CHECK(r->base.points == f.input.base.points);
  TriMesh shuffled = fine;
  std::swap(shuffled.faces[5], shuffled.faces[77]);
  CHECK_FALSE(recognize_semi_regular_any(shuffled, &levels).is_ok());
}

TEST_CASE("format 0.3: progressive base precision: the whole stream is exact, prefixes inside the refinement "
          "bits decode, a short chunk is corrupt", "[codec][progressive]") {
  Fixture f = make_fixture(test::icosahedron(), 3);
  EncodeOptions off;
  off.progressive_base = false;
  StatusOr<EncodedStream> on_s = encode_stream(f.input), off_s = encode_stream(f.input, off);
  REQUIRE(on_s.is_ok());
  REQUIRE(off_s.is_ok());
  const BaseRefinement& r = on_s->base_refinement;
  REQUIRE(r.bits > 0);
  CHECK(off_s->base_refinement.bits == 0);
  // (The chunk need not shrink here: zstd packs the icosahedron's symmetric
  // coordinates, low bits included; test_base_mesh checks method 2.)
  INFO("base chunk " << on_s->base_chunk.size() << " bytes with " << r.bits << " refinement bits, "
                     << off_s->base_chunk.size() << " without");
  const std::vector<uint8_t> file = *write_stream(*on_s), flat = *write_stream(*off_s);
  StatusOr<DecodeResult> a = decode_buffer(file.data(), file.size()), b = decode_buffer(flat.data(), flat.size());
  REQUIRE(a.is_ok());
  REQUIRE(b.is_ok());
  CHECK(same_mesh(a->mesh, b->mesh));  // every bit arrives: the format 0.2 reconstruction bit for bit

  // Prefixes ending inside the first chunk with refinement bytes.
  ParsedContainer parsed;
  REQUIRE(parse_container(file.data(), file.size(), DecodeLimits(), &parsed).is_ok());
  const int P = on_s->coefficients.params.plane_count;
  const size_t V0 = f.input.base.points.size();
  int k = 0;
  while (k < P && refinement_bytes_in_plane(r, V0, k, P) == 0) ++k;
  REQUIRE(k < P);
  const ChunkInfo& chunk = parsed.toc[size_t(k) + 1];  // chunk 0 is the base mesh
  const uint64_t R = refinement_bytes_in_plane(r, V0, k, P);
  const PositionGrid grid = position_grid(parsed.header);
  const int before = refinement_bits_known(r, k, P);
  const std::vector<Vec3> start = refined_base_points(grid, on_s->base_q, r, before);
  const std::vector<Vec3> end = refined_base_points(grid, on_s->base_q, r, refinement_bits_known(r, k + 1, P));
  for (uint64_t n = 0; n <= R; ++n) {
    std::vector<uint8_t> cut(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(chunk.offset + n));
    StatusOr<DecodeResult> d = decode_buffer(cut.data(), cut.size());
    REQUIRE(d.is_ok());
    CHECK(d->stream_status.code() == StatusCode::kTruncated);
    // A pass (one bit of every coordinate) counts once its last bit is there.
    const int known = std::min<int>(refinement_bits_known(r, k + 1, P), before + int(8 * n / (3 * V0)));
    CHECK(same_points_prefix(d->mesh.points, refined_base_points(grid, on_s->base_q, r, known)));
    if (n == R) CHECK(same_points_prefix(d->mesh.points, end));
    if (n == 0) CHECK(same_points_prefix(d->mesh.points, start));
  }
  // The same chunk complete (no Partial flag) but shorter than its refinement.
  std::vector<ChunkPayload> chunks;
  for (size_t i = 0; i < parsed.toc.size(); ++i) {
    ChunkPayload c{parsed.toc[i].type, std::vector<uint8_t>(parsed.chunks[i].data, parsed.chunks[i].data + parsed.chunks[i].size)};
    if (i == size_t(k) + 1) c.bytes.resize(static_cast<size_t>(R - 1));
    chunks.push_back(std::move(c));
  }
  StatusOr<std::vector<uint8_t>> bad = write_container(parsed.header, chunks);
  REQUIRE(bad.is_ok());
  StatusOr<DecodeResult> d = decode_buffer(bad->data(), bad->size());
  REQUIRE_FALSE(d.is_ok());
  CHECK(d.status().code() == StatusCode::kCorrupt);
  CHECK(d.status().message().find("base refinement needs") != std::string::npos);
}
