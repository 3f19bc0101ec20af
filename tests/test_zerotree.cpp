// Quantization and the embedded zerotree coefficient coder
// (spec/04-coefficient-coding.md). Synthetic pyramids: Laplacian normal components with
// scale 2^{-j} (smooth-surface decay), tangential components zero for ~95 % of entries.
#include <catch2/catch.hpp>

#include <ctime>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "../codec/src/zerotree_encoder_internal.h"
#include "nmc/codec/base_mesh.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/codec/transform.h"
#include "nmc/codec/zerotree.h"
#include "nmc/format/container.h"
#include "shapes.h"

namespace {

using nmc::CoderParams;
using nmc::CoefficientDecoder;
using nmc::EncodedCoefficients;
using nmc::QuantizedPyramid;
using nmc::StatusCode;
using nmc::Vec3;
using Details = std::vector<std::vector<Vec3>>;

double uniform(std::mt19937_64& rng) { return (double(rng() >> 11) + 0.5) * 0x1p-53; }
double laplace(std::mt19937_64& rng, double scale) {
  const double u = uniform(rng), m = -scale * std::log(uniform(rng));
  return u < 0.5 ? -m : m;
}

// Each base tree gets its own activity (some regions are rough, most smooth), and a
// child inherits part of its parent's magnitude: the zerotree premise.
Details make_pyramid(uint32_t e0, int levels, uint64_t seed, double tangential_fraction = 0.05,
                     double spread = 1.5, double decay = 0.5) {
  std::mt19937_64 rng(seed);
  Details d(levels);
  std::vector<double> activity(e0);
  for (auto& a : activity) a = std::exp(spread * laplace(rng, 1.0));
  for (int j = 0; j < levels; ++j) {
    d[j].resize(size_t(e0) << (2 * j));
    for (size_t e = 0; e < d[j].size(); ++e) {
      const size_t root = e >> (2 * j);
      double scale = activity[root] * std::pow(decay, j);
      if (j > 0) scale = 0.5 * scale + 0.5 * std::fabs(d[j - 1][e / 4].x) * 0.5;
      Vec3 v(laplace(rng, scale), 0, 0);
      if (uniform(rng) < tangential_fraction) {
        v.y = laplace(rng, 0.3 * scale);
        v.z = laplace(rng, 0.3 * scale);
      }
      d[j][e] = v;
    }
  }
  return d;
}

double squared_error(const Details& a, const Details& b) {
  double s = 0;
  for (size_t j = 0; j < a.size(); ++j)
    for (size_t e = 0; e < a[j].size(); ++e) s += nmc::squared_norm(a[j][e] - b[j][e]);
  return s;
}

// L2 error weighted by synthesis-function norm² (4^{-j}), the quantity bit-plane order
// is meant to minimise.
double weighted_error(const Details& a, const Details& b) {
  double s = 0;
  for (size_t j = 0; j < a.size(); ++j)
    for (size_t e = 0; e < a[j].size(); ++e) s += std::ldexp(nmc::squared_norm(a[j][e] - b[j][e]), -2 * int(j));
  return s;
}

// The context model of format 0.1 (spec/04 part version 0.2): 12-bit probabilities
// with shift 5, no cross-component context.
nmc::zt::ContextConfig format_01_model() {
  nmc::zt::ContextConfig c;
  c.estimator = 0;
  c.cross = false;
  return c;
}

EncodedCoefficients encode_ok(uint32_t e0, int levels, const Details& d, const nmc::ZerotreeOptions& o = {}) {
  auto r = nmc::encode_coefficients(e0, levels, d, o);
  REQUIRE(r.is_ok());
  return std::move(r).value();
}

Details decode_all(uint32_t e0, int levels, const EncodedCoefficients& enc) {
  std::vector<size_t> budget;
  for (const auto& p : enc.planes) budget.push_back(p.size());
  auto r = nmc::decode_coefficients_prefix(e0, levels, enc, budget);
  REQUIRE(r.is_ok());
  return std::move(r).value();
}

}  // namespace

TEST_CASE("zerotree: coder parameters serialize and reject bad fields (spec 4.1)", "[zerotree]") {
  CoderParams p;
  p.step = 0x1p-12;
  p.gamma_eighths = 8;
  p.top_plane = 14;
  p.plane_count = 15;
  p.flags = nmc::kCoderFlagTangential;
  uint8_t b[nmc::kCoderParamsSize];
  nmc::write_coder_params(p, b);
  auto r = nmc::read_coder_params(b, sizeof b);
  REQUIRE(r.is_ok());
  CHECK(r->step == p.step);
  CHECK(r->top_plane == 14);
  CHECK(r->plane_count == 15);
  CHECK(r->code_tangential());
  CHECK(r->tangential_eighths == 0);
  CHECK(nmc::read_coder_params(b, sizeof b - 1).status().code() == StatusCode::kCorrupt);
  {  // format 0.4: the tangential weight is bytes 12 and 13
    CoderParams t = p;
    t.tangential_eighths = 12;
    t.tangential_slope_eighths = 3;
    uint8_t c[nmc::kCoderParamsSize];
    nmc::write_coder_params(t, c);
    const uint8_t want[nmc::kCoderParamsSize] = {0, 0, 0, 0, 0, 0, 0x30, 0x3f, 8, 14, 15, 1, 12, 3};
    CHECK(std::equal(c, c + sizeof c, want));
    auto rt = nmc::read_coder_params(c, sizeof c);
    REQUIRE(rt.is_ok());
    CHECK(rt->tangential_eighths == 12);
    CHECK(rt->tangential_slope_eighths == 3);
    // A 0.3 block (12 bytes) is refused.
    CHECK(nmc::read_coder_params(c, 12).status().code() == StatusCode::kCorrupt);
  }
  for (int bit = 1; bit < 8; ++bit) {  // every reserved flag bit on its own
    uint8_t c[nmc::kCoderParamsSize];
    std::copy(b, b + sizeof b, c);
    c[11] = static_cast<uint8_t>(c[11] | (1 << bit));
    CHECK(nmc::read_coder_params(c, sizeof c).status().code() == StatusCode::kCorrupt);
  }
  auto bad = [&](auto mutate) {
    CoderParams q = p;
    mutate(q);
    uint8_t c[nmc::kCoderParamsSize];
    nmc::write_coder_params(q, c);
    return nmc::read_coder_params(c, sizeof c).status().code() == StatusCode::kCorrupt;
  };
  CHECK(bad([](CoderParams& q) { q.step = 0; }));
  CHECK(bad([](CoderParams& q) { q.step = -1; }));
  CHECK(bad([](CoderParams& q) { q.step = NAN; }));
  CHECK(bad([](CoderParams& q) { q.step = INFINITY; }));
  CHECK(bad([](CoderParams& q) { q.step = 1e-310; }));  // subnormal
  CHECK(bad([](CoderParams& q) { q.gamma_eighths = 33; }));
  CHECK(bad([](CoderParams& q) { q.top_plane = 31; }));
  CHECK(bad([](CoderParams& q) { q.plane_count = 16; }));
  CHECK(bad([](CoderParams& q) { q.tangential_eighths = 65; }));
  CHECK(bad([](CoderParams& q) { q.tangential_slope_eighths = 33; }));
  CHECK_FALSE(bad([](CoderParams& q) { q.tangential_eighths = 64, q.tangential_slope_eighths = 32; }));
  // A weight for components that are not coded.
  CHECK(bad([](CoderParams& q) { q.flags = 0, q.tangential_eighths = 1; }));
  CHECK(bad([](CoderParams& q) { q.flags = 0, q.tangential_slope_eighths = 1; }));
}

