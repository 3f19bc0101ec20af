// The one checked byte reader of nmc, its writer, and a bit reader/writer.
//
// Every read compares the bytes remaining with the bytes needed
// (`remaining() < needed`, never `cursor + needed`, which can overflow) and
// returns a Status; nothing fails silently and nothing reads past the end.
// Integers are little-endian; varints are unsigned LEB128 (spec/01 §2).
// Thread safety: none needed (each reader/writer is used by one thread).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "nmc/format/status.h"

namespace nmc {

// A non-owning view of bytes.
struct ByteSpan {
  const uint8_t* data = nullptr;
  size_t size = 0;
};

// Reads from a non-owning span. Safe on untrusted input.
// Every failed read returns kTruncated ("<what>: needs N bytes, M remain") and
// leaves the cursor where it was.
class ByteReader {
 public:
  ByteReader() = default;
  ByteReader(const uint8_t* data, size_t size) : data_(data), size_(data ? size : 0) {}
  explicit ByteReader(ByteSpan span) : ByteReader(span.data, span.size) {}

  size_t size() const { return size_; }
  size_t position() const { return pos_; }
  size_t remaining() const { return size_ - pos_; }
  bool at_end() const { return pos_ == size_; }
  const uint8_t* cursor() const { return data_ + pos_; }

  Status read_u8(uint8_t* out);
  Status read_u16(uint16_t* out);  // little-endian
  Status read_u32(uint32_t* out);  // little-endian
  Status read_u64(uint64_t* out);  // little-endian
  Status read_f64(double* out);    // IEEE-754 binary64, little-endian bit pattern
  Status read_f32(float* out);     // IEEE-754 binary32, little-endian bit pattern
  // Unsigned LEB128: 7 bits per byte, low group first, high bit = "more".
  // At most 5 bytes (32-bit) / 10 bytes (64-bit). Rejects with kCorrupt: a
  // value that does not fit, and an over-long encoding (a last byte of 0x00
  // after the first), so every value has exactly one encoding.
  Status read_varint32(uint32_t* out);
  Status read_varint64(uint64_t* out);
  // A view of the next n bytes (no copy); advances past them.
  Status read_bytes(size_t n, ByteSpan* out);
  Status skip(size_t n);
  // kCorrupt "<what>: N trailing bytes" unless the reader is at its end.
  Status expect_end(const char* what) const;

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
  size_t pos_ = 0;
};

// Result of trying to decode a varint from bytes that may be incomplete
// (used by the incremental container reader).
enum class VarintParse { kOk, kNeedMore, kInvalid };
// Decodes a varint of at most max_bytes (5 or 10) from [data, data+size).
// kNeedMore: all available bytes have the continuation bit and fewer than
// max_bytes were seen. kInvalid: overflow or over-long encoding.
VarintParse parse_varint(const uint8_t* data, size_t size, int max_bytes, uint64_t* value, size_t* length);

// Appends to a byte vector. Never fails (allocation failure aborts, as
// elsewhere in the encoder).
class ByteWriter {
 public:
  void write_u8(uint8_t v) { bytes_.push_back(v); }
  void write_u16(uint16_t v);
  void write_u32(uint32_t v);
  void write_u64(uint64_t v);
  void write_f64(double v);
  void write_f32(float v);
  void write_varint(uint64_t v);  // minimal-length LEB128
  void write_bytes(const uint8_t* data, size_t size);
  void write_bytes(const std::vector<uint8_t>& v) { write_bytes(v.data(), v.size()); }

  size_t size() const { return bytes_.size(); }
  const std::vector<uint8_t>& bytes() const { return bytes_; }
  std::vector<uint8_t>& mutable_bytes() { return bytes_; }
  std::vector<uint8_t> take() { return std::move(bytes_); }

 private:
  std::vector<uint8_t> bytes_;
};

// Number of bytes write_varint uses for v (1..10).
size_t varint_size(uint64_t v);

// Reads unsigned fields of 0..32 bits, least significant bit first, from bytes
// taken in order (bit 0 of byte 0 is the first bit). Safe on untrusted input:
// a read past the end returns kTruncated.
class BitReader {
 public:
  BitReader(const uint8_t* data, size_t size) : data_(data), size_(data ? size : 0) {}
  uint64_t bits_remaining() const { return uint64_t(size_) * 8 - bit_pos_; }
  Status read_bits(int count, uint32_t* out);  // 0 ≤ count ≤ 32
  // kCorrupt unless the bits up to the next byte boundary are zero and no
  // byte follows that boundary.
  Status expect_zero_padding_and_end(const char* what) const;

 private:
  const uint8_t* data_;
  size_t size_;
  uint64_t bit_pos_ = 0;
};

// Writes the same layout as BitReader reads; finish() pads with zero bits.
class BitWriter {
 public:
  void write_bits(uint32_t value, int count);  // 0 ≤ count ≤ 32, value < 2^count
  std::vector<uint8_t> finish();

 private:
  std::vector<uint8_t> bytes_;
  uint64_t acc_ = 0;
  int acc_bits_ = 0;
};

}  // namespace nmc
