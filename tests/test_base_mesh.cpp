// The base mesh chunk (spec/02-base-mesh.md): grid arithmetic, quantization
// error, bit-exact round trips of methods 0–2 (method 2 over every genus and
// several components, and inside a whole stream), and hostile chunks rejected
// with the right code.
#include <catch2/catch.hpp>

#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "nmc/codec/base_mesh.h"
#include "nmc/codec/decoder.h"
#include "nmc/codec/encoder.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/format/byte_io.h"
#include "normal_mesh_fixture.h"
#include "shapes.h"

using namespace nmc;

namespace {

using Bytes = std::vector<uint8_t>;

PositionGrid grid_for(const TriMesh& m, int bits) { return make_position_grid(bounding_box(m.points), bits); }

// Snapped copy of a shape, as the remesher hands it to the encoder.
TriMesh snapped(TriMesh m, const PositionGrid& g) {
  quantize_mesh_positions(m, g);
  return m;
}

// A raw (method 0) chunk from integer positions and arbitrary faces, written
// from spec/02 §3 independently of encode_base_mesh.
Bytes raw_chunk(const std::vector<std::array<uint32_t, 3>>& q, const std::vector<Face>& faces, int bits,
                int index_bits_override = -1) {
  ByteWriter w;
  w.write_varint(q.size());
  w.write_varint(faces.size());
  w.write_u8(0);
  w.write_u8(0);  // Refine_Bits (format 0.3)
  int b = 0;
  while ((uint64_t(1) << b) < q.size()) ++b;
  if (index_bits_override >= 0) b = index_bits_override;
  BitWriter bw;
  for (const auto& p : q)
    for (int i = 0; i < 3; ++i) bw.write_bits(p[i], bits);
  for (const Face& f : faces)
    for (int k = 0; k < 3; ++k) bw.write_bits(f[k], b);
  w.write_bytes(bw.finish());
  return w.take();
}

std::vector<std::array<uint32_t, 3>> quantized(const TriMesh& m, const PositionGrid& g) {
  std::vector<std::array<uint32_t, 3>> q;
  for (const Vec3& p : m.points) q.push_back(quantize_position(g, p));
  return q;
}

TriMesh tetrahedron() {
  TriMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

// Every proper prefix of a complete chunk fails; every single-bit flip is
// either rejected or decodes to a valid mesh (a position moved, or the
// connectivity became another valid closed manifold) with finite points.
void check_prefixes_and_flips(const Bytes& chunk, const PositionGrid& g) {
  for (size_t n = 0; n < chunk.size(); ++n) {
    Bytes prefix(chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n));
    CHECK_FALSE(decode_base_mesh(prefix.data(), prefix.size(), g, DecodeLimits()).is_ok());
  }
  size_t accepted = 0;
  for (size_t bit = 0; bit < chunk.size() * 8; ++bit) {
    Bytes b = chunk;
    b[bit / 8] ^= uint8_t(1u << (bit % 8));
    StatusOr<TriMesh> r = decode_base_mesh(b.data(), b.size(), g, DecodeLimits());
    if (!r.is_ok()) continue;
    ++accepted;
    for (const Vec3& p : r->points) CHECK((std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)));
    CHECK(mesh_topology(*r).euler_characteristic % 2 == 0);
  }
  INFO("accepted flips: " << accepted);
  CHECK(accepted < chunk.size() * 8);
}

}  // namespace

TEST_CASE("spec/02 §2: the grid is origin = box.min, step = largest side / (2^B - 1)", "[base_mesh]") {
  BoundingBox box;
  box.min = {-1.5, 0.25, 3.0};
  box.max = {0.5, 4.25, 3.5};
  for (int bits : {1, 8, 12, 16, 31}) {
    const PositionGrid g = make_position_grid(box, bits);
    CHECK(g.origin == box.min);
    CHECK(g.step == 4.0 / double((uint64_t(1) << bits) - 1));
    CHECK(g.max_q() == (uint64_t(1) << bits) - 1);
    // Both ends of the largest side are on the grid (up to one rounding).
    const Vec3 top = dequantize_position(g, {0, g.max_q(), 0});
    CHECK(std::fabs(top.y - box.max.y) <= 4.0 * 1e-15);
  }
  FileHeader h;
  set_header_grid(&h, box, 14);
  const PositionGrid hg = position_grid(h);
  CHECK(hg.origin == box.min);
  CHECK(hg.step == make_position_grid(box, 14).step);
  CHECK(hg.bits == 14);
}

TEST_CASE("spec/02 §2: quantization error is at most step/2 and snapping is idempotent", "[base_mesh]") {
  const TriMesh m = test::icosphere(3);
  for (int bits : {6, 12, 16}) {
    const PositionGrid g = grid_for(m, bits);
    const double tol = g.step * 0.5 * (1 + 1e-9) + 1e-15;
    for (const Vec3& p : m.points) {
      const auto q = quantize_position(g, p);
      const Vec3 d = dequantize_position(g, q);
      for (int i = 0; i < 3; ++i) CHECK(std::fabs(d[i] - p[i]) <= tol);
      CHECK(quantize_position(g, d) == q);
    }
  }
  // quantize(dequantize(q)) == q on the whole range, including the ends.
  const PositionGrid g = grid_for(m, 31);
  std::mt19937 rng(5);
  for (int i = 0; i < 10000; ++i) {
    std::array<uint32_t, 3> q = {uint32_t(rng()) & g.max_q(), uint32_t(rng()) & g.max_q(), i % 2 ? g.max_q() : 0u};
    CHECK(quantize_position(g, dequantize_position(g, q)) == q);
  }
  // Out-of-box and NaN inputs clamp instead of wrapping.
  CHECK(quantize_position(g, {-10, 1e300, std::nan("")}) == std::array<uint32_t, 3>{0, g.max_q(), 0});
}

