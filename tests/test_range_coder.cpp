// Adaptive binary range coder (spec/04-coefficient-coding.md §4.5, §4.6).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "../codec/src/range_coder.h"

namespace {

using nmc::rc::RangeDecoder;
using nmc::rc::RangeEncoder;

struct Symbols {
  std::vector<int> ctx, bit;
};

// Bits from 8 contexts with P(1) from 0.5 down to ~0.002: skewed sources.
Symbols make_symbols(size_t count, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const double p1[8] = {0.5, 0.3, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002};
  Symbols s;
  for (size_t i = 0; i < count; ++i) {
    const int c = static_cast<int>(rng() % 8);
    const double u = double(rng() >> 11) * 0x1p-53;
    s.ctx.push_back(c);
    s.bit.push_back(u < p1[c] ? 1 : 0);
  }
  return s;
}

std::vector<uint8_t> encode(const Symbols& s) {
  std::vector<uint16_t> probs(8, nmc::rc::kProbInit);
  RangeEncoder enc;
  for (size_t i = 0; i < s.bit.size(); ++i) enc.encode(probs[s.ctx[i]], s.bit[i]);
  return enc.finish();
}

// Decodes as many symbols as the first `size` bytes determine (or all, if complete).
// Returns the number decoded; fails the test on any mismatch.
size_t decode(const Symbols& s, const uint8_t* data, size_t size, bool complete, bool* corrupt) {
  std::vector<uint16_t> probs(8, nmc::rc::kProbInit);
  RangeDecoder dec;
  dec.reset();
  size_t i = 0;
  for (; i < s.bit.size(); ++i) {
    if (!dec.ready(data, size, complete, corrupt)) break;
    const int bit = dec.decode(probs[s.ctx[i]]);
    if (bit != s.bit[i]) {
      FAIL_CHECK("symbol " << i << " decoded as " << bit);
      return i;
    }
  }
  return i;
}

}  // namespace

TEST_CASE("range coder: round trip of skewed bits, smaller than raw (spec 4.5)", "[range_coder]") {
  const Symbols s = make_symbols(20000, 1);
  const std::vector<uint8_t> bytes = encode(s);
  bool corrupt = false;
  CHECK(decode(s, bytes.data(), bytes.size(), true, &corrupt) == s.bit.size());
  CHECK_FALSE(corrupt);
  // Entropy of the source: sum over contexts; the coder must be within 3 % of it.
  double entropy_bits = 0;
  const double p1[8] = {0.5, 0.3, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002};
  for (size_t i = 0; i < s.bit.size(); ++i) {
    const double p = p1[s.ctx[i]];
    entropy_bits += -(p * std::log2(p) + (1 - p) * std::log2(1 - p));
  }
  INFO("bytes " << bytes.size() << ", entropy " << entropy_bits / 8);
  CHECK(bytes.size() < s.bit.size() / 8);
  CHECK(bytes.size() * 8.0 < entropy_bits * 1.03 + 64);
}

TEST_CASE("range coder: all-zero and all-one streams, empty stream", "[range_coder]") {
  for (int b = 0; b < 2; ++b) {
    Symbols s;
    for (int i = 0; i < 5000; ++i) {
      s.ctx.push_back(0);
      s.bit.push_back(b);
    }
    const auto bytes = encode(s);
    bool corrupt = false;
    CHECK(decode(s, bytes.data(), bytes.size(), true, &corrupt) == s.bit.size());
    CHECK_FALSE(corrupt);
    CHECK(bytes.size() < 64);  // ≈ 0.011 bits per symbol at the probability floor
  }
  Symbols none;
  CHECK(encode(none).empty());  // the flush of an empty interval is all zeros, all dropped
}

