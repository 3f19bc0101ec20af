// Fuzz target: bytes → a small exact normal mesh → encode → decode
// (conventions practice 12; after zstd's simple_round_trip.c and
// meshoptimizer's codecfuzz.cpp).
// Layout: byte 0 picks the base (tetrahedron, icosahedron, a small torus),
// byte 1 the level count (0..3), bytes 2..5 the grid bits, planes, γ and the
// offset scale, byte 6 a byte budget; every following byte is one normal
// offset, in the order make_exact_normal_mesh asks for them (0 once the input
// is used up, so pyramids are often sparse).
// Properties: encode_stream either succeeds or reports kInvalidArgument; it is
// deterministic (two runs, same bytes); the full decode has the hierarchy's
// faces, a bit-exact base, every point within one finest-level step of the
// input, and equals the encoder's own reconstruction bit for bit; a stream cut
// at the budget decodes to a valid mesh with no more planes than it holds.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "fuzz_limits.h"
#include "fuzz_support.h"
#include "nmc/codec.h"
#include "normal_mesh_fixture.h"
#include "shapes.h"

using namespace nmc;

namespace {

bool same_mesh(const TriMesh& a, const TriMesh& b) {
  return a.faces == b.faces && a.points.size() == b.points.size() &&
         (a.points.empty() || std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(Vec3)) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::ByteSource src(data, size);
  TriMesh raw;
  switch (src.byte() % 3) {
    case 0: raw = test::tetrahedron(); break;
    case 1: raw = test::icosahedron(); break;
    default: raw = test::torus(5 + src.range(0, 2), 3 + src.range(0, 1)); break;
  }
  const int levels = src.range(0, 3);
  const int bits = src.range(6, 24);
  EncodeOptions options;
  options.coder.planes = src.range(1, 20);
  options.coder.gamma_eighths = src.range(0, 12);
  const double scale = 0.25 * std::ldexp(1.0, -src.range(0, 10));
  const uint8_t budget_byte = src.byte();
  // The plane-end guard (encoder.h) may leave a value up to 1/8 of a coarse
  // plane's interval off, so the closed-loop bound below holds without it only.
  options.guard_plane_ends = (budget_byte & 1) != 0;

  // Offsets straight from the bytes, in the fixture's call order.
  auto offset = [&src, scale](const Vec3&) { return scale * static_cast<int8_t>(src.byte()) / 128.0; };
  const test::ExactEncodeInput made = test::make_exact_encode_input(raw, levels, bits, 0.25, offset);
  const EncodeInput& in = made.input;
  const test::ExactNormalMesh& exact = made.exact;
  const TriMesh& base = in.base;
  // Tangential weight (format 0.4) from the bytes after the offsets, so older
  // seeds (which end there) keep their meaning with τ = 0.
  options.coder.tangential_eighths = src.range(0, 64);
  options.coder.tangential_slope_eighths = src.range(0, 12);
  for (const Vec3& p : in.finest_points)  // offsets can fold the mesh, but never leave the reals
    FUZZ_CHECK(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));

  StatusOr<EncodedStream> s = encode_stream(in, options);
  if (!s.is_ok()) {
    FUZZ_CHECK(s.status().code() == StatusCode::kInvalidArgument);
    return 0;
  }
  StatusOr<std::vector<uint8_t>> file = write_stream(*s);
  FUZZ_CHECK(file.is_ok());
  {  // determinism
    StatusOr<EncodedStream> s2 = encode_stream(in, options);
    FUZZ_CHECK(s2.is_ok());
    StatusOr<std::vector<uint8_t>> file2 = write_stream(*s2);
    FUZZ_CHECK(file2.is_ok() && *file2 == *file);
  }

  const DecoderOptions dopt = fuzz::fuzz_decoder_options();
  DecoderOptions full = dopt;
  full.force_level = levels;
  StatusOr<DecodeResult> d = decode_buffer(file->data(), file->size(), full);
  FUZZ_CHECK(d.is_ok());
  FUZZ_CHECK(d->stream_status.is_ok());
  FUZZ_CHECK(d->level == levels);
  FUZZ_CHECK(d->mesh.faces == exact.hierarchy.finest().faces);
  FUZZ_CHECK(d->mesh.points.size() == exact.finest_points.size());
  for (size_t v = 0; v < base.points.size(); ++v) FUZZ_CHECK(d->mesh.points[v] == base.points[v]);
  if (levels > 0 && !options.guard_plane_ends) {
    // Closed loop: each vertex is within its level's steps of the input (the
    // largest step is the finest level's tangential one for γ, τ ≥ 0: half a
    // step per component, |(s/2, s^t/2, s^t/2)| ≤ s^t).
    const double bound = component_step(s->coefficients.params, levels - 1, 1) * (1 + 1e-9);
    for (size_t v = 0; v < exact.finest_points.size(); ++v)
      FUZZ_CHECK(norm(d->mesh.points[v] - exact.finest_points[v]) <= bound);
  }
  FUZZ_CHECK(same_mesh(d->mesh, reconstruct_at_planes(*s, exact.hierarchy, d->plane_count, levels)));

  // A byte-budget cut somewhere between the base-only size and the full file.
  // (At least 1: write_stream reads 0 as "no limit".)
  const uint64_t budget = std::max<uint64_t>(1, file->size() * (budget_byte + 1) / 256);
  StatusOr<std::vector<uint8_t>> cut = write_stream(*s, budget);
  if (!cut.is_ok()) {
    FUZZ_CHECK(cut.status().code() == StatusCode::kInvalidArgument);
    return 0;
  }
  FUZZ_CHECK(cut->size() <= budget);
  StatusOr<DecodeResult> dc = decode_buffer(cut->data(), cut->size(), dopt);
  FUZZ_CHECK(dc.is_ok());
  FUZZ_CHECK(dc->stream_status.is_ok());  // a cut stream is complete by design
  FUZZ_CHECK(dc->planes_done <= d->plane_count);
  FUZZ_CHECK(fuzz::is_closed_oriented_finite(dc->mesh));
  return 0;
}