TEST_CASE("spec/02: base meshes round-trip bit-exactly", "[base_mesh]") {
  struct Shape {
    const char* name;
    TriMesh mesh;
  };
  const std::vector<Shape> shapes = {{"tetrahedron", tetrahedron()},
                                     {"icosahedron", test::icosahedron()},
                                     {"icosphere(2)", test::icosphere(2)},
                                     {"torus(12,8)", test::torus(12, 8)},
                                     {"two components", test::two_components(1)}};
  for (const Shape& s : shapes) {
    for (int bits : {10, 16}) {
      for (bool zstd : {false, true}) {
        INFO(s.name << " bits " << bits << " zstd " << zstd);
        const PositionGrid g = grid_for(s.mesh, bits);
        const TriMesh base = snapped(s.mesh, g);
        BaseMeshEncodeOptions opt;
        opt.allow_zstd = zstd;
        const Bytes chunk = encode_base_mesh(base, g, opt);
        CHECK(chunk.size() <= encode_base_mesh_bound(base.points.size(), base.faces.size(), bits));
        CHECK(encode_base_mesh(base, g, opt) == chunk);  // deterministic
        StatusOr<TriMesh> got = decode_base_mesh(chunk.data(), chunk.size(), g, DecodeLimits());
        REQUIRE(got.is_ok());
        CHECK(got->faces == base.faces);
        REQUIRE(got->points.size() == base.points.size());
        for (size_t i = 0; i < base.points.size(); ++i) CHECK(got->points[i] == base.points[i]);  // bit-exact
        // Unsnapped input gives the same chunk: encode quantizes.
        CHECK(encode_base_mesh(s.mesh, g, opt) == chunk);
      }
    }
  }
  // zstd is kept only when it is smaller: a fine sphere's face list compresses.
  const TriMesh big = test::icosphere(4);
  const PositionGrid g = grid_for(big, 12);
  BaseMeshEncodeOptions raw_only;
  raw_only.allow_zstd = false;
  const Bytes z = encode_base_mesh(big, g), r = encode_base_mesh(big, g, raw_only);
  CHECK(z.size() <= r.size());
  StatusOr<TriMesh> zd = decode_base_mesh(z.data(), z.size(), g, DecodeLimits());
  REQUIRE(zd.is_ok());
  CHECK(zd->faces == big.faces);
}

TEST_CASE("mesh_topology derives components and Euler characteristic", "[base_mesh]") {
  CHECK(mesh_topology(test::icosphere(1)).components == 1);
  CHECK(mesh_topology(test::icosphere(1)).euler_characteristic == 2);
  CHECK(mesh_topology(test::torus(10, 6)).euler_characteristic == 0);
  const MeshTopology two = mesh_topology(test::two_components(1));
  CHECK(two.components == 2);
  CHECK(two.euler_characteristic == 2);
}

