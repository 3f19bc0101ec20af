// The checked byte reader (spec/01 §2; conventions practice 1): it never reads
// past the end, reports kTruncated on short input, rejects malformed varints.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "nmc/format/byte_io.h"

using namespace nmc;

namespace {

struct Values {
  uint8_t a = 0;
  uint16_t b = 0;
  uint32_t c = 0;
  uint64_t d = 0;
  double e = 0;
  uint32_t f = 0;
  uint64_t g = 0;
  ByteSpan h;
};

std::vector<uint8_t> sample_buffer() {
  ByteWriter w;
  w.write_u8(0xA5);
  w.write_u16(0xBEEF);
  w.write_u32(0xDEADBEEFu);
  w.write_u64(0x0123456789ABCDEFull);
  w.write_f64(-1.5e-300);
  w.write_varint(300);
  w.write_varint(std::numeric_limits<uint64_t>::max());
  const uint8_t tail[5] = {1, 2, 3, 4, 5};
  w.write_bytes(tail, 5);
  return w.take();
}

// Reads the sample layout; returns the first failure.
Status read_all(ByteReader& r, Values* v) {
  NMC_RETURN_IF_ERROR(r.read_u8(&v->a));
  NMC_RETURN_IF_ERROR(r.read_u16(&v->b));
  NMC_RETURN_IF_ERROR(r.read_u32(&v->c));
  NMC_RETURN_IF_ERROR(r.read_u64(&v->d));
  NMC_RETURN_IF_ERROR(r.read_f64(&v->e));
  NMC_RETURN_IF_ERROR(r.read_varint32(&v->f));
  NMC_RETURN_IF_ERROR(r.read_varint64(&v->g));
  NMC_RETURN_IF_ERROR(r.read_bytes(5, &v->h));
  return r.expect_end("sample");
}

}  // namespace

TEST_CASE("spec/01 §2: little-endian integers, f64 and varints round-trip", "[byte_io]") {
  const std::vector<uint8_t> buf = sample_buffer();
  // Byte order is part of the format: check the raw layout, not only the round trip.
  REQUIRE(buf.size() == 1 + 2 + 4 + 8 + 8 + 2 + 10 + 5);
  CHECK(buf[1] == 0xEF);
  CHECK(buf[2] == 0xBE);
  CHECK(buf[3] == 0xEF);
  CHECK(buf[6] == 0xDE);
  CHECK(buf[23] == (0x80 | (300 & 0x7F)));
  CHECK(buf[24] == (300 >> 7));
  ByteReader r(buf.data(), buf.size());
  Values v;
  REQUIRE(read_all(r, &v).is_ok());
  CHECK(v.a == 0xA5);
  CHECK(v.b == 0xBEEF);
  CHECK(v.c == 0xDEADBEEFu);
  CHECK(v.d == 0x0123456789ABCDEFull);
  CHECK(v.e == -1.5e-300);
  CHECK(v.f == 300);
  CHECK(v.g == std::numeric_limits<uint64_t>::max());
  CHECK(v.h.size == 5);
  CHECK(v.h.data[4] == 5);
}

TEST_CASE("spec/01 §2: f32 is the little-endian binary32 bit pattern", "[byte_io]") {
  ByteWriter w;
  w.write_f32(1.0f);
  w.write_f32(-2.5f);
  w.write_f32(std::numeric_limits<float>::max());
  const std::vector<uint8_t> b = w.take();
  REQUIRE(b.size() == 12);
  CHECK(std::vector<uint8_t>(b.begin(), b.begin() + 4) == std::vector<uint8_t>{0x00, 0x00, 0x80, 0x3F});
  CHECK(std::vector<uint8_t>(b.begin() + 4, b.begin() + 8) == std::vector<uint8_t>{0x00, 0x00, 0x20, 0xC0});
  ByteReader r(b.data(), b.size());
  float x = 0, y = 0, z = 0, t = 0;
  REQUIRE(r.read_f32(&x).is_ok());
  REQUIRE(r.read_f32(&y).is_ok());
  REQUIRE(r.read_f32(&z).is_ok());
  CHECK(x == 1.0f);
  CHECK(y == -2.5f);
  CHECK(z == std::numeric_limits<float>::max());
  // A short read fails and leaves the cursor.
  ByteReader s(b.data(), 3);
  CHECK(s.read_f32(&t).code() == StatusCode::kTruncated);
  CHECK(s.position() == 0);
}

