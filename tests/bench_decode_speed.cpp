// Decode-speed report (not a test; issue 6): times nmc's decoder on a .nmc
// file — the library call only, no file writing — phase by phase, and Draco
// (compression level 7) decoding the original at several quantizations, in the
// same run, each with its PSNR against the original.
//
//   bench_decode_speed FILE.nmc ORIGINAL.off [--repeats N] [--draco-bits 10,11,...]
//
// Times are the minimum over N runs of process CPU time (the machine is
// shared; wall time under load says little), with wall time beside it.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <iterator>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>

#include "bench/peers.h"
#include "nmc/codec.h"
#include "nmc/remesh.h"

using namespace nmc;

namespace {

double cpu_now() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}
double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Minimum over the runs, and the first run (cold: fresh pages from the OS).
struct Timing {
  double cpu = 1e30, wall = 1e30, first_cpu = -1;
  template <class F>
  void run(F&& f) {
    const double c0 = cpu_now(), w0 = wall_now();
    f();
    const double c = cpu_now() - c0;
    if (first_cpu < 0) first_cpu = c;
    cpu = std::min(cpu, c);
    wall = std::min(wall, wall_now() - w0);
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s FILE.nmc ORIGINAL [--repeats N] [--draco-bits a,b,...]\n", argv[0]);
    return 2;
  }
  int repeats = 5;
  int profile_loops = 0;  // --profile N: only decode N times (for perf), no report
  std::vector<int> draco_bits = {10, 11, 12, 13, 14};
  for (int i = 3; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--profile")) profile_loops = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--draco-bits")) {
      draco_bits.clear();
      std::stringstream ss(argv[i + 1]);
      for (std::string t; std::getline(ss, t, ',');) draco_bits.push_back(std::atoi(t.c_str()));
    }
  }
  std::ifstream in(argv[1], std::ios::binary);
  const std::vector<uint8_t> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (profile_loops > 0) {
    size_t n = 0;
    for (int r = 0; r < profile_loops; ++r) n += decode_buffer(file.data(), file.size())->mesh.points.size();
    std::printf("%zu vertices decoded\n", n);
    return 0;
  }
  StatusOr<TriMesh> original = read_mesh(argv[2]);
  if (!original.is_ok() || file.empty()) {
    std::fprintf(stderr, "cannot read inputs\n");
    return 1;
  }
  const MeshReference ref(*original);

  // nmc: the whole one-shot decode, then its phases.
  Timing total, feed, hier, synth;
  TriMesh mesh;
  for (int r = 0; r < repeats; ++r) {
    total.run([&] {
      StatusOr<DecodeResult> res = decode_buffer(file.data(), file.size());
      mesh = std::move(res->mesh);  // moved, not copied: the copy is not the decoder's
    });
    StreamDecoder dec;
    feed.run([&] {
      (void)dec.feed(file.data(), file.size());
      (void)dec.finish();
    });
    const int level = dec.output_level();
    std::vector<Face> base_faces = dec.mesh_at_level(0).faces;
    const uint32_t v0 = static_cast<uint32_t>(dec.mesh_at_level(0).points.size());
    hier.run([&] { (void)build_hierarchy(base_faces, v0, std::max(0, level - 1)); });
    (void)dec.current_mesh();  // builds and caches the hierarchy
    synth.run([&] { (void)dec.current_mesh(); });  // reconstruct + synthesize
  }
  const double v = static_cast<double>(mesh.points.size());
  const double psnr = ref.measure(mesh).psnr;
  std::printf("nmc  %zu bytes  %zu vertices  PSNR %.2f dB\n", file.size(), mesh.points.size(), psnr);
  std::printf("  decode_buffer      cpu %.4f s  wall %.4f s  -> %.2f M vertices/s (cpu), %.2f (wall)\n", total.cpu,
              total.wall, v / total.cpu * 1e-6, v / total.wall * 1e-6);
  std::printf("  first run          cpu %.4f s  -> %.2f M vertices/s (cpu)\n", total.first_cpu, v / total.first_cpu * 1e-6);
  std::printf("  feed+finish        cpu %.4f s\n", feed.cpu);
  std::printf("  build_hierarchy(L-1) cpu %.4f s\n", hier.cpu);
  std::printf("  current_mesh(hot)  cpu %.4f s (reconstruct + synthesize, hierarchy cached)\n", synth.cpu);

  // Draco, compression level 7 (speed 3), positions only. bench::draco_point
  // gives the size and the decoded mesh; the decode is timed here again on
  // the process CPU clock, like nmc's above.
  std::unique_ptr<draco::Mesh> soup;
  {
    draco::TriangleSoupMeshBuilder builder;
    builder.Start(static_cast<int>(original->faces.size()));
    const int att = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    for (size_t f = 0; f < original->faces.size(); ++f) {
      float tri[3][3];
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) tri[k][c] = static_cast<float>(original->points[original->faces[f][k]][c]);
      builder.SetAttributeValuesForFace(att, draco::FaceIndex(static_cast<uint32_t>(f)), tri[0], tri[1], tri[2]);
    }
    soup = builder.Finalize();
  }
  for (int bits : draco_bits) {
    const bench::CodecPoint p = bench::draco_point(*original, bits, 7, repeats);
    draco::Encoder encoder;
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, bits);
    encoder.SetSpeedOptions(3, 3);
    draco::EncoderBuffer buffer;
    if (!soup || !encoder.EncodeMeshToBuffer(*soup, &buffer).ok()) return 1;
    Timing dt;
    size_t vertices = 0;
    for (int r = 0; r < repeats; ++r)
      dt.run([&] {
        draco::DecoderBuffer source;
        source.Init(buffer.data(), buffer.size());
        draco::Decoder decoder;
        auto result = decoder.DecodeMeshFromBuffer(&source);
        vertices = result.ok() ? result.value()->num_points() : 0;
      });
    const double dpsnr = ref.measure(p.decoded).psnr;
    std::printf("draco-cl7 q=%d  %zu bytes  %zu vertices  PSNR %.2f dB\n", bits, p.bytes, p.decoded.points.size(), dpsnr);
    std::printf("  draco_point decode wall %.4f s -> %.2f M vertices/s\n", p.decode_s,
                p.decoded.points.size() / p.decode_s * 1e-6);
    std::printf("  decode (%zu-byte soup build, %zu vertices)  cpu %.4f s  wall %.4f s -> %.2f M vertices/s (cpu), %.2f (wall)\n",
                buffer.size(), vertices, dt.cpu, dt.wall, vertices / dt.cpu * 1e-6, vertices / dt.wall * 1e-6);
  }
  return 0;
}