TEST_CASE("spec/02 §4: hostile base mesh chunks are rejected with the right code", "[base_mesh][hostile]") {
  const TriMesh ico = test::icosahedron();
  const PositionGrid g = grid_for(ico, 12);
  const auto q = quantized(ico, g);
  const std::vector<Face> F = ico.faces;  // 20 faces on 12 vertices, valence 5
  auto with = [&](std::function<void(std::vector<Face>&)> edit) {
    std::vector<Face> f = F;
    edit(f);
    return raw_chunk(q, f, 12);
  };
  // Two tetrahedra sharing one vertex: closed and oriented, but vertex 0 has two fans.
  TriMesh bowtie = tetrahedron();
  for (Face f : tetrahedron().faces) {
    for (uint32_t& v : f) v = v == 0 ? 0 : v + 3;
    bowtie.faces.push_back(f);
  }
  bowtie.points.resize(7, Vec3(0.5, 0.5, 0.5));
  const PositionGrid gb = grid_for(bowtie, 8);
  // Two tetrahedra sharing the edge 0-1: four faces on one edge.
  TriMesh fin = tetrahedron();
  for (Face f : tetrahedron().faces) {
    for (uint32_t& v : f) v = v <= 1 ? v : v + 2;
    fin.faces.push_back(f);
  }
  fin.points.resize(6, Vec3(0.5, 0.5, 0.5));
  // A zstd body of the right frame format but the wrong size.
  auto zstd_chunk = [&](const Bytes& raw_body, uint32_t V, uint32_t nF) {
    Bytes packed(ZSTD_compressBound(raw_body.size()));
    packed.resize(ZSTD_compress(packed.data(), packed.size(), raw_body.data(), raw_body.size(), 3));
    ByteWriter w;
    w.write_varint(V);
    w.write_varint(nF);
    w.write_u8(1);
    w.write_u8(0);  // Refine_Bits
    w.write_bytes(packed);
    return w.take();
  };
  const Bytes valid = raw_chunk(q, F, 12);
  const Bytes valid_body(valid.begin() + 4, valid.end());

  DecodeLimits few_vertices;
  few_vertices.max_base_vertices = 11;
  DecodeLimits low_valence;
  low_valence.max_valence = 4;

  struct Case {
    const char* name;
    Bytes chunk;
    StatusCode want;
    const char* message_part;
    DecodeLimits limits;
    PositionGrid grid;
  };
  const DecodeLimits def;
  std::vector<Case> cases = {
      {"valid", valid, StatusCode::kOk, "", def, g},
      {"empty chunk", {}, StatusCode::kCorrupt, "counts", def, g},
      {"index out of range", with([](std::vector<Face>& f) { f[3][1] = 13; }), StatusCode::kCorrupt, "index 13", def, g},
      {"degenerate face", with([](std::vector<Face>& f) { f[2][1] = f[2][0]; }), StatusCode::kCorrupt, "degenerate", def, g},
      {"duplicate face (same orientation)", with([](std::vector<Face>& f) { f[1] = f[0]; }), StatusCode::kCorrupt,
       "same vertices", def, g},
      {"duplicate face (reversed)", with([](std::vector<Face>& f) { f[1] = {f[0][0], f[0][2], f[0][1]}; }),
       StatusCode::kCorrupt, "same vertices", def, g},
      {"open (two faces removed)", with([](std::vector<Face>& f) { f.pop_back(); f.pop_back(); }), StatusCode::kCorrupt,
       "not closed", def, g},
      {"one face flipped", with([](std::vector<Face>& f) { std::swap(f[5][1], f[5][2]); }), StatusCode::kCorrupt,
       "same direction", def, g},
      {"odd face count", with([](std::vector<Face>& f) { f.pop_back(); }), StatusCode::kCorrupt, "even", def, g},
      {"non-manifold vertex (bowtie)", raw_chunk(quantized(bowtie, gb), bowtie.faces, 8), StatusCode::kCorrupt,
       "more than one fan", def, gb},
      {"non-manifold edge (fin)", raw_chunk(quantized(fin, gb), fin.faces, 8), StatusCode::kCorrupt, "same direction",
       def, gb},
      {"unused vertex", [&] { auto q2 = q; q2.push_back({0, 0, 0}); return raw_chunk(q2, F, 12); }(),
       StatusCode::kCorrupt, "not used", def, g},
      {"too few vertices", raw_chunk({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}, {{0, 1, 2}, {0, 2, 1}, {0, 1, 2}, {0, 2, 1}}, 12),
       StatusCode::kCorrupt, "at least 4", def, g},
      {"vertex count above the limit", valid, StatusCode::kLimitExceeded, "limit 11", few_vertices, g},
      {"valence above the limit", valid, StatusCode::kLimitExceeded, "valence", low_valence, g},
      {"face count above valence·V/3", [] { ByteWriter w; w.write_varint(4); w.write_varint(1u << 30); w.write_u8(0); return w.take(); }(),
       StatusCode::kLimitExceeded, "valence", def, g},
      {"huge counts, no body", [] { ByteWriter w; w.write_varint(1u << 20); w.write_varint(1u << 21); w.write_u8(0); w.write_u8(0); return w.take(); }(),
       StatusCode::kCorrupt, "need", def, g},
      {"body one byte short", Bytes(valid.begin(), valid.end() - 1), StatusCode::kCorrupt, "need", def, g},
      {"body one byte long", [&] { Bytes b = valid; b.push_back(0); return b; }(), StatusCode::kCorrupt, "need", def, g},
      {"non-zero padding bits", [&] {
         Bytes b = raw_chunk(quantized(tetrahedron(), grid_for(tetrahedron(), 5)), tetrahedron().faces, 5);
         b.back() |= 0x80;
         return b;
       }(), StatusCode::kCorrupt, "padding", def, grid_for(tetrahedron(), 5)},
      {"unknown method", [&] { Bytes b = valid; b[2] = 7; return b; }(), StatusCode::kUnsupportedFeature, "method 7", def, g},
      {"zstd garbage", [&] { Bytes b = valid; b[2] = 1; return b; }(), StatusCode::kCorrupt, "zstd", def, g},
      {"zstd frame of the wrong size", zstd_chunk(Bytes(valid_body.begin(), valid_body.end() - 1), 12, 20),
       StatusCode::kCorrupt, "zstd", def, g},
      {"two zstd frames", [&] { Bytes b = zstd_chunk(valid_body, 12, 20); Bytes again = zstd_chunk(valid_body, 12, 20);
         b.insert(b.end(), again.begin() + 4, again.end()); return b; }(), StatusCode::kCorrupt, "one zstd frame", def, g},
      {"valid zstd", zstd_chunk(valid_body, 12, 20), StatusCode::kOk, "", def, g},
      {"varint overflow in the vertex count", Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0x7F, 4, 0}, StatusCode::kCorrupt, "varint", def, g},
  };
  for (const Case& c : cases) {
    Bytes copy = c.chunk;  // own allocation for ASan
    StatusOr<TriMesh> r = decode_base_mesh(copy.data(), copy.size(), c.grid, c.limits);
    const Status s = r.is_ok() ? Status::ok() : r.status();
    INFO(c.name << " -> " << s.to_string());
    CHECK(s.code() == c.want);
    CHECK(s.message().find(c.message_part) != std::string::npos);
  }
}