TEST_CASE("ByteReader never reads past the end of any prefix", "[byte_io][hostile]") {
  const std::vector<uint8_t> full = sample_buffer();
  Values want;
  {
    ByteReader r(full.data(), full.size());
    REQUIRE(read_all(r, &want).is_ok());
  }
  for (size_t n = 0; n < full.size(); ++n) {
    // Its own allocation, so AddressSanitizer catches an over-read.
    std::vector<uint8_t> prefix(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
    ByteReader r(prefix.data(), prefix.size());
    Values got;
    Status s = read_all(r, &got);
    INFO("prefix " << n);
    CHECK(s.code() == StatusCode::kTruncated);
    CHECK(r.position() <= n);
  }
}

TEST_CASE("ByteReader: a failed read leaves the cursor in place; huge sizes do not wrap", "[byte_io][hostile]") {
  const uint8_t data[3] = {1, 2, 3};
  ByteReader r(data, 3);
  uint32_t v = 0;
  CHECK(r.read_u32(&v).code() == StatusCode::kTruncated);
  CHECK(r.position() == 0);
  ByteSpan span;
  CHECK(r.read_bytes(std::numeric_limits<size_t>::max(), &span).code() == StatusCode::kTruncated);
  CHECK(r.skip(std::numeric_limits<size_t>::max()).code() == StatusCode::kTruncated);
  REQUIRE(r.skip(1).is_ok());
  CHECK(r.read_bytes(std::numeric_limits<size_t>::max() - 0, &span).code() == StatusCode::kTruncated);
  CHECK(r.remaining() == 2);
  CHECK(r.expect_end("x").code() == StatusCode::kCorrupt);
  ByteReader empty(nullptr, 10);  // a null pointer is an empty span
  CHECK(empty.remaining() == 0);
  CHECK(empty.read_u8(reinterpret_cast<uint8_t*>(&v)).code() == StatusCode::kTruncated);
}

TEST_CASE("spec/01 §2: varints reject overflow, over-long encodings and unterminated input", "[byte_io][hostile]") {
  struct Case {
    std::vector<uint8_t> bytes;
    bool is64;
    StatusCode want;
  };
  const std::vector<Case> cases = {
      {{0xFF, 0xFF, 0xFF, 0xFF, 0x0F}, false, StatusCode::kOk},        // 2^32 - 1
      {{0xFF, 0xFF, 0xFF, 0xFF, 0x1F}, false, StatusCode::kCorrupt},   // 2^33 - 1: overflow
      {{0x80, 0x80, 0x80, 0x80, 0x10}, false, StatusCode::kCorrupt},   // 2^32: overflow
      {{0x80, 0x80, 0x80, 0x80, 0x80, 0x01}, false, StatusCode::kCorrupt},  // 6 groups
      {{0x80, 0x00}, false, StatusCode::kCorrupt},                     // over-long zero
      {{0xFF, 0x80, 0x00}, true, StatusCode::kCorrupt},                // over-long
      {{0x80, 0x80}, false, StatusCode::kTruncated},                   // unterminated
      {{}, true, StatusCode::kTruncated},
      {{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x01}, true, StatusCode::kOk},  // 2^64 - 1
      {{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x02}, true, StatusCode::kCorrupt},
      {{0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x01}, true, StatusCode::kCorrupt},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    std::vector<uint8_t> copy = c.bytes;
    ByteReader r(copy.data(), copy.size());
    Status s;
    if (c.is64) {
      uint64_t v = 0;
      s = r.read_varint64(&v);
    } else {
      uint32_t v = 0;
      s = r.read_varint32(&v);
    }
    INFO("case " << i << ": " << s.to_string());
    CHECK(s.code() == c.want);
    if (s.is_ok()) CHECK(r.at_end());
    else CHECK(r.position() == 0);
  }
}

TEST_CASE("varint_size and parse_varint agree with the writer", "[byte_io]") {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 2000; ++i) {
    const uint64_t v = rng() >> (rng() % 64);
    ByteWriter w;
    w.write_varint(v);
    CHECK(w.size() == varint_size(v));
    uint64_t got = 0;
    size_t len = 0;
    REQUIRE(parse_varint(w.bytes().data(), w.size(), 10, &got, &len) == VarintParse::kOk);
    CHECK(got == v);
    CHECK(len == w.size());
    // Every strict prefix needs more bytes.
    for (size_t n = 0; n < w.size(); ++n)
      CHECK(parse_varint(w.bytes().data(), n, 10, &got, &len) == VarintParse::kNeedMore);
  }
}

TEST_CASE("BitReader/BitWriter: LSB-first fields round-trip, padding must be zero", "[byte_io]") {
  std::mt19937 rng(11);
  std::vector<std::pair<uint32_t, int>> fields;
  BitWriter w;
  for (int i = 0; i < 500; ++i) {
    const int n = static_cast<int>(rng() % 33);
    const uint32_t v = n == 0 ? 0 : (n == 32 ? rng() : rng() & ((1u << n) - 1));
    fields.push_back({v, n});
    w.write_bits(v, n);
  }
  std::vector<uint8_t> bytes = w.finish();
  BitReader r(bytes.data(), bytes.size());
  for (const auto& f : fields) {
    uint32_t v = 0;
    REQUIRE(r.read_bits(f.second, &v).is_ok());
    CHECK(v == f.first);
  }
  CHECK(r.expect_zero_padding_and_end("bits").is_ok());
  uint32_t v = 0;
  if (r.bits_remaining() < 32) CHECK(r.read_bits(32, &v).code() == StatusCode::kTruncated);

  // Bit order on disk: first field in the low bits of the first byte.
  BitWriter w2;
  w2.write_bits(1, 1);
  w2.write_bits(2, 3);
  std::vector<uint8_t> b2 = w2.finish();
  REQUIRE(b2.size() == 1);
  CHECK(b2[0] == 0x05);
  b2[0] |= 0x80;  // a set padding bit
  BitReader r2(b2.data(), b2.size());
  REQUIRE(r2.read_bits(4, &v).is_ok());
  CHECK(r2.expect_zero_padding_and_end("bits").code() == StatusCode::kCorrupt);
}