TEST_CASE("range coder: every byte prefix decodes exactly the symbols it determines (spec 4.6)", "[range_coder]") {
  const Symbols s = make_symbols(3000, 2);
  const std::vector<uint8_t> bytes = encode(s);
  size_t last = 0;
  for (size_t n = 0; n <= bytes.size(); ++n) {
    std::vector<uint8_t> prefix(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    bool corrupt = false;
    const size_t got = decode(s, prefix.data(), prefix.size(), false, &corrupt);
    CHECK_FALSE(corrupt);
    CHECK(got >= last);  // more bytes never decode fewer symbols
    last = got;
  }
  // Without the "complete" flag the last symbols wait for the register's bytes.
  CHECK(last < s.bit.size());
  bool corrupt = false;
  CHECK(decode(s, bytes.data(), bytes.size(), true, &corrupt) == s.bit.size());
}

TEST_CASE("range coder: garbage never crashes and code >= range is reported", "[range_coder]") {
  std::mt19937_64 rng(3);
  int flagged = 0;
  for (int t = 0; t < 2000; ++t) {
    std::vector<uint8_t> g(rng() % 64);
    for (auto& b : g) b = static_cast<uint8_t>(rng());
    std::vector<uint16_t> probs(4, nmc::rc::kProbInit);
    RangeDecoder dec;
    dec.reset();
    bool corrupt = false;
    for (int i = 0; i < 2000 && dec.ready(g.data(), g.size(), true, &corrupt); ++i) dec.decode(probs[i & 3]);
    flagged += corrupt;
    CHECK(dec.position() <= g.size());
  }
  // 0xFFFFFFFF is the only first register value with code >= range; some later
  // states fail too. The check must be able to fire.
  std::vector<uint8_t> ff(8, 0xFF);
  RangeDecoder dec;
  dec.reset();
  bool corrupt = false;
  CHECK_FALSE(dec.ready(ff.data(), ff.size(), true, &corrupt));
  CHECK(corrupt);
  (void)flagged;
}

// The 16-bit path of the coefficient contexts (spec/04 §5.1, decode16): fixed skewed
// probabilities the caller supplies, down to the clamp 32/65536 and up to 65504/65536;
// every prefix decodes the symbols it determines, the complete chunk all of them,
// and the size stays near the source entropy.
TEST_CASE("range coder: 16-bit probabilities round trip, prefixes, near entropy (spec 4.5)", "[range_coder]") {
  std::mt19937_64 rng(4);
  const uint32_t p0[6] = {32, 1000, 16384, 32768, 60000, 65504};
  std::vector<int> ctx, bit;
  double entropy_bits = 0;
  for (int i = 0; i < 20000; ++i) {
    const int c = static_cast<int>(rng() % 6);
    const double p = p0[c] / 65536.0;  // P(0)
    const int b = (double(rng() >> 11) * 0x1p-53) < p ? 0 : 1;
    ctx.push_back(c);
    bit.push_back(b);
    entropy_bits += -(p * std::log2(p) + (1 - p) * std::log2(1 - p));
  }
  RangeEncoder enc;
  for (size_t i = 0; i < bit.size(); ++i) enc.encode_with(p0[ctx[i]], 16, bit[i]);
  const std::vector<uint8_t> bytes = enc.finish();
  auto run = [&](size_t size, bool complete, bool* corrupt) {
    RangeDecoder dec;
    dec.reset();
    size_t i = 0;
    for (; i < bit.size() && dec.ready(bytes.data(), size, complete, corrupt); ++i)
      if (dec.decode_with(p0[ctx[i]], 16) != bit[i]) {
        FAIL_CHECK("symbol " << i);
        break;
      }
    return i;
  };
  bool corrupt = false;
  CHECK(run(bytes.size(), true, &corrupt) == bit.size());
  CHECK_FALSE(corrupt);
  size_t last = 0;
  for (size_t n = 0; n <= bytes.size(); n += 97) {
    const size_t got = run(n, false, &corrupt);
    CHECK(got >= last);
    last = got;
  }
  CHECK_FALSE(corrupt);
  INFO("bytes " << bytes.size() << ", entropy " << entropy_bits / 8);
  CHECK(bytes.size() * 8.0 < entropy_bits * 1.01 + 64);
}