TEST_CASE("spec/02: every prefix and every single-bit flip of a chunk is safe", "[base_mesh][hostile]") {
  const TriMesh ico = test::icosphere(1);
  const PositionGrid g = grid_for(ico, 11);
  for (bool zstd : {false, true}) {
    BaseMeshEncodeOptions opt;
    opt.allow_zstd = zstd;
    check_prefixes_and_flips(encode_base_mesh(ico, g, opt), g);
  }
}

TEST_CASE("spec/02 §2: no NaN or infinity by construction at the largest allowed box", "[base_mesh][hostile]") {
  // The container admits every finite binary32 coordinate (spec/01 §4); at the
  // largest such box every grid point is finite for every B.
  const double big = std::numeric_limits<float>::max();
  BoundingBox box;
  box.min = {-big, -big, -big};
  box.max = {big, big, big};
  for (int bits = 1; bits <= 31; ++bits) {
    const PositionGrid g = make_position_grid(box, bits);
    REQUIRE(std::isfinite(g.step));
    for (uint32_t v : {0u, 1u, g.max_q() / 2, g.max_q()}) {
      const Vec3 p = dequantize_position(g, {v, v, v});
      CHECK(std::isfinite(p.x));
      CHECK(std::fabs(p.x) <= std::ldexp(1.0, 129));
    }
  }
}

TEST_CASE("spec/02 golden v0.1: a raw tetrahedron chunk", "[base_mesh][golden]") {
  // The base chunk of the golden file in test_container.cpp.
  // Format 0.3: the fourth byte is Refine_Bits = 0 (spec/02 §3).
  const Bytes chunk = {0x04, 0x04, 0x00, 0x00, 0x00, 0xf0, 0x00, 0xf0, 0x00, 0xf0, 0x18, 0xcd, 0xe6};
  BoundingBox box;
  box.min = {0, 0, 0};
  box.max = {1, 1, 1};
  const PositionGrid g = make_position_grid(box, 4);
  StatusOr<TriMesh> m = decode_base_mesh(chunk.data(), chunk.size(), g, DecodeLimits());
  REQUIRE(m.is_ok());
  const double one = 0.0 + 15.0 * (1.0 / 15.0);  // spec/02 §2, as written
  const std::vector<Vec3> want = {{0, 0, 0}, {one, 0, 0}, {0, one, 0}, {0, 0, one}};
  CHECK(m->points == want);
  CHECK(m->faces == tetrahedron().faces);
  BaseMeshEncodeOptions raw;
  raw.allow_zstd = false;
  CHECK(encode_base_mesh(*m, g, raw) == chunk);
}

// ---- Method 2: the traversal coder (spec/02 §7) ----------------------------

namespace {

using TriangleKey = std::array<double, 9>;

// The mesh as a sorted list of oriented triangles of positions, each rotated to
// start at its smallest point: the same for any numbering of the same surface.
std::vector<TriangleKey> oriented_triangles(const TriMesh& m) {
  std::vector<TriangleKey> out;
  for (const Face& f : m.faces) {
    std::array<std::array<double, 3>, 3> p;
    for (int k = 0; k < 3; ++k) p[k] = {m.points[f[k]].x, m.points[f[k]].y, m.points[f[k]].z};
    int first = 0;
    for (int k = 1; k < 3; ++k)
      if (p[k] < p[first]) first = k;
    TriangleKey key;
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) key[3 * k + i] = p[(first + k) % 3][i];
    out.push_back(key);
  }
  std::sort(out.begin(), out.end());
  return out;
}

uint8_t chunk_method(const Bytes& chunk) {
  ByteReader r(chunk.data(), chunk.size());
  uint32_t v = 0, f = 0;
  uint8_t method = 255;
  REQUIRE(r.read_varint32(&v).is_ok());
  REQUIRE(r.read_varint32(&f).is_ok());
  REQUIRE(r.read_u8(&method).is_ok());
  return method;
}

// Snapped and renumbered into traversal order, as encode_mesh hands it over.
TriMesh traversal_ordered(const TriMesh& m, const PositionGrid& g) {
  TriMesh out = snapped(m, g);
  REQUIRE(reorder_base_for_coding(&out).is_ok());
  return out;
}

struct NamedShape {
  const char* name;
  TriMesh mesh;
};

// Genus 0, 1, 3 and 2+1, one and several components.
std::vector<NamedShape> traversal_shapes() {
  return {{"tetrahedron", tetrahedron()},
          {"icosahedron", test::icosahedron()},
          {"icosphere(2)", test::icosphere(2)},
          {"torus(12,8)", test::torus(12, 8)},
          {"genus-3 slab", test::genus_slab(3)},
          {"two components", test::two_components(1)},
          {"torus + genus-2 slab", test::merged(test::torus(8, 6), test::translated(test::genus_slab(2), {3, 0, 0}))}};
}

bool same_points(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!(a[i] == b[i])) return false;
  return true;
}

}  // namespace