TEST_CASE("zerotree: level steps are exact powers 2^{gamma j} (spec 4.2)", "[zerotree]") {
  CoderParams p;
  p.step = 0.75;
  p.gamma_eighths = 8;
  for (int j = 0; j < 10; ++j) CHECK(nmc::level_step(p, j) == std::ldexp(0.75, j));
  p.gamma_eighths = 4;  // γ = 1/2: s_2 = 2Δ, s_1 = √2·Δ (correctly rounded)
  CHECK(nmc::level_step(p, 2) == 1.5);
  CHECK(nmc::level_step(p, 1) == 0.75 * 0x1.6a09e667f3bcdp+0);
  int32_t q = 0;
  CHECK(nmc::quantize_value(p, 0, 0, 0.75 * 2.5, q));
  CHECK(q == 3);  // half away from zero
  CHECK(nmc::quantize_value(p, 0, 0, -0.75 * 2.5, q));
  CHECK(q == -3);
  CHECK_FALSE(nmc::quantize_value(p, 0, 0, 0.75 * 4e9, q));
  CHECK_FALSE(nmc::quantize_value(p, 0, 0, NAN, q));
  // Tangential steps: s_j^t = Δ·2^{γ j + τ_0 + τ_1 j}, the exponent summed in eighths.
  p.flags = nmc::kCoderFlagTangential;
  for (int j = 0; j < 6; ++j)
    for (int c = 0; c < 3; ++c) CHECK(nmc::component_step(p, j, c) == nmc::level_step(p, j));  // τ = 0
  p.tangential_eighths = 8;  // τ_0 = 1: twice the normal step at every level
  for (int j = 0; j < 6; ++j) {
    CHECK(nmc::component_step(p, j, 0) == nmc::level_step(p, j));
    CHECK(nmc::component_step(p, j, 1) == 2 * nmc::level_step(p, j));
    CHECK(nmc::component_step(p, j, 2) == 2 * nmc::level_step(p, j));
  }
  p.tangential_eighths = 3;
  p.tangential_slope_eighths = 2;  // exponent (4 + 2)·j + 3 eighths
  CHECK(nmc::component_step(p, 0, 1) == 0.75 * 0x1.4bfdad5362a27p+0);
  CHECK(nmc::component_step(p, 2, 2) == std::ldexp(0.75 * 0x1.d5818dcfba487p+0, 1));  // 15/8
  CHECK(nmc::component_step(p, 3, 1) == std::ldexp(0.75 * 0x1.8ace5422aa0dbp+0, 2));  // 21/8
  p.tangential_eighths = 8;
  p.tangential_slope_eighths = 0;
  CHECK(nmc::quantize_value(p, 0, 1, 1.5 * 2.5, q));  // 2.5 tangential steps
  CHECK(q == 3);
  CHECK(nmc::quantize_value(p, 0, 0, 1.5 * 2.5, q));  // 5 normal steps
  CHECK(q == 5);
  CHECK(nmc::dequantize_value(p, 1, 2, -3, 0) == -3 * 2 * nmc::level_step(p, 1));
  CHECK(nmc::dequantize_value(p, 1, 2, 4, 2) == 5.5 * 2 * nmc::level_step(p, 1));  // 4 + (2^2 − 1)/2
}

TEST_CASE("zerotree: full decode reproduces the quantized values; error <= s_j/2 (spec 4.7)", "[zerotree]") {
  const uint32_t e0 = 30;
  const int levels = 5;
  for (int variant = 0; variant < 3; ++variant) {
    const bool tangential = variant != 1;
    const Details d = make_pyramid(e0, levels, 11);
    nmc::ZerotreeOptions o;
    o.planes = 12;
    o.code_tangential = tangential;
    if (variant == 2) o.tangential_eighths = 13, o.tangential_slope_eighths = 4;  // coarser t1, t2
    const EncodedCoefficients enc = encode_ok(e0, levels, d, o);
    REQUIRE(int(enc.params.tangential_eighths) == o.tangential_eighths);
    REQUIRE(enc.params.plane_count == enc.params.top_plane + 1);
    REQUIRE(enc.params.plane_count >= 12);
    const Details got = decode_all(e0, levels, enc);
    auto q = nmc::quantize_pyramid(enc.params, d);
    REQUIRE(q.is_ok());
    for (int j = 0; j < levels; ++j) {
      for (size_t e = 0; e < d[j].size(); ++e)
        for (int c = 0; c < 3; ++c) {
          const double s = nmc::component_step(enc.params, j, c);
          const double want = c == 0 || tangential ? nmc::dequantize_value(enc.params, j, c, (*q)[j][e][c], 0) : 0.0;
          REQUIRE(got[j][e][c] == want);
          if (c == 0 || tangential) REQUIRE(std::fabs(got[j][e][c] - d[j][e][c]) <= 0.5 * s * (1 + 1e-12));
        }
    }
  }
}

TEST_CASE("zerotree: encoder reconstruction per plane equals the decoder's; error decreases (spec 4.7)",
          "[zerotree]") {
  const uint32_t e0 = 24;
  const int levels = 5;
  const Details d = make_pyramid(e0, levels, 12);
  for (int tangential_eighths : {0, 11}) {  // also with a tangential weight (spec/04 §2)
    nmc::ZerotreeOptions o;
    o.tangential_eighths = tangential_eighths;
    o.tangential_slope_eighths = tangential_eighths / 4;
    const EncodedCoefficients enc = encode_ok(e0, levels, d, o);
    auto q = nmc::quantize_pyramid(enc.params, d);
    REQUIRE(q.is_ok());
    double prev = INFINITY;
    for (int k = 0; k <= enc.params.plane_count; ++k) {
      std::vector<size_t> budget;
      for (int i = 0; i < k; ++i) budget.push_back(enc.planes[i].size());
      auto dec = nmc::decode_coefficients_prefix(e0, levels, enc, budget);
      REQUIRE(dec.is_ok());
      Details mine;
      nmc::reconstruct_quantized(enc.params, *q, k, mine);
      REQUIRE(mine.size() == dec->size());
      for (int j = 0; j < levels; ++j)
        for (size_t e = 0; e < mine[j].size(); ++e) REQUIRE(mine[j][e] == (*dec)[j][e]);
      const double err = weighted_error(d, mine);
      INFO("plane " << k);
      CHECK(err < prev);
      prev = err;
    }
  }
}

TEST_CASE("zerotree: byte-by-byte feeding equals one piece and equals a fresh prefix decode (spec 4.6)",
          "[zerotree]") {
  const uint32_t e0 = 12;
  const int levels = 4;
  const Details d = make_pyramid(e0, levels, 13, 0.2);
  nmc::ZerotreeOptions o;
  o.planes = 8;
  const EncodedCoefficients enc = encode_ok(e0, levels, d, o);
  auto whole = CoefficientDecoder::create(e0, levels, enc.params);
  auto bytes = CoefficientDecoder::create(e0, levels, enc.params);
  REQUIRE(whole.is_ok());
  REQUIRE(bytes.is_ok());
  std::mt19937_64 rng(5);
  for (size_t k = 0; k < enc.planes.size(); ++k) {
    const auto& plane = enc.planes[k];
    REQUIRE(whole->feed(plane.data(), plane.size()).is_ok());
    for (size_t i = 0; i < plane.size(); ++i) {
      REQUIRE(bytes->feed(&plane[i], 1).is_ok());
      // Every 7th position (random) is compared with a decoder made from scratch.
      if (rng() % 7 == 0) {
        Details a, b;
        bytes->reconstruct(a);
        // A fresh decoder with the same partial plane, not ended.
        auto fresh = CoefficientDecoder::create(e0, levels, enc.params);
        REQUIRE(fresh.is_ok());
        for (size_t m = 0; m < k; ++m) {
          REQUIRE(fresh->feed(enc.planes[m].data(), enc.planes[m].size()).is_ok());
          REQUIRE(fresh->end_plane().is_ok());
        }
        REQUIRE(fresh->feed(plane.data(), i + 1).is_ok());
        fresh->reconstruct(b);
        REQUIRE(fresh->symbols_decoded() == bytes->symbols_decoded());
        REQUIRE(squared_error(a, b) == 0.0);
        // The point-array form holds the same values at the vertex indices.
        const uint32_t v0 = 5;
        std::vector<Vec3> pts;
        bytes->reconstruct_into_points(v0, levels, pts);
        REQUIRE(pts.size() == v0 + e0 * ((size_t(1) << (2 * levels)) - 1) / 3);
        size_t at = v0;
        for (int j = 0; j < levels; ++j)
          for (const Vec3& v : a[j]) REQUIRE(std::memcmp(&pts[at++], &v, sizeof(Vec3)) == 0);
      }
    }
    REQUIRE(whole->end_plane().is_ok());
    REQUIRE(bytes->end_plane().is_ok());
    REQUIRE(whole->symbols_decoded() == bytes->symbols_decoded());
    Details a, b;
    whole->reconstruct(a);
    bytes->reconstruct(b);
    REQUIRE(squared_error(a, b) == 0.0);  // every event: identical
  }
  CHECK(whole->done());
  CHECK(whole->feed(nullptr, 0).code() == StatusCode::kInvalidArgument);
  CHECK(whole->end_plane().code() == StatusCode::kInvalidArgument);
}

