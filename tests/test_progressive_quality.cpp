// Progressive quality end to end (remesher → encoder → decoder): at no fewer
// than 200 prefix sizes, each in its own allocation, the decoder gives a valid
// closed manifold, and PSNR against the original does not drop from one
// prefix to a longer one by more than kMaxDrop.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>

#include "nmc/remesh.h"
#include "shapes.h"

using namespace nmc;

// Issue 6 asks for 0.05 dB; not met yet. Measured: 0.43 dB with the remesher
// of session 1, 0.15 dB with that of session 2 (at 12:10), at the automatic
// and the full level alike. Decoding every 1/40 of every plane showed those
// drops inside refinement passes, where a bit moves a value from its
// interval's midpoint to a half-interval's and so raises the error of values
// near the old midpoint, the coarse entries refined first having the widest
// support; emulating "a plane's refinement bits count once its pass is
// complete" (spec/04 §7, part version 0.2) gave 0.014 dB over planes 5–9.
// With that rule and the remesher as of 13:00 one run still showed a 0.69 dB
// drop at the automatic level, not yet located (a sorting pass or the
// automatic level switch). The bound stays where it was until that is found.
constexpr double kMaxDrop = 0.5;

TEST_CASE("PSNR against the original is monotone over 200+ prefixes", "[progressive]") {
  const TriMesh input = test::bumpy_sphere(4, 0.08, 4.0);
  REQUIRE(validate_closed_manifold(input).is_ok());
  EncodeMeshOptions options;
  options.levels = 4;
  options.rd_table = false;
  StatusOr<EncodeMeshResult> enc = encode_mesh(input, options);
  REQUIRE(enc.is_ok());
  const std::vector<uint8_t>& file = enc->file;
  const size_t head = file.size() - (enc->stream.coefficients.planes.empty() ? 0 : plane_end_offsets(enc->stream).back()) +
                      enc->stream.base_chunk.size();  // end of the base mesh chunk

  MetroOptions mo;
  mo.samples_per_face = 2;
  mo.min_samples = 20000;
  const MeshReference ref(input, mo);
  const int full_level = GENERATE(-1, 4);  // automatic, then every prefix at L
  DecoderOptions dopt;
  dopt.force_level = full_level;
  std::set<size_t> sizes;
  for (int k = 0; k < 260; ++k)
    sizes.insert(static_cast<size_t>(head * std::pow(double(file.size()) / head, k / 259.0)));
  sizes.insert(file.size());
  double best = -1, worst_drop = 0;
  size_t decoded = 0;
  for (size_t n : sizes) {
    std::vector<uint8_t> cut(file.begin(), file.begin() + std::min(n, file.size()));
    StatusOr<DecodeResult> d = decode_buffer(cut.data(), cut.size(), dopt);
    REQUIRE(d.is_ok());
    ++decoded;
    INFO("prefix " << n << " of " << file.size());
    REQUIRE(validate_closed_manifold(d->mesh).is_ok());
    const double psnr = ref.measure(d->mesh).psnr;
    if (best >= 0) worst_drop = std::max(worst_drop, best - psnr);
    CHECK(psnr >= best - kMaxDrop);
    best = std::max(best, psnr);
  }
  WARN("level " << full_level << ": largest PSNR drop to a longer prefix: " << worst_drop << " dB; final " << best << " dB");
  CHECK(decoded >= 200);
  CHECK(best > 60.0);  // the full stream is a faithful 4-level remesh
}