TEST_CASE("spec/02 §7: method 2 codes closed manifolds of any genus and several components", "[base_mesh]") {
  for (const NamedShape& s : traversal_shapes()) {
    for (int bits : {10, 16}) {
      INFO(s.name << " bits " << bits);
      const PositionGrid g = grid_for(s.mesh, bits);
      const TriMesh base = snapped(s.mesh, g);
      const TriMesh ordered = traversal_ordered(s.mesh, g);
      // The same surface, renumbered.
      CHECK(oriented_triangles(ordered) == oriented_triangles(base));
      CHECK(mesh_topology(ordered).components == mesh_topology(base).components);
      CHECK(mesh_topology(ordered).euler_characteristic == mesh_topology(base).euler_characteristic);
      TriMesh again = ordered;  // idempotent
      REQUIRE(reorder_base_for_coding(&again).is_ok());
      CHECK(again.faces == ordered.faces);
      CHECK(same_points(again.points, ordered.points));

      const Bytes chunk = encode_base_mesh(ordered, g);
      CHECK(encode_base_mesh(ordered, g) == chunk);  // deterministic
      BaseMeshEncodeOptions old_methods;
      old_methods.allow_traversal = false;
      const Bytes old = encode_base_mesh(ordered, g, old_methods);
      CHECK(chunk_method(old) != uint8_t(BaseMeshMethod::kTraversal));
      // Kept only when smaller; from the icosahedron on it always is (the
      // tetrahedron's 4 positions cost as much as a raw face list saves).
      if (ordered.points.size() >= 12) CHECK(chunk_method(chunk) == uint8_t(BaseMeshMethod::kTraversal));
      CHECK(chunk.size() <= old.size());
      if (chunk_method(chunk) == uint8_t(BaseMeshMethod::kTraversal)) CHECK(chunk.size() < old.size());
      StatusOr<TriMesh> got = decode_base_mesh(chunk.data(), chunk.size(), g, DecodeLimits());
      REQUIRE(got.is_ok());
      CHECK(got->faces == ordered.faces);
      CHECK(same_points(got->points, ordered.points));  // bit-exact
      INFO("bits per vertex " << 8.0 * chunk.size() / ordered.points.size() << " vs "
                              << 8.0 * old.size() / ordered.points.size());
    }
  }
  // A base not in traversal order keeps its order: methods 0/1.
  TriMesh shuffled = test::icosphere(2);
  std::vector<uint32_t> perm(shuffled.points.size());
  for (uint32_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), std::mt19937(11));
  TriMesh moved = shuffled;
  for (uint32_t i = 0; i < perm.size(); ++i) moved.points[perm[i]] = shuffled.points[i];
  for (Face& f : moved.faces)
    for (uint32_t& v : f) v = perm[v];
  const PositionGrid g = grid_for(moved, 12);
  const Bytes chunk = encode_base_mesh(moved, g);
  CHECK(chunk_method(chunk) != uint8_t(BaseMeshMethod::kTraversal));
  StatusOr<TriMesh> got = decode_base_mesh(chunk.data(), chunk.size(), g, DecodeLimits());
  REQUIRE(got.is_ok());
  CHECK(got->faces == moved.faces);
}

TEST_CASE("reorder_base_for_coding moves the finest level along (same normal mesh)", "[base_mesh]") {
  for (const NamedShape& s : {NamedShape{"icosphere(1)", test::icosphere(1)}, NamedShape{"torus(8,6)", test::torus(8, 6)},
                              NamedShape{"two components", test::two_components(0)}}) {
    INFO(s.name);
    const int levels = 2;
    const PositionGrid g = grid_for(s.mesh, 14);
    const TriMesh base = snapped(s.mesh, g);
    const test::ExactNormalMesh exact = test::make_exact_normal_mesh(base, levels, test::smooth_offset(0.05, 3.0));
    TriMesh new_base = base;
    std::vector<Vec3> new_finest = exact.finest_points;
    REQUIRE(reorder_base_for_coding(&new_base, &new_finest, levels).is_ok());
    CHECK(new_base.faces != base.faces);  // it did renumber
    StatusOr<Hierarchy> h = build_hierarchy(new_base.faces, uint32_t(new_base.points.size()), levels);
    REQUIRE(h.is_ok());
    CHECK(oriented_triangles(TriMesh{new_finest, h->finest().faces}) ==
          oriented_triangles(TriMesh{exact.finest_points, exact.hierarchy.finest().faces}));
    CHECK(same_points(std::vector<Vec3>(new_finest.begin(), new_finest.begin() + long(new_base.points.size())),
                      new_base.points));
    std::vector<Vec3> wrong(exact.finest_points.begin(), exact.finest_points.end() - 1);
    TriMesh b2 = base;
    CHECK(reorder_base_for_coding(&b2, &wrong, levels).code() == StatusCode::kInvalidArgument);
  }
}