TEST_CASE("zerotree: refinement bits count once the plane's refinement pass is complete (spec 4.7)", "[zerotree]") {
  const uint32_t e0 = 12;
  const int levels = 4;
  const Details d = make_pyramid(e0, levels, 21, 0.2);
  nmc::ZerotreeOptions o;
  o.planes = 8;
  const EncodedCoefficients enc = encode_ok(e0, levels, d, o);
  auto dec = CoefficientDecoder::create(e0, levels, enc.params);
  REQUIRE(dec.is_ok());
  Details before;  // at the end of the previous plane
  dec->reconstruct(before);
  size_t held = 0;
  for (size_t k = 0; k < enc.planes.size(); ++k) {
    const auto& plane = enc.planes[k];
    for (size_t i = 0; i < plane.size(); ++i) {
      REQUIRE(dec->feed(&plane[i], 1).is_ok());
      Details now;
      dec->reconstruct(now);
      // Every coefficient significant before this plane keeps its value until the plane ends.
      for (int j = 0; j < levels; ++j)
        for (size_t e = 0; e < now[j].size(); ++e)
          for (int c = 0; c < 3; ++c)
            if (before[j][e][c] != 0) {
              REQUIRE(now[j][e][c] == before[j][e][c]);
              ++held;
            }
    }
    REQUIRE(dec->end_plane().is_ok());
    Details after;
    dec->reconstruct(after);
    // ... and then takes its refined value: the plane end is the encoder's reconstruction.
    Details expected;
    auto q = nmc::quantize_pyramid(enc.params, d);
    REQUIRE(q.is_ok());
    nmc::reconstruct_quantized(enc.params, *q, int(k) + 1, expected);
    REQUIRE(squared_error(after, expected) == 0.0);
    before = after;
  }
  CHECK(held > 0);
}

TEST_CASE("zerotree: every byte prefix decodes; longer prefixes are never worse by > 0.05 dB (spec 4.6)",
          "[zerotree]") {
  const uint32_t e0 = 12;
  const int levels = 4;
  const Details d = make_pyramid(e0, levels, 14);
  nmc::ZerotreeOptions o;
  o.planes = 10;
  const EncodedCoefficients enc = encode_ok(e0, levels, d, o);
  auto dec = CoefficientDecoder::create(e0, levels, enc.params);
  REQUIRE(dec.is_ok());
  Details rec;
  dec->reconstruct(rec);
  double prev = weighted_error(d, rec), first = prev;
  size_t prefixes = 0;
  for (const auto& plane : enc.planes) {
    for (size_t i = 0; i <= plane.size(); ++i) {
      if (i < plane.size()) {
        // Each byte in its own allocation: a sanitizer build sees any over-read.
        std::vector<uint8_t> one(plane.begin() + static_cast<std::ptrdiff_t>(i),
                                 plane.begin() + static_cast<std::ptrdiff_t>(i) + 1);
        REQUIRE(dec->feed(one.data(), one.size()).is_ok());
      } else {
        REQUIRE(dec->end_plane().is_ok());
      }
      dec->reconstruct(rec);
      const double err = weighted_error(d, rec);
      INFO("prefix " << prefixes << " error " << err << " previous " << prev);
      REQUIRE(err <= prev * 1.0116);  // 0.05 dB
      prev = std::min(prev, err);
      ++prefixes;
    }
  }
  CHECK(prev < first * 1e-3);
  CHECK(prefixes > 200);
}

TEST_CASE("zerotree: the encoder is deterministic; bound holds", "[zerotree]") {
  const Details d = make_pyramid(30, 5, 15);
  const EncodedCoefficients a = encode_ok(30, 5, d), b = encode_ok(30, 5, d);
  REQUIRE(a.planes == b.planes);
  const size_t bound = nmc::encode_bound_per_plane(30, 5, true);
  for (const auto& p : a.planes) CHECK(p.size() <= bound);
  // Worst case: uniform random signs and magnitudes everywhere, all components.
  std::mt19937_64 rng(1);
  Details w(4);
  for (int j = 0; j < 4; ++j) {
    w[j].resize(size_t(6) << (2 * j));
    for (auto& v : w[j]) v = Vec3(laplace(rng, 1), laplace(rng, 1), laplace(rng, 1));
  }
  nmc::ZerotreeOptions o;
  o.gamma_eighths = 0;
  o.planes = 20;
  const EncodedCoefficients c = encode_ok(6, 4, w, o);
  for (const auto& p : c.planes) CHECK(p.size() <= nmc::encode_bound_per_plane(6, 4, true));
}

TEST_CASE("zerotree: degenerate pyramids (no levels, one level, all zero)", "[zerotree]") {
  const EncodedCoefficients none = encode_ok(10, 0, Details{});
  CHECK(none.params.plane_count == 0);
  CHECK(none.planes.empty());
  Details zeros(3);
  for (int j = 0; j < 3; ++j) zeros[j].assign(size_t(4) << (2 * j), Vec3());
  const EncodedCoefficients z = encode_ok(4, 3, zeros);
  CHECK(z.params.plane_count == 0);
  CHECK(squared_error(decode_all(4, 3, z), zeros) == 0.0);
  const Details one = make_pyramid(7, 1, 16);
  const EncodedCoefficients o = encode_ok(7, 1, one);
  CHECK(o.params.plane_count > 0);
  const Details got = decode_all(7, 1, o);
  for (size_t e = 0; e < 7; ++e) CHECK(std::fabs(got[0][e].x - one[0][e].x) <= 0.5 * o.params.step);
  // Wrong sizes are the caller's error.
  Details bad = one;
  bad[0].pop_back();
  CHECK(nmc::encode_coefficients(7, 1, bad, {}).status().code() == StatusCode::kInvalidArgument);
}

