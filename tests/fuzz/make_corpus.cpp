// Writes the seed corpora of the fuzz targets (not a test; run by hand and
// commit the output, which must stay small): make_fuzz_corpus DIR
//   DIR/decode_fuzzer/        encoder-made .nmc files, truncations, a bit
//                             flip, trailing garbage, garbage, empty
//   DIR/stream_decode_fuzzer/ the same streams with piece-size tails
//   DIR/roundtrip_fuzzer/     byte strings covering every base and level
//   DIR/mesh_reader_fuzzer/   small OFF, OBJ, PLY (ASCII and binary), STL files
#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "nmc/codec.h"
#include "normal_mesh_fixture.h"
#include "shapes.h"

using namespace nmc;
using Bytes = std::vector<uint8_t>;

namespace {

void put(const std::string& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

Bytes encode(const TriMesh& raw, int levels, int bits, int planes, uint64_t budget, int tangential_eighths = 0,
             int tangential_slope_eighths = 0) {
  const EncodeInput in = test::make_exact_encode_input(raw, levels, bits, 0.1, test::smooth_offset(0.05, 3.0)).input;
  EncodeOptions o;
  o.coder.planes = planes;
  o.coder.tangential_eighths = tangential_eighths;
  o.coder.tangential_slope_eighths = tangential_slope_eighths;
  StatusOr<EncodedStream> s = encode_stream(in, o);
  if (!s.is_ok()) throw std::runtime_error(s.status().to_string());
  StatusOr<Bytes> f = write_stream(*s, budget);
  if (!f.is_ok()) throw std::runtime_error(f.status().to_string());
  return *f;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_corpus DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  for (const char* t : {"", "/decode_fuzzer", "/stream_decode_fuzzer", "/roundtrip_fuzzer", "/mesh_reader_fuzzer"})
    ::mkdir((dir + t).c_str(), 0755);

  std::vector<std::pair<std::string, Bytes>> streams;
  streams.push_back({"tet_l0", encode(test::tetrahedron(), 0, 12, 8, 0)});
  streams.push_back({"tet_l2", encode(test::tetrahedron(), 2, 12, 6, 0)});
  streams.push_back({"ico_l2", encode(test::icosahedron(), 2, 16, 8, 0)});
  const Bytes torus = encode(test::torus(6, 4), 1, 14, 6, 0);
  streams.push_back({"torus_l1", torus});
  // Cut inside the planes (format 0.2 planes are smaller: 3/4 no longer holds the base).
  streams.push_back({"torus_l1_cut", encode(test::torus(6, 4), 1, 14, 6, torus.size() * 7 / 8)});
  const Bytes ico = streams[2].second;
  // A tangential weight (format 0.4): t1, t2 with coarser steps.
  streams.push_back({"ico_l2_tangential", encode(test::icosahedron(), 2, 16, 8, 0, 12, 4)});
  {
    // The same stream with a rate–distortion table and a metadata chunk
    // (spec/01 §5–§6: extra chunks after the bit-planes, the table last).
    ParsedContainer p;
    if (!parse_container(ico.data(), ico.size(), DecodeLimits(), &p).is_ok()) throw std::runtime_error("ico");
    FileHeader h = p.header;
    std::vector<ChunkPayload> chunks;
    uint64_t sum = 0;
    for (size_t i = 0; i < p.chunks.size(); ++i) {
      chunks.push_back({p.toc[i].type, Bytes(p.chunks[i].data, p.chunks[i].data + p.chunks[i].size), p.toc[i].flags});
      sum += p.chunks[i].size;
      if (h.rd_table.empty() || h.rd_table.back().chunk_bytes < sum)
        h.rd_table.push_back({sum, static_cast<uint32_t>(2000 + 700 * i)});
    }
    chunks.push_back({ChunkType::kMetadata, {'k', '=', 'v'}});
    StatusOr<Bytes> f = write_container(h, chunks);
    if (!f.is_ok()) throw std::runtime_error(f.status().to_string());
    streams.push_back({"ico_l2_rd_meta", *f});
  }
  for (size_t cut : {size_t(7), size_t(20), ico.size() / 3, ico.size() / 2, ico.size() - 1})
    streams.push_back({"ico_l2_prefix" + std::to_string(cut), Bytes(ico.begin(), ico.begin() + cut)});
  Bytes flipped = ico;
  flipped[ico.size() * 2 / 3] ^= 0x10;
  streams.push_back({"ico_l2_flip", flipped});
  Bytes trailing = streams[0].second;
  trailing.push_back(0);
  streams.push_back({"tet_l0_trailing", trailing});
  Bytes garbage;
  for (int i = 0; i < 64; ++i) garbage.push_back(static_cast<uint8_t>(i * 37 + 11));
  streams.push_back({"garbage", garbage});
  streams.push_back({"empty", {}});

  for (const auto& [name, bytes] : streams) {
    put(dir + "/decode_fuzzer/" + name + ".nmc", bytes);
    // Tails: 1-byte pieces (k = 0), and a mixed set of sizes (k = 3).
    Bytes one = bytes;
    one.push_back(0);
    put(dir + "/stream_decode_fuzzer/" + name + "_bytewise", one);
    Bytes mixed = bytes;
    for (uint8_t b : {uint8_t(0), uint8_t(17), uint8_t(200)}) mixed.push_back(b);
    mixed.push_back(3);
    put(dir + "/stream_decode_fuzzer/" + name + "_mixed", mixed);
  }

  // Round trip: base, levels, bits, planes, gamma, scale, budget, offsets.
  for (int base = 0; base < 3; ++base)
    for (int levels = 0; levels < 4; ++levels) {
      Bytes b = {uint8_t(base), uint8_t(levels), uint8_t(6 + 4 * levels), uint8_t(7 + levels), uint8_t(4), uint8_t(2), uint8_t(128)};
      for (int i = 0; i < 8 * (levels + 1); ++i) b.push_back(static_cast<uint8_t>(i * 53 + base * 7));
      put(dir + "/roundtrip_fuzzer/b" + std::to_string(base) + "_l" + std::to_string(levels), b);
    }
  {  // a tetrahedron at level 1 (6 offsets), then a tangential weight of 24 and 4 eighths
    Bytes b = {0, 1, 10, 8, 4, 2, 128, 17, 200, 33, 90, 250, 5, 24, 4};
    put(dir + "/roundtrip_fuzzer/b0_l1_tangential", b);
  }

  // Mesh readers: first byte = format (0 off, 1 obj, 2 ply, 3 stl).
  auto with_sel = [](uint8_t sel, const Bytes& body) {
    Bytes b(body.size() + 1);  // (not {sel} + insert: GCC 12 -Warray-bounds false positive)
    b[0] = sel;
    std::copy(body.begin(), body.end(), b.begin() + 1);
    return b;
  };
  auto text = [](const std::string& s) { return Bytes(s.begin(), s.end()); };
  const std::string off = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const std::string stl =
      "solid t\nfacet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\n"
      "facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\n"
      "facet normal -1 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\nvertex 0 1 0\nendloop\nendfacet\n"
      "facet normal 1 1 1\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid t\n";
  const std::string m = dir + "/mesh_reader_fuzzer/";
  put(m + "tet_off", with_sel(0, text(off)));
  put(m + "tet_obj", with_sel(1, text(obj)));
  put(m + "tet_ply_ascii", with_sel(2, text(ply)));
  put(m + "tet_stl_ascii", with_sel(3, text(stl)));
  put(m + "quad_obj", with_sel(1, text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")));
  put(m + "nan_off", with_sel(0, text("OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n")));
  put(m + "bad_index_off", with_sel(0, text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n")));
  put(m + "huge_count_off", with_sel(0, text("OFF\n4000000000 4000000000 0\n0 0 0\n")));
  {  // binary PLY and STL, by hand
    TriMesh t = test::tetrahedron();
    const std::string hdr =
        "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
        "property double z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n";
    Bytes ply_bin(hdr.begin(), hdr.end());
    for (const Vec3& p : t.points)
      for (double c : {p.x, p.y, p.z}) {
        const uint8_t* b = reinterpret_cast<const uint8_t*>(&c);
        ply_bin.insert(ply_bin.end(), b, b + 8);
      }
    for (const Face& f : t.faces) {
      ply_bin.push_back(3);
      for (uint32_t v : f) {
        const int32_t i = static_cast<int32_t>(v);
        const uint8_t* b = reinterpret_cast<const uint8_t*>(&i);
        ply_bin.insert(ply_bin.end(), b, b + 4);
      }
    }
    put(m + "tet_ply_binary", with_sel(2, ply_bin));
    Bytes stlb(80, 0);
    const uint32_t n = 4;
    for (int i = 0; i < 4; ++i) stlb.push_back(static_cast<uint8_t>(n >> (8 * i)));
    for (const Face& f : t.faces) {
      const float vals[12] = {0, 0, 0,
                              float(t.points[f[0]].x), float(t.points[f[0]].y), float(t.points[f[0]].z),
                              float(t.points[f[1]].x), float(t.points[f[1]].y), float(t.points[f[1]].z),
                              float(t.points[f[2]].x), float(t.points[f[2]].y), float(t.points[f[2]].z)};
      const uint8_t* p = reinterpret_cast<const uint8_t*>(vals);
      stlb.insert(stlb.end(), p, p + sizeof(vals));
      stlb.push_back(0);
      stlb.push_back(0);
    }
    put(m + "tet_stl_binary", with_sel(3, stlb));
  }
  std::printf("corpora written under %s\n", dir.c_str());
  return 0;
}