TEST_CASE("spec/02 §7: a stream with a method 2 base decodes bit-exactly like one with method 0/1", "[base_mesh]") {
  const int levels = 3, bits = 14;
  const TriMesh shape = test::genus_slab(2);
  BoundingBox box = bounding_box(shape.points);
  const PositionGrid g = make_position_grid(box, bits);
  TriMesh base = snapped(shape, g);
  const test::ExactNormalMesh exact = test::make_exact_normal_mesh(base, levels, test::smooth_offset(0.02, 3.0));
  EncodeInput in;
  in.base = base;
  in.finest_points = exact.finest_points;
  REQUIRE(reorder_base_for_coding(&in.base, &in.finest_points, levels).is_ok());
  in.levels = levels;
  in.input_vertices = in.finest_points.size();
  in.input_faces = exact.hierarchy.finest().faces.size();
  in.input_box = box;
  in.position_bits = bits;
  std::vector<DecodeResult> decoded;
  size_t base_bytes[2] = {0, 0};
  for (bool traversal : {true, false}) {
    EncodeOptions o;
    o.base.allow_traversal = traversal;
    StatusOr<EncodedStream> s = encode_stream(in, o);
    REQUIRE(s.is_ok());
    CHECK((chunk_method(s->base_chunk) == uint8_t(BaseMeshMethod::kTraversal)) == traversal);
    base_bytes[traversal ? 0 : 1] = s->base_chunk.size();
    StatusOr<Bytes> file = write_stream(*s, 0);
    REQUIRE(file.is_ok());
    DecoderOptions d;
    d.force_level = levels;
    StatusOr<DecodeResult> r = decode_buffer(file->data(), file->size(), d);
    REQUIRE(r.is_ok());
    REQUIRE(r->level == levels);
    decoded.push_back(*r);
  }
  INFO("base chunk " << base_bytes[0] << " bytes with method 2, " << base_bytes[1] << " without");
  CHECK(base_bytes[0] < base_bytes[1]);
  CHECK(decoded[0].mesh.faces == decoded[1].mesh.faces);
  CHECK(same_points(decoded[0].mesh.points, decoded[1].mesh.points));
  // And it is the normal mesh the encoder was given, up to quantization.
  double err = 0;
  for (size_t i = 0; i < in.finest_points.size(); ++i) err = std::max(err, norm(decoded[0].mesh.points[i] - in.finest_points[i]));
  CHECK(err < 0.01 * bounding_box(shape.points).diagonal());
}

TEST_CASE("spec/02 §7: every prefix, bit flip and garbage body of a method 2 chunk is safe", "[base_mesh][hostile]") {
  for (const NamedShape& s : {NamedShape{"icosphere(1)", test::icosphere(1)}, NamedShape{"torus(8,6)", test::torus(8, 6)}}) {
    INFO(s.name);
    const PositionGrid g = grid_for(s.mesh, 11);
    const Bytes chunk = encode_base_mesh(traversal_ordered(s.mesh, g), g);
    REQUIRE(chunk_method(chunk) == uint8_t(BaseMeshMethod::kTraversal));
    check_prefixes_and_flips(chunk, g);
    Bytes longer = chunk;
    longer.push_back(0);
    CHECK(decode_base_mesh(longer.data(), longer.size(), g, DecodeLimits()).status().code() == StatusCode::kCorrupt);
    // Random bodies behind valid counts: errors, never a crash or a hang.
    std::mt19937 rng(3);
    const size_t header = varint_size(s.mesh.points.size()) + varint_size(s.mesh.faces.size()) + 1;
    for (int trial = 0; trial < 2000; ++trial) {
      Bytes b(chunk.begin(), chunk.begin() + long(header));
      const size_t n = rng() % (2 * chunk.size());
      ByteWriter w;
      w.write_varint(trial % 2 ? n : rng() % 300);
      const Bytes size_field = w.take();
      b.insert(b.end(), size_field.begin(), size_field.end());
      for (size_t i = 0; i < n; ++i) b.push_back(uint8_t(rng()));
      StatusOr<TriMesh> r = decode_base_mesh(b.data(), b.size(), g, DecodeLimits());
      if (r.is_ok()) CHECK(mesh_topology(*r).euler_characteristic % 2 == 0);
    }
  }
}

TEST_CASE("spec/02 §7: method 2 counts are checked before anything is allocated", "[base_mesh][hostile]") {
  const PositionGrid g = grid_for(tetrahedron(), 8);
  const auto chunk = [](uint64_t v, uint64_t f, std::vector<uint8_t> rest) {
    ByteWriter w;
    w.write_varint(v);
    w.write_varint(f);
    w.write_u8(2);
    w.write_u8(0);  // Refine_Bits
    w.write_bytes(rest);
    return w.take();
  };
  struct Case {
    const char* name;
    Bytes bytes;
    StatusCode want;
    const char* message_part;
  };
  const std::vector<Case> cases = {
      {"V0 above 4096", chunk(4097, 8190, {0x01, 0x80}), StatusCode::kCorrupt, "method 2 with 4097"},
      {"V0 above the limit", chunk(uint64_t(1) << 21, 8, {0x00}), StatusCode::kLimitExceeded, "limit"},
      {"many faces, one byte", chunk(4096, 8188, {0x01, 0x80}), StatusCode::kCorrupt, "base mesh"},
      {"size above what is left", chunk(12, 20, {0x05, 1, 2}), StatusCode::kCorrupt, "body size"},
      {"size below what is left", chunk(12, 20, {0x01, 1, 2}), StatusCode::kCorrupt, "body size"},
      {"size varint too long", chunk(12, 20, {0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01}),
       StatusCode::kCorrupt, "body size"},
      {"no size", chunk(12, 20, {}), StatusCode::kCorrupt, "body size"},
      {"empty body", chunk(12, 20, {0x00}), StatusCode::kCorrupt, "base mesh"},
      {"all ones", chunk(12, 20, {0x08, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff}), StatusCode::kCorrupt,
       "base mesh"},
  };
  for (const Case& c : cases) {
    StatusOr<TriMesh> r = decode_base_mesh(c.bytes.data(), c.bytes.size(), g, DecodeLimits());
    const Status s = r.is_ok() ? Status::ok() : r.status();
    INFO(c.name << " -> " << s.to_string());
    CHECK(s.code() == c.want);
    CHECK(s.message().find(c.message_part) != std::string::npos);
  }
}