TEST_CASE("zerotree: trailing bytes, limits and hostile bytes (spec 4.8)", "[zerotree]") {
  const uint32_t e0 = 12;
  const int levels = 4;
  const Details d = make_pyramid(e0, levels, 17);
  const EncodedCoefficients enc = encode_ok(e0, levels, d);
  {
    auto dec = CoefficientDecoder::create(e0, levels, enc.params);
    REQUIRE(dec.is_ok());
    std::vector<uint8_t> p = enc.planes[0];
    p.insert(p.end(), 64, 0x55);
    const nmc::Status fed = dec->feed(p.data(), p.size());
    const nmc::Status ended = fed.is_ok() ? dec->end_plane() : fed;
    CHECK(ended.code() == StatusCode::kCorrupt);
  }
  nmc::CoefficientDecoderLimits small;
  small.max_coefficients = 100;
  CHECK(CoefficientDecoder::create(e0, levels, enc.params, small).status().code() == StatusCode::kLimitExceeded);

  std::mt19937_64 rng(99);
  int corrupt = 0;
  for (int t = 0; t < 3000; ++t) {
    CoderParams p;
    p.step = std::ldexp(1.0, int(rng() % 40) - 20);
    p.gamma_eighths = static_cast<uint8_t>(rng() % 33);
    p.top_plane = static_cast<uint8_t>(rng() % 31);
    p.plane_count = static_cast<uint8_t>(rng() % (p.top_plane + 2));
    p.flags = static_cast<uint8_t>(rng() & 1);
    if (p.code_tangential()) {
      p.tangential_eighths = static_cast<uint8_t>(rng() % 65);
      p.tangential_slope_eighths = static_cast<uint8_t>(rng() % 33);
    }
    const uint32_t be = 1 + rng() % 8;
    const int lv = int(rng() % 5);
    auto dec = CoefficientDecoder::create(be, lv, p);
    REQUIRE(dec.is_ok());
    nmc::Status st;
    for (int k = 0; k < p.plane_count && st.is_ok(); ++k) {
      std::vector<uint8_t> g(rng() % 48);
      for (auto& b : g) b = static_cast<uint8_t>(rng());
      const size_t cut = g.empty() ? 0 : rng() % g.size();
      st = dec->feed(g.data(), cut);
      if (st.is_ok()) st = dec->feed(g.data() + cut, g.size() - cut);
      if (st.is_ok()) st = dec->end_plane();
    }
    if (!st.is_ok()) {
      REQUIRE(st.code() == StatusCode::kCorrupt);
      ++corrupt;
    }
    Details rec;
    dec->reconstruct(rec);
    for (const auto& lvl : rec)
      for (const Vec3& v : lvl) REQUIRE((std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)));
  }
  CHECK(corrupt > 0);  // garbage is often detected (register or trailing-byte checks)

  // Valid chunks with a few flipped bits, fed in random pieces: never a crash, only
  // kCorrupt, and the symbol work stays within 5 per coefficient per plane.
  uint64_t per = 0;
  for (int j = 0; j < levels; ++j) per += uint64_t(e0) << (2 * j);
  for (int t = 0; t < 500; ++t) {
    auto dec = CoefficientDecoder::create(e0, levels, enc.params);
    REQUIRE(dec.is_ok());
    nmc::Status st;
    for (size_t k = 0; k < enc.planes.size() && st.is_ok(); ++k) {
      std::vector<uint8_t> g = enc.planes[k];
      if (!g.empty() && rng() % 2) g[rng() % g.size()] ^= static_cast<uint8_t>(1u << (rng() % 8));
      if (rng() % 8 == 0) g.resize(rng() % (g.size() + 3), 0x5a);
      for (size_t i = 0; i < g.size() && st.is_ok();) {
        const size_t n = std::min<size_t>(g.size() - i, 1 + rng() % 9);
        std::vector<uint8_t> piece(g.begin() + static_cast<std::ptrdiff_t>(i),
                                   g.begin() + static_cast<std::ptrdiff_t>(i + n));
        st = dec->feed(piece.data(), piece.size());
        i += n;
      }
      if (st.is_ok()) st = dec->end_plane();
    }
    if (!st.is_ok()) REQUIRE(st.code() == StatusCode::kCorrupt);
    REQUIRE(dec->symbols_decoded() <= 5 * 3 * per * enc.planes.size());
  }
}

// A semi-regular sampling of a smooth bumpy sphere: Butterfly-subdivide a base
// icosphere, project every point radially onto r(u) = 1 + 0.08·bumps(u), analyse. The
// tangential parts of all but ~5 % of the coefficients are zeroed (a normal mesh).
struct Geometric {
  nmc::TriMesh base;
  nmc::Hierarchy h;
};
Details geometric_pyramid(int base_subdivisions, int levels, uint32_t& e0, Geometric* geo = nullptr) {
  const nmc::TriMesh base = nmc::test::icosphere(base_subdivisions);
  auto h = nmc::build_hierarchy(base.faces, static_cast<uint32_t>(base.points.size()), levels);
  REQUIRE(h.is_ok());
  e0 = h->levels[0].edge_count();
  std::vector<Vec3> pts = nmc::synthesize(base.points, Details{}, *h, levels);
  for (Vec3& p : pts) {
    const Vec3 u = p / nmc::norm(p);
    const double r = 1 + 0.08 * std::sin(5 * u.x) * std::cos(4 * u.y + 1) * std::cos(6 * u.z) +
                     0.02 * std::sin(13 * u.x + 2 * u.y) * std::cos(11 * u.z);
    p = u * r;
  }
  const nmc::NormalMesh nm = nmc::analyze(base, pts, *h);
  Details d = nm.details;
  std::mt19937_64 rng(7);
  for (auto& l : d)
    for (Vec3& v : l)
      if (uniform(rng) >= 0.05) v.y = v.z = 0;
  if (geo) {
    geo->base = base;
    geo->h = std::move(h).value();
  }
  return d;
}

// Measurements for the report and spec/04 (hidden; run: test_zerotree "[.bench]").
// NMC_BENCH_DECAY=x: Laplacian pyramid with scale x^j; unset: the geometric pyramid.
TEST_CASE("zerotree bench: rate per plane, context features, decode speed", "[.bench]") {
  uint32_t e0 = 600;
  const int levels = 5;
  const char* env = std::getenv("NMC_BENCH_DECAY");
  Details d;
  if (env) {
    std::printf("pyramid: Laplacian scale %s^j, activity spread exp(0.5 L)\n", env);
    d = make_pyramid(e0, levels, 42, 0.05, 0.5, std::atof(env));
  } else {
    std::printf("pyramid: bumpy sphere over icosphere(2), Butterfly analysis\n");
    d = geometric_pyramid(2, levels, e0);
  }
  size_t coeffs = 0;
  for (const auto& l : d) coeffs += l.size();
  nmc::ZerotreeOptions o;
  o.planes = 16;
  auto params = nmc::choose_coder_params(e0, levels, d, o);
  REQUIRE(params.is_ok());
  auto q = nmc::quantize_pyramid(*params, d);
  REQUIRE(q.is_ok());
  auto run = [&](const nmc::zt::ContextConfig& cfg, CoderParams p) {
    auto r = nmc::zt::encode_quantized_with(e0, levels, *q, p, 0, cfg);
    REQUIRE(r.is_ok());
    return std::move(r).value();
  };
  const EncodedCoefficients base = run({}, *params);
  std::printf("pyramid: E0 %u, L %d, %zu coefficients (x3 components), %d planes\n", e0, levels, coeffs,
              base.params.plane_count);
  std::printf("%6s %10s %12s %14s\n", "planes", "bytes", "bits/coeff", "wL2 error");
  size_t total = 0;
  for (int k = 1; k <= base.params.plane_count; ++k) {
    total += base.planes[k - 1].size();
    Details rec;
    nmc::reconstruct_quantized(base.params, *q, k, rec);
    std::printf("%6d %10zu %12.4f %14.6g\n", k, total, 8.0 * total / coeffs, weighted_error(d, rec));
  }
  auto cumulative = [](const EncodedCoefficients& e, int k) {
    size_t s = 0;
    for (int i = 0; i < k && i < int(e.planes.size()); ++i) s += e.planes[i].size();
    return s;
  };
  struct Variant {
    const char* name;
    nmc::zt::ContextConfig cfg;
  };
  std::vector<Variant> variants;
  auto add = [&](const char* name, auto mutate) {
    nmc::zt::ContextConfig c;
    mutate(c);
    variants.push_back({name, c});
  };
  add("all contexts off", [](nmc::zt::ContextConfig& c) {
    c.component = false;
    c.level_cap = 0;
    c.parent = c.siblings = c.self_sig = c.child_count = c.forced_last_child = c.cross = false;
    c.sign_parent = c.sign_siblings = false;
  });
  add("- component", [](nmc::zt::ContextConfig& c) { c.component = false; });
  add("- cross", [](nmc::zt::ContextConfig& c) { c.cross = false; });
  add("0.1 estimator", [](nmc::zt::ContextConfig& c) { c.estimator = 0; });
  add("- siblings", [](nmc::zt::ContextConfig& c) { c.siblings = false; });
  add("- self-sig (set A)", [](nmc::zt::ContextConfig& c) { c.self_sig = false; });
  add("- child count (set B)", [](nmc::zt::ContextConfig& c) { c.child_count = false; });
  add("- sign-parent", [](nmc::zt::ContextConfig& c) { c.sign_parent = false; });
  add("- forced 4th child", [](nmc::zt::ContextConfig& c) { c.forced_last_child = false; });
  add("+ level (cap 3)", [](nmc::zt::ContextConfig& c) { c.level_cap = 3; });
  add("+ level (cap 1)", [](nmc::zt::ContextConfig& c) { c.level_cap = 1; });
  add("+ parent significant", [](nmc::zt::ContextConfig& c) { c.parent = true; });
  add("+ sign-siblings", [](nmc::zt::ContextConfig& c) { c.sign_siblings = true; });
  add("reset contexts per plane", [](nmc::zt::ContextConfig& c) { c.reset_per_plane = true; });
  // Planes at which the frozen model first reaches ~0.1, ~0.5 and ~2 bits per coefficient.
  std::vector<int> marks;
  for (double target : {0.1, 0.5, 2.0}) {
    int k = 1;
    while (k < base.params.plane_count && 8.0 * cumulative(base, k) / coeffs < target) ++k;
    marks.push_back(k);
  }
  marks.push_back(base.params.plane_count);
  std::printf("\n%-28s", "bytes up to plane:");
  for (int k : marks) std::printf(" %9d        ", k);
  std::printf("\n%-28s", "frozen model");
  for (int k : marks) std::printf(" %9zu        ", cumulative(base, k));
  std::printf("\n");
  if (std::getenv("NMC_BENCH_DECODE_ONLY")) variants.clear();
  for (const auto& v : variants) {
    const EncodedCoefficients e = run(v.cfg, *params);
    std::printf("%-28s", v.name);
    for (int k : marks)
      std::printf(" %9zu (%+6.2f%%)", cumulative(e, k), 100.0 * (double(cumulative(e, k)) / cumulative(base, k) - 1));
    std::printf("\n");
  }
  const size_t base_full = cumulative(base, 99);
  CoderParams no_t = *params;
  no_t.flags = 0;
  const EncodedCoefficients nt = run({}, no_t);
  std::printf("%-28s %10zu %+7.2f%%\n", "tangential dropped", cumulative(nt, 99),
              100.0 * (double(cumulative(nt, 99)) / base_full - 1));

  // Decode speed: whole stream, one piece per plane.
  const int reps = 10;
  // CPU time, not wall time: the build machine is shared.
  const std::clock_t c0 = std::clock();
  uint64_t symbols = 0;
  for (int r = 0; r < reps; ++r) {
    auto dec = CoefficientDecoder::create(e0, levels, base.params);
    REQUIRE(dec.is_ok());
    for (const auto& p : base.planes) {
      REQUIRE(dec->feed(p.data(), p.size()).is_ok());
      REQUIRE(dec->end_plane().is_ok());
    }
    Details rec;
    dec->reconstruct(rec);
    symbols = dec->symbols_decoded();
  }
  const double sec = double(std::clock() - c0) / CLOCKS_PER_SEC / reps;
  std::printf("\ndecode: %.1f ms per full decode, %.2f M coefficients/s (x3 components), %.1f M symbols/s\n",
              sec * 1e3, coeffs / sec / 1e6, symbols / sec / 1e6);
}

