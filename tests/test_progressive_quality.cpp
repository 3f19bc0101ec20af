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

// Issue 6 asks for 0.05 dB. History: 0.43 dB with the remesher of session 1;
// decoding every 1/40 of every plane then showed the drops inside refinement
// passes (a refinement bit moves a value from its interval's midpoint to a
// half-interval's, and the coarse entries refined first have the widest
// support), hence spec/04 §7 part 0.2: a plane's refinement bits count once
// its pass is complete. With that rule and closed-loop tangential components
// (encoder.cpp) the largest drop measured 0.005 dB at the automatic level and
// 0.014 dB at the full level (session 2, 13:30).
constexpr double kMaxDrop = 0.05;

namespace {

// One encode, then every prefix decoded at full_level (-1: the decoder's
// automatic level). The two levels are separate TEST_CASEs so that CTest runs
// them in parallel (each is several minutes under ASan).
void check_monotone_prefixes(int full_level) {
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

}  // namespace

TEST_CASE("PSNR is monotone over 200+ prefixes at the automatic level", "[progressive]") { check_monotone_prefixes(-1); }

TEST_CASE("PSNR is monotone over 200+ prefixes decoded at the full level", "[progressive]") { check_monotone_prefixes(4); }