TEST_CASE("spec/02 §7 golden v0.1 method 2: an icosahedron at B = 6", "[base_mesh][golden]") {
  // The icosahedron in traversal order: the fan of vertex 0 (C C C C, then R
  // closing it), the belt and the fan of vertex 11. A deliberate change to
  // method 2 must update these bytes and spec/02's change log.
  // Format 0.3: the 0x00 after the method is Refine_Bits (spec/02 §3).
  const Bytes chunk = {0x0c, 0x14, 0x02, 0x00, 0x1e, 0x33, 0xf8, 0x1e, 0x5f, 0xd4, 0xfc, 0xbc, 0xa5,
                       0x3f, 0xf3, 0x46, 0xe2, 0x9d, 0x4c, 0xc0, 0x87, 0x7e, 0x43, 0xb3, 0x2a,
                       0x64, 0xd3, 0xa7, 0x3c, 0x3a, 0xb1, 0xba, 0xb5, 0x85, 0xc0};
  const std::vector<Face> faces = {{0, 1, 2},  {0, 2, 3},  {0, 3, 4},  {0, 4, 5},   {0, 5, 1},  {1, 5, 6},  {1, 6, 7},
                                   {1, 7, 2},  {2, 7, 8},  {2, 8, 3},  {3, 8, 9},   {3, 9, 4},  {4, 9, 10}, {4, 10, 5},
                                   {5, 10, 6}, {6, 10, 11}, {6, 11, 7}, {7, 11, 8}, {8, 11, 9}, {9, 11, 10}};
  const std::vector<std::array<uint32_t, 3>> q = {{12, 63, 32}, {0, 32, 51},  {32, 51, 63}, {51, 63, 32},
                                                  {32, 51, 0},  {0, 32, 12},  {12, 0, 32},  {32, 12, 63},
                                                  {63, 32, 51}, {63, 32, 12}, {32, 12, 0},  {51, 0, 32}};
  const PositionGrid g = grid_for(test::icosahedron(), 6);
  StatusOr<TriMesh> m = decode_base_mesh(chunk.data(), chunk.size(), g, DecodeLimits());
  REQUIRE(m.is_ok());
  CHECK(m->faces == faces);
  CHECK(quantized(*m, g) == q);
  CHECK(encode_base_mesh(*m, g) == chunk);
  // The same mesh as a raw chunk (spec/02 §3) takes 60 bytes.
  CHECK(raw_chunk(q, faces, 6).size() == 4 + 57);
}

TEST_CASE("spec/02 §8: progressive precision: coarse chunk, refinement bits, midpoints, exact at the end",
          "[base_mesh][progressive]") {
  const PositionGrid g = grid_for(test::icosphere(2), 12);
  const TriMesh base = traversal_ordered(test::icosphere(2), g);
  const std::vector<GridPoint> full = quantized(base, g);
  BaseRefinement r;
  r.bits = 5;
  r.plane = {1, 1, 2, 3, 7};  // bit 4, 3 in chunk 1, bit 2 in 2, bit 1 in 3, bit 0 in 7 (→ the last chunk)
  for (bool traversal : {true, false}) {
    BaseMeshEncodeOptions o;
    o.allow_traversal = traversal;
    o.refinement = r;
    const Bytes chunk = encode_base_mesh(base, g, o);
    BaseMeshEncodeOptions flat = o;
    flat.refinement = BaseRefinement();
    INFO("traversal " << traversal << ": " << chunk.size() << " bytes, " << encode_base_mesh(base, g, flat).size()
                      << " with every bit");
    if (traversal) CHECK(chunk.size() + 3 * full.size() * 5 / 8 / 2 < encode_base_mesh(base, g, flat).size());
    StatusOr<DecodedBase> d = decode_base_chunk(chunk.data(), chunk.size(), g, DecodeLimits());
    REQUIRE(d.is_ok());
    CHECK(d->refinement.bits == 5);
    CHECK(d->refinement.plane == r.plane);
    CHECK(d->mesh.faces == base.faces);
    for (size_t v = 0; v < full.size(); ++v)
      for (int c = 0; c < 3; ++c) REQUIRE(d->q[v][c] == (full[v][c] >> 5 << 5));
    for (int P : {5, 2}) {
      BaseRefiner ref(g, *d, P);
      // Before any bit: within half the coarse cell of the true position.
      for (int k = 0; k < P; ++k) {
        const Bytes bytes = pack_refinement(full, r, k, P);
        REQUIRE(bytes.size() == ref.plane_bytes(k));
        for (size_t i = 0; i < bytes.size(); ++i) {  // a byte at a time
          size_t taken = 0;
          REQUIRE(ref.feed(k, &bytes[i], 1, &taken).is_ok());
          CHECK(taken == 1);
        }
        size_t taken = 1;
        REQUIRE(ref.feed(k, nullptr, 0, &taken).is_ok());  // nothing more to take
        CHECK(taken == 0);
        const int known = refinement_bits_known(r, k + 1, P);
        const std::vector<Vec3> expect = refined_base_points(g, full, r, known);
        CHECK(same_points(ref.points(), expect));
        // The midpoint: at most (2^u − 1)/2 steps from the true coordinate.
        const double bound = 0.5 * double((1u << (r.bits - known)) - 1) * g.step * (1 + 1e-12);
        const std::vector<Vec3> exact = refined_base_points(g, full, r, r.bits);
        for (size_t v = 0; v < full.size(); ++v)
          for (int c = 0; c < 3; ++c) REQUIRE(std::abs(expect[v][c] - exact[v][c]) <= bound);
      }
      // Every bit is in some chunk: the full stream has the exact positions.
      CHECK(same_points(ref.points(), base.points));
    }
  }
  // Chunk k of P: the bits whose plane, capped at P − 1, is k.
  int first = 0, end = 0;
  refinement_bits_in_plane(r, 3, 4, &first, &end);
  CHECK((first == 3 && end == 5));
  refinement_bits_in_plane(r, 0, 4, &first, &end);
  CHECK(first == end);
  CHECK(refinement_bytes_in_plane(r, 162, 1, 4) == (3 * 162 * 2 + 7) / 8);
  CHECK(refinement_bytes_in_plane(r, 162, 0, 0) == 0);
}