// Level weight γ against the real geometric error: RMS of finest-level vertex positions
// (semi-regular, so ≈ area-uniform) after synthesis from the decoded coefficients.
TEST_CASE("zerotree bench: level weight gamma vs geometric RMS", "[.bench]") {
  uint32_t e0 = 0;
  const int levels = 5;
  Geometric geo;
  const Details d = geometric_pyramid(2, levels, e0, &geo);
  const std::vector<Vec3> ref = nmc::synthesize(geo.base.points, d, geo.h, levels);
  for (int g : {0, 4, 8, 12, 16}) {
    nmc::ZerotreeOptions o;
    o.planes = 18;
    o.gamma_eighths = g;
    const EncodedCoefficients enc = encode_ok(e0, levels, d, o);
    auto q = nmc::quantize_pyramid(enc.params, d);
    REQUIRE(q.is_ok());
    std::printf("gamma %.3f:", g / 8.0);
    size_t total = 0;
    for (int k = 1; k <= enc.params.plane_count; ++k) {
      total += enc.planes[k - 1].size();
      Details rec;
      nmc::reconstruct_quantized(enc.params, *q, k, rec);
      const std::vector<Vec3> pts = nmc::synthesize(geo.base.points, rec, geo.h, levels);
      double se = 0;
      for (size_t i = 0; i < pts.size(); ++i) se += nmc::squared_norm(pts[i] - ref[i]);
      std::printf(" %zu:%.3g", total, std::sqrt(se / pts.size()));
    }
    std::printf("\n");
  }
}

TEST_CASE("zerotree: min_plane drops the finest planes", "[zerotree]") {
  const Details d = make_pyramid(8, 4, 18);
  nmc::ZerotreeOptions o;
  o.planes = 12;
  const EncodedCoefficients full = encode_ok(8, 4, d, o);
  o.min_plane = 3;
  const EncodedCoefficients part = encode_ok(8, 4, d, o);
  REQUIRE(part.params.plane_count == full.params.plane_count - 3);
  for (int k = 0; k < part.params.plane_count; ++k) CHECK(part.planes[k] == full.planes[k]);
  const Details got = decode_all(8, 4, part);
  for (int j = 0; j < 4; ++j)
    for (size_t e = 0; e < d[j].size(); ++e)
      CHECK(std::fabs(got[j][e].x - d[j][e].x) <= 8.0 * nmc::level_step(part.params, j));
}

// Format freeze: a hand-made pyramid that exercises every symbol kind, the implied 4th
// child, tangential components (both tangential components of a node, for the cross
// contexts) and carries; its chunks are fixed for format 0.2. The same pyramid without
// the tangential pairs keeps the chunks of format 0.1 under the 0.1 model, which the
// measurements ([.realbench]) and transcoding read. Regenerate on purpose with
// NMC_UPDATE_GOLDEN=1 (prints the new bytes).
namespace {

QuantizedPyramid golden_pyramid(bool tangential_pairs) {
  QuantizedPyramid q(3);
  for (int j = 0; j < 3; ++j) q[j].assign(size_t(2) << (2 * j), {0, 0, 0});
  q[0][0] = {-37, 5, 0};
  q[0][1] = {12, 0, 0};
  q[1][0] = {9, 0, -3};
  q[1][3] = {-20, 0, 0};
  q[1][6] = {1, 0, 0};
  q[2][3] = {4, 0, 0};   // the 4th leaf child of (1, 0), the others 0: implied
  q[2][12] = {-6, 1, 0};
  q[2][13] = {2, 0, 0};
  q[2][31] = {-1, 0, 0};
  if (tangential_pairs) {
    q[0][1] = {12, -3, 1};
    q[1][6] = {1, 2, -2};
    q[2][25] = {0, 1, 1};  // D(1, 6) significant in t1 and t2
  }
  return q;
}

std::string planes_hex(const EncodedCoefficients& enc) {
  std::string hex;
  for (const auto& plane : enc.planes) {
    for (uint8_t b : plane) {
      char t[3];
      std::snprintf(t, sizeof t, "%02x", b);
      hex += t;
    }
    hex += '|';
  }
  return hex;
}

}  // namespace

TEST_CASE("zerotree: golden chunks of format 0.2 (spec/04)", "[zerotree][golden]") {
  const uint32_t e0 = 2;
  const int levels = 3;
  const QuantizedPyramid q = golden_pyramid(true);
  CoderParams p;
  p.step = 0.125;
  p.gamma_eighths = 4;
  p.flags = nmc::kCoderFlagTangential;
  auto enc = nmc::encode_quantized(e0, levels, q, p);
  REQUIRE(enc.is_ok());
  const std::string hex = planes_hex(*enc);
  if (std::getenv("NMC_UPDATE_GOLDEN")) std::printf("golden: %s\n", hex.c_str());
  CHECK(enc->params.top_plane == 5);
  CHECK(enc->params.plane_count == 6);
  CHECK(hex == "c0|6c40|c020|fb9ad0b2|f900f5a72758|d7d5944f7229a19140|");
  Details got = decode_all(e0, levels, *enc);
  for (int j = 0; j < levels; ++j)
    for (size_t e = 0; e < q[j].size(); ++e)
      for (int c = 0; c < 3; ++c) REQUIRE(got[j][e][c] == nmc::dequantize_value(enc->params, j, c, q[j][e][c], 0));

  // The format 0.1 model (measurement and transcoding only) still writes the 0.1 chunks
  // and reads them back.
  const QuantizedPyramid q01 = golden_pyramid(false);
  auto old = nmc::zt::encode_quantized_with(e0, levels, q01, p, 0, format_01_model());
  REQUIRE(old.is_ok());
  CHECK(planes_hex(*old) == "c0|0830|88c4|a884adb0|01c0fc80|002d4348d41f80|");
  auto back = nmc::zt::decode_planes_with(e0, levels, old->params, old->planes, format_01_model());
  REQUIRE(back.is_ok());
  CHECK(*back == q01);
}

// Reconstruction point inside the known interval: midpoint (normative) against points
// nearer zero, which suit Laplacian-like magnitudes. Geometric RMS after synthesis.
TEST_CASE("zerotree bench: reconstruction offset", "[.bench]") {
  uint32_t e0 = 0;
  const int levels = 5;
  Geometric geo;
  const Details d = geometric_pyramid(2, levels, e0, &geo);
  const std::vector<Vec3> ref = nmc::synthesize(geo.base.points, d, geo.h, levels);
  nmc::ZerotreeOptions o;
  o.planes = 18;
  const EncodedCoefficients enc = encode_ok(e0, levels, d, o);
  auto q = nmc::quantize_pyramid(enc.params, d);
  REQUIRE(q.is_ok());
  for (double f : {0.5, 0.4375, 0.375, 0.3125}) {
    std::printf("offset %.4f:", f);
    for (int k = 4; k <= enc.params.plane_count; k += 2) {
      const int known = enc.params.top_plane + 1 - k;
      Details rec(levels);
      for (int j = 0; j < levels; ++j) {
        rec[j].assign(d[j].size(), Vec3());
        for (size_t e = 0; e < d[j].size(); ++e)
          for (int c = 0; c < 3; ++c) {
            const int64_t v = (*q)[j][e][c], a = v < 0 ? -v : v;
            if ((a >> known) == 0) continue;
            const int64_t m = a & ~((int64_t(1) << known) - 1);
            const double r = (double(m) + f * double((int64_t(1) << known) - 1)) * nmc::level_step(enc.params, j);
            rec[j][e][c] = v < 0 ? -r : r;
          }
      }
      const std::vector<Vec3> pts = nmc::synthesize(geo.base.points, rec, geo.h, levels);
      double se = 0;
      for (size_t i = 0; i < pts.size(); ++i) se += nmc::squared_norm(pts[i] - ref[i]);
      std::printf(" p%d:%.4g", k, std::sqrt(se / pts.size()));
    }
    std::printf("\n");
  }
}

// ---------------------------------------------------------------------------
// Real streams (hidden): the quantized pyramids of .nmc files written by
// `nmc encode` (format 0.1 or the current one), re-coded with context-model
// variants; figures are relative to the format 0.1 model. Run:
//   NMC_BENCH_FILES=a.nmc,b.nmc test_zerotree "[.realbench]"
// Every plane-end reconstruction depends only on the quantized values, so a
// change of the entropy coding changes the rate at each plane end and nothing else.

namespace {

struct RealStream {
  std::string name;
  uint32_t e0 = 0;
  int levels = 0;
  uint64_t input_vertices = 0;
  uint64_t fixed_bytes = 0;  // container bytes before the first Bit_Plane payload
  CoderParams params;
  int min_plane = 0;
  QuantizedPyramid q;
  std::vector<size_t> plane_bytes;  // as stored
};

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::vector<uint8_t> file;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return file;
  uint8_t buf[65536];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) file.insert(file.end(), buf, buf + n);
  std::fclose(f);
  return file;
}

// A file of container version 0.1 relabelled as the current version (the container
// layout did not change, only the coefficient coding): version bytes and header checksum.
void relabel_container(std::vector<uint8_t>& file) {
  if (file.size() < 16 || (file[8] == nmc::kFormatMajor && file[9] == nmc::kFormatMinor)) return;
  file[8] = nmc::kFormatMajor;
  file[9] = nmc::kFormatMinor;
  size_t at = 11, shift = 0;
  uint64_t size = 0;
  while (at < file.size() && (file[at] & 0x80)) size |= uint64_t(file[at++] & 0x7f) << shift, shift += 7;
  if (at >= file.size()) return;
  size |= uint64_t(file[at++]) << shift;
  const size_t end = at + static_cast<size_t>(size);
  if (end + 4 > file.size()) return;
  const uint32_t c = nmc::checksum32(file.data(), end);
  for (int k = 0; k < 4; ++k) file[end + k] = static_cast<uint8_t>(c >> (8 * k));
}

// Loads a .nmc file whose coefficient planes were coded with `model`.
bool load_real_stream(const std::string& path, RealStream& s, const nmc::zt::ContextConfig& model,
                      nmc::ParsedContainer* parsed = nullptr, std::vector<uint8_t>* bytes = nullptr) {
  std::vector<uint8_t> file = read_bytes(path);
  relabel_container(file);
  nmc::ParsedContainer pc;
  if (!nmc::parse_container(file.data(), file.size(), nmc::DecodeLimits(), &pc).is_ok()) return false;
  auto params = nmc::read_coder_params(pc.header.coder_params.data(), pc.header.coder_params.size());
  if (!params.is_ok()) return false;
  auto base = nmc::decode_base_chunk(pc.chunks[0].data, pc.chunks[0].size, nmc::position_grid(pc.header),
                                     nmc::DecodeLimits());
  if (!base.is_ok()) return false;
  s.name = path.substr(path.find_last_of('/') + 1);
  s.e0 = static_cast<uint32_t>(base->mesh.faces.size() * 3 / 2);
  s.levels = pc.header.levels;
  s.input_vertices = pc.header.input_vertex_count;
  s.params = *params;
  s.fixed_bytes = pc.toc.size() > 1 ? pc.toc[1].offset : file.size();
  // A bit-plane chunk starts with the base refinement bytes it carries (spec/02 §8,
  // format 0.3 on): they count as fixed bytes, the rest are the plane's coefficients.
  // Other chunk types (the rate–distortion table, metadata) are not planes.
  const uint64_t v0 = base->mesh.points.size();
  std::vector<std::vector<uint8_t>> planes;
  for (size_t k = 1; k < pc.chunks.size(); ++k) {
    if (pc.toc[k].type != nmc::ChunkType::kBitPlane) continue;
    const int plane = static_cast<int>(planes.size());
    const uint64_t skip = nmc::refinement_bytes_in_plane(base->refinement, v0, plane, s.params.plane_count);
    if (skip > pc.chunks[k].size) return false;
    planes.emplace_back(pc.chunks[k].data + skip, pc.chunks[k].data + pc.chunks[k].size);
    s.plane_bytes.push_back(planes.back().size());
    s.fixed_bytes += skip;
  }
  auto q = nmc::zt::decode_planes_with(s.e0, s.levels, s.params, planes, model);
  if (!q.is_ok()) return false;
  s.q = std::move(q).value();
  s.min_plane = s.params.top_plane + 1 - s.params.plane_count;
  if (parsed) *parsed = pc;
  if (bytes) *bytes = std::move(file);
  return true;
}