TEST_CASE("spec/02 §8: the encoder defers the bits the first planes cannot use", "[base_mesh][progressive]") {
  const PositionGrid g = make_position_grid(BoundingBox{Vec3(0, 0, 0), Vec3(1, 1, 1)}, 14);
  // Plane n's level-0 threshold 2^n·Δ; Δ = 2^-20, top plane 12: plane 12's
  // threshold is 2^-8 ≈ 64 grid steps.
  const double delta = std::ldexp(1.0, -20);
  const BaseRefinement r = choose_base_refinement(g, delta, 12, 13, 0);
  // Bit b waits for the first plane n with 2^(n−20) ≤ 2^b·step (step ≈ 2^-14).
  REQUIRE(r.bits >= 5);
  CHECK(r.bits <= 7);
  for (int i = 0; i < r.bits; ++i) {
    const int b = r.bits - 1 - i;
    const int k = r.plane[i], n = 12 - k;
    CHECK(std::ldexp(delta, n) <= std::ldexp(g.step, b));
    if (k > 0) CHECK(std::ldexp(delta, n + 1) > std::ldexp(g.step, b));
    if (i > 0) CHECK(r.plane[i] >= r.plane[i - 1]);
  }
  CHECK(choose_base_refinement(g, delta, 12, 0, 0).bits == 0);  // no planes: every bit in the chunk
  // A larger shift sends bits earlier, so fewer are deferred.
  CHECK(choose_base_refinement(g, delta, 12, 13, 2).bits < r.bits);
  // Never all bits: at most B − 1.
  CHECK(choose_base_refinement(g, 1.0, 30, 31, -40).bits == 13);
}

TEST_CASE("spec/02 §3, §8: hostile refinement fields and bytes", "[base_mesh][progressive][hostile]") {
  const PositionGrid g = grid_for(test::icosahedron(), 10);
  const TriMesh base = traversal_ordered(test::icosahedron(), g);
  const std::vector<GridPoint> full = quantized(base, g);
  BaseMeshEncodeOptions o;
  o.refinement.bits = 3;
  o.refinement.plane = {0, 1, 1};
  const Bytes good = encode_base_mesh(base, g, o);
  REQUIRE(good[3] == 3);
  struct Case {
    const char* name;
    Bytes bytes;
    const char* message_part;
  };
  const auto with = [&](size_t at, uint8_t value) {
    Bytes b = good;
    b[at] = value;
    return b;
  };
  const std::vector<Case> cases = {
      {"Refine_Bits = B", with(3, 10), "10 refinement bits on a 10-bit grid"},
      {"Refine_Bits = 255", with(3, 255), "refinement bits"},
      {"decreasing Refine_Plane", with(6, 0), "Refine_Plane 2 is 0, below the previous 1"},
      {"cut in the plane list", Bytes(good.begin(), good.begin() + 5), "Refine_Plane 1 of 3 is missing"},
      {"no Refine_Bits", Bytes(good.begin(), good.begin() + 3), "no Refine_Bits"},
  };
  for (const Case& c : cases) {
    StatusOr<DecodedBase> r = decode_base_chunk(c.bytes.data(), c.bytes.size(), g, DecodeLimits());
    const Status s = r.is_ok() ? Status::ok() : r.status();
    INFO(c.name << " -> " << s.to_string());
    CHECK(s.code() == StatusCode::kCorrupt);
    CHECK(s.message().find(c.message_part) != std::string::npos);
  }
  // Padding: 12 vertices · 3 coordinates = 36 bits in chunk 0; bits 36..39 of
  // its last byte must be 0.
  StatusOr<DecodedBase> d = decode_base_chunk(good.data(), good.size(), g, DecodeLimits());
  REQUIRE(d.is_ok());
  Bytes bytes = pack_refinement(full, o.refinement, 0, 2);
  REQUIRE(bytes.size() == 5);
  bytes.back() |= 0x10;
  BaseRefiner ref(g, *d, 2);
  size_t taken = 0;
  const Status s = ref.feed(0, bytes.data(), bytes.size(), &taken);
  CHECK(s.code() == StatusCode::kCorrupt);
  CHECK(s.message().find("padding bit 4 of bit-plane chunk 0") != std::string::npos);
  // A later chunk while this one's refinement is incomplete.
  BaseRefiner cut(g, *d, 2);
  REQUIRE(cut.feed(0, bytes.data(), 2, &taken).is_ok());
  CHECK(cut.feed(1, bytes.data(), 1, &taken).code() == StatusCode::kCorrupt);
  CHECK(cut.feed(0, bytes.data(), 1, &taken).is_ok());  // the same chunk goes on
}