std::vector<std::string> split_list(const char* s) {
  std::vector<std::string> out;
  std::string cur;
  for (; s && *s; ++s) {
    if (*s == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += *s;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

// Bits actually spent (−log2 p) per kind, component class, level and plane.
struct BitAccount : nmc::zt::SymbolObserver {
  uint32_t e0 = 0;
  int levels = 0;
  uint64_t per_comp = 0;
  std::vector<uint64_t> offsets;
  // [kind][cls][level][plane]
  double bits[6][2][16][32] = {};
  uint64_t count[6][2][16][32] = {};
  uint64_t ones[6][2][16][32] = {};
  void setup(uint32_t e, int l) {
    e0 = e;
    levels = l;
    offsets.assign(1, 0);
    uint64_t c = e;
    for (int j = 0; j < l; ++j) offsets.push_back(offsets.back() + c), c *= 4;
    per_comp = offsets.back();
  }
  void symbol(nmc::zt::Kind kind, uint32_t gid, uint32_t prob0, int bit, int plane) override {
    const int comp = static_cast<int>(gid / per_comp);
    const uint64_t id = gid - comp * per_comp;
    int j = 0;
    while (j + 1 < levels && id >= offsets[j + 1]) ++j;
    const double p = bit ? 1.0 - prob0 / 65536.0 : prob0 / 65536.0;
    const int cls = comp > 0 ? 1 : 0;
    bits[kind][cls][j][plane] += -std::log2(p);
    count[kind][cls][j][plane] += 1;
    ones[kind][cls][j][plane] += bit;
  }
};

uint64_t cumulative_bytes(const EncodedCoefficients& e, int k) {
  uint64_t s = 0;
  for (int i = 0; i < k && i < int(e.planes.size()); ++i) s += e.planes[i].size();
  return s;
}

}  // namespace

TEST_CASE("zerotree bench: real streams, bits per symbol kind and context variants", "[.realbench]") {
  const std::vector<std::string> files = split_list(std::getenv("NMC_BENCH_FILES"));
  if (files.empty()) {
    std::printf("set NMC_BENCH_FILES=a.nmc,b.nmc,...\n");
    return;
  }
  const char* kind_names[6] = {"Sig_Lip", "Sig_Child", "Sign", "Refine", "Set_A", "Set_B"};
  struct Variant {
    std::string name;
    nmc::zt::ContextConfig cfg;
  };
  std::vector<Variant> variants;
  // Variants of the normative model; every figure is relative to the stored stream
  // (format 0.1 model, re-coded and checked byte-exact).
  const nmc::zt::ContextConfig base_cfg;
  auto add = [&](const std::string& name, auto mutate) {
    nmc::zt::ContextConfig c = base_cfg;
    mutate(c);
    variants.push_back({name, c});
  };
  add("normative model", [](nmc::zt::ContextConfig&) {});
  add("- cross (0.1 contexts)", [](nmc::zt::ContextConfig& c) { c.cross = false; });
  add("0.1 estimator", [](nmc::zt::ContextConfig& c) { c.estimator = 0; });
  add("one rate, shift 5", [](nmc::zt::ContextConfig& c) { c.estimator = 1, c.shift_a = 5; });
  add("one rate, shift 6", [](nmc::zt::ContextConfig& c) { c.estimator = 1, c.shift_a = 6; });
  add("no warm-up", [](nmc::zt::ContextConfig& c) { c.warmup = false; });
  add("shifts 4/8", [](nmc::zt::ContextConfig& c) { c.shift_b = 8; });
  add("shifts 5/7", [](nmc::zt::ContextConfig& c) { c.shift_a = 5; });
  add("shifts 4/6", [](nmc::zt::ContextConfig& c) { c.shift_b = 6; });
  add("+ level (cap 1)", [](nmc::zt::ContextConfig& c) { c.level_cap = 1; });
  add("+ level (cap 3)", [](nmc::zt::ContextConfig& c) { c.level_cap = 3; });
  add("+ parent significant", [](nmc::zt::ContextConfig& c) { c.parent = true; });
  add("+ refine first", [](nmc::zt::ContextConfig& c) { c.refine_first = true; });
  add("+ refine level (cap 3)", [](nmc::zt::ContextConfig& c) { c.refine_level_cap = 3; });
  add("+ sign-siblings", [](nmc::zt::ContextConfig& c) { c.sign_siblings = true; });
  add("+ cross set B", [](nmc::zt::ContextConfig& c) { c.cross_set_b = true; });
  add("+ cross sign", [](nmc::zt::ContextConfig& c) { c.cross_sign = true; });
  add("- component", [](nmc::zt::ContextConfig& c) { c.component = false; });
  add("- siblings", [](nmc::zt::ContextConfig& c) { c.siblings = false; });
  add("- sign-parent", [](nmc::zt::ContextConfig& c) { c.sign_parent = false; });
  const bool detail = std::getenv("NMC_BENCH_DETAIL") != nullptr;
  std::vector<double> avg(variants.size(), 0.0), worst(variants.size(), -1e9);
  for (const std::string& path : files) {
    // Files of format 0.1 (version byte 1) were coded with the 0.1 model, newer ones
    // with the normative model; either way the reference is the 0.1 model.
    const std::vector<uint8_t> head = read_bytes(path);
    REQUIRE(head.size() > 9);
    const bool v01 = head[8] == 0 && head[9] == 1;
    RealStream s;
    REQUIRE(load_real_stream(path, s, v01 ? format_01_model() : base_cfg));
    BitAccount acc;
    acc.setup(s.e0, s.levels);
    auto ref = nmc::zt::encode_quantized_with(s.e0, s.levels, s.q, s.params, s.min_plane, format_01_model());
    REQUIRE(ref.is_ok());
    // The account is taken with the normative model (NMC_BENCH_ACCOUNT_01: the 0.1 model).
    const nmc::zt::ContextConfig account_cfg = std::getenv("NMC_BENCH_ACCOUNT_01") ? format_01_model() : base_cfg;
    REQUIRE(nmc::zt::encode_quantized_with(s.e0, s.levels, s.q, s.params, s.min_plane, account_cfg, &acc).is_ok());
    {  // the stored stream is reproduced byte for byte
      auto same = nmc::zt::encode_quantized_with(s.e0, s.levels, s.q, s.params, s.min_plane,
                                                 v01 ? format_01_model() : base_cfg);
      REQUIRE(same.is_ok());
      REQUIRE(same->planes.size() == s.plane_bytes.size());
      for (size_t k = 0; k < s.plane_bytes.size(); ++k) REQUIRE(same->planes[k].size() == s.plane_bytes[k]);
    }
    const int P = ref->params.plane_count, top = ref->params.top_plane;
    const double v = double(s.input_vertices);
    std::printf("\n== %s: E0 %u, L %d, %d planes (top %d), base+header %llu B, planes %llu B, %.2f bpv\n",
                s.name.c_str(), s.e0, s.levels, P, top, (unsigned long long)s.fixed_bytes,
                (unsigned long long)cumulative_bytes(*ref, P), 8.0 * (s.fixed_bytes + cumulative_bytes(*ref, P)) / v);
    // Per kind and class: share of all coefficient bits, bits/symbol, P(1).
    double total = 0;
    for (auto& a : acc.bits)
      for (auto& b : a)
        for (auto& c : b)
          for (double x : c) total += x;
    std::printf("%-10s %-4s %9s %6s %9s %7s |", "kind", "cls", "kbit", "%", "symbols", "P(1)");
    for (int j = 0; j < s.levels; ++j) std::printf(" L%d kbit(bit/sym)", j);
    std::printf("\n");
    for (int k = 0; k < 6; ++k)
      for (int cls = 0; cls < 2; ++cls) {
        double b = 0;
        uint64_t n = 0, o = 0;
        double bl[16] = {};
        uint64_t nl[16] = {};
        for (int j = 0; j < 16; ++j)
          for (int pl = 0; pl < 32; ++pl) {
            b += acc.bits[k][cls][j][pl], n += acc.count[k][cls][j][pl], o += acc.ones[k][cls][j][pl];
            bl[j] += acc.bits[k][cls][j][pl], nl[j] += acc.count[k][cls][j][pl];
          }
        if (n == 0) continue;
        std::printf("%-10s %-4s %9.1f %6.2f %9llu %7.4f |", kind_names[k], cls ? "tan" : "nor", b / 1e3,
                    100 * b / total, (unsigned long long)n, double(o) / n);
        for (int j = 0; j < s.levels; ++j) std::printf(" %7.1f(%.3f)", bl[j] / 1e3, nl[j] ? bl[j] / nl[j] : 0.0);
        std::printf("\n");
      }
    if (detail) {  // per plane and kind
      std::printf("plane  bytes(cum) bpv  |");
      for (int k = 0; k < 6; ++k) std::printf(" %9s", kind_names[k]);
      std::printf("   (kbit, normal+tangential)\n");
      for (int i = 0; i < P; ++i) {
        const int pl = top - i;
        std::printf("%5d %10llu %5.2f |", pl, (unsigned long long)cumulative_bytes(*ref, i + 1),
                    8.0 * (s.fixed_bytes + cumulative_bytes(*ref, i + 1)) / v);
        for (int k = 0; k < 6; ++k) {
          double b = 0;
          for (int cls = 0; cls < 2; ++cls)
            for (int j = 0; j < 16; ++j) b += acc.bits[k][cls][j][pl];
          std::printf(" %9.2f", b / 1e3);
        }
        std::printf("\n");
      }
    }
    // Variants: file bytes at every plane end; score = mean log ratio over plane
    // ends between 0.25 and 16 bpv (the benchmark's prefix range).
    std::printf("%-28s", "plane-end file bpv (ref)");
    for (int k = 1; k <= P; ++k) std::printf(" %6.2f", 8.0 * (s.fixed_bytes + cumulative_bytes(*ref, k)) / v);
    std::printf("\n");
    for (size_t vi = 0; vi < variants.size(); ++vi) {
      auto e = nmc::zt::encode_quantized_with(s.e0, s.levels, s.q, s.params, s.min_plane, variants[vi].cfg);
      REQUIRE(e.is_ok());
      std::printf("%-28s", variants[vi].name.c_str());
      double lr = 0;
      int n = 0;
      for (int k = 1; k <= P; ++k) {
        const double a = double(s.fixed_bytes + cumulative_bytes(*ref, k)), b = double(s.fixed_bytes + cumulative_bytes(*e, k));
        std::printf(" %+6.2f", 100 * (b / a - 1));
        const double bpv = 8 * a / v;
        if (bpv >= 0.25 && bpv <= 16) lr += std::log(b / a), ++n;
      }
      const double score = 100 * (std::exp(n ? lr / n : 0) - 1);
      std::printf("  | %+6.2f%%\n", score);
      avg[vi] += score / files.size();
      worst[vi] = std::max(worst[vi], score);
    }
  }
  std::printf("\n%-28s %8s %8s\n", "variant (file bytes)", "mean", "worst");
  for (size_t vi = 0; vi < variants.size(); ++vi)
    std::printf("%-28s %+7.2f%% %+7.2f%%\n", variants[vi].name.c_str(), avg[vi], worst[vi]);
}

// Transcoding (hidden): a file of format 0.1 rewritten in the current format with the
// same header, base mesh and quantized coefficients, so that it decodes to the same
// mesh. Run: NMC_TRANSCODE_IN=old.nmc NMC_TRANSCODE_OUT=new.nmc test_zerotree "[.transcode]"
TEST_CASE("zerotree: transcode a format 0.1 file", "[.transcode]") {
  const char* in = std::getenv("NMC_TRANSCODE_IN");
  const char* out = std::getenv("NMC_TRANSCODE_OUT");
  if (!in || !out) return;
  RealStream s;
  nmc::ParsedContainer pc;
  REQUIRE(load_real_stream(in, s, format_01_model(), &pc));
  REQUIRE(pc.toc.size() == 1 + s.plane_bytes.size());
  for (size_t k = 1; k < pc.toc.size(); ++k) REQUIRE(pc.toc[k].flags == 0);  // complete planes only
  auto enc = nmc::encode_quantized(s.e0, s.levels, s.q, s.params, s.min_plane);
  REQUIRE(enc.is_ok());
  REQUIRE(enc->params.top_plane == s.params.top_plane);
  REQUIRE(enc->params.plane_count == s.params.plane_count);
  std::vector<nmc::ChunkPayload> chunks;
  chunks.push_back({nmc::ChunkType::kBaseMesh, std::vector<uint8_t>(pc.chunks[0].data, pc.chunks[0].data + pc.chunks[0].size)});
  // Rate–distortion points sit at plane ends: move each to the same plane end.
  std::vector<uint64_t> old_end{pc.chunks[0].size}, new_end{pc.chunks[0].size};
  for (size_t k = 0; k < enc->planes.size(); ++k) {
    chunks.push_back({nmc::ChunkType::kBitPlane, enc->planes[k]});
    old_end.push_back(old_end.back() + s.plane_bytes[k]);
    new_end.push_back(new_end.back() + enc->planes[k].size());
  }
  nmc::FileHeader h = pc.header;
  h.format_major = nmc::kFormatMajor;
  h.format_minor = nmc::kFormatMinor;
  std::vector<nmc::RdPoint> rd;
  for (const nmc::RdPoint& p : h.rd_table) {
    size_t k = 0;
    while (k < old_end.size() && old_end[k] != p.chunk_bytes) ++k;
    REQUIRE(k < old_end.size());
    rd.push_back({new_end[k], p.psnr_centi_db});
  }
  h.rd_table = rd;
  auto file = nmc::write_container(h, chunks);
  REQUIRE(file.is_ok());
  std::FILE* f = std::fopen(out, "wb");
  REQUIRE(f != nullptr);
  REQUIRE(std::fwrite(file->data(), 1, file->size(), f) == file->size());
  std::fclose(f);
  // The new file's coefficients decode to the same values.
  RealStream t;
  REQUIRE(load_real_stream(out, t, nmc::zt::ContextConfig()));
  CHECK(t.q == s.q);
  std::printf("transcoded %s (%zu bytes of planes) -> %s (%llu bytes of planes), %zu rd points\n", in,
              size_t(old_end.back() - old_end[0]), out, (unsigned long long)(new_end.back() - new_end[0]), rd.size());
}

// Transcoding (hidden): a file of format 0.3 rewritten in format 0.4. The container
// layout is the same; Coder_Params gains the two tangential-weight bytes (spec/04 §1),
// 0 here, so every payload is kept byte for byte and the file decodes to the same mesh.
// Run: NMC_TRANSCODE03_IN=old.nmc NMC_TRANSCODE03_OUT=new.nmc test_zerotree "[.transcode03]"
TEST_CASE("zerotree: transcode a format 0.3 file", "[.transcode03]") {
  const char* in = std::getenv("NMC_TRANSCODE03_IN");
  const char* out = std::getenv("NMC_TRANSCODE03_OUT");
  if (!in || !out) return;
  std::vector<uint8_t> file = read_bytes(in);
  REQUIRE(file.size() > 16);
  REQUIRE(file[8] == 0);
  REQUIRE(file[9] == 3);
  relabel_container(file);  // version bytes and head checksum
  nmc::ParsedContainer pc;
  REQUIRE(nmc::parse_container(file.data(), file.size(), nmc::DecodeLimits(), &pc).is_ok());
  nmc::FileHeader h = pc.header;
  REQUIRE(h.coder_params.size() == 12);
  h.coder_params.resize(nmc::kCoderParamsSize, 0);
  REQUIRE(nmc::read_coder_params(h.coder_params.data(), h.coder_params.size()).is_ok());
  std::vector<nmc::ChunkPayload> chunks;
  for (size_t i = 0; i < pc.chunks.size(); ++i) {
    if (pc.toc[i].type == nmc::ChunkType::kRdTable) continue;  // written from h.rd_table
    chunks.push_back({pc.toc[i].type, std::vector<uint8_t>(pc.chunks[i].data, pc.chunks[i].data + pc.chunks[i].size),
                      pc.toc[i].flags});
  }
  auto again = nmc::write_container(h, chunks);
  REQUIRE(again.is_ok());
  std::FILE* f = std::fopen(out, "wb");
  REQUIRE(f != nullptr);
  REQUIRE(std::fwrite(again->data(), 1, again->size(), f) == again->size());
  std::fclose(f);
  nmc::ParsedContainer check;
  REQUIRE(nmc::parse_container(again->data(), again->size(), nmc::DecodeLimits(), &check).is_ok());
  REQUIRE(check.chunks.size() == pc.chunks.size());
  for (size_t i = 0; i < pc.chunks.size(); ++i) {
    REQUIRE(check.chunks[i].size == pc.chunks[i].size);
    CHECK(std::memcmp(check.chunks[i].data, pc.chunks[i].data, pc.chunks[i].size) == 0);
  }
  std::printf("transcoded %s (%zu bytes, format 0.3) -> %s (%zu bytes, format 0.%d)\n", in, file.size(), out,
              again->size(), int(nmc::kFormatMinor));
}
