// The checked byte reader/writer (spec/01 §2). Bounds are checked by
// subtraction only: `remaining() < needed`.
#include "nmc/format/byte_io.h"

#include <cstring>

namespace nmc {

namespace {

Status short_read(size_t needed, size_t remaining) {
  return NMC_FAILURE(kTruncated, "needs %zu bytes, %zu remain", needed, remaining);
}

uint64_t load_le(const uint8_t* p, int n) {
  uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

}  // namespace

Status ByteReader::read_u8(uint8_t* out) {
  if (remaining() < 1) return short_read(1, remaining());
  *out = data_[pos_++];
  return Status::ok();
}

Status ByteReader::read_u16(uint16_t* out) {
  if (remaining() < 2) return short_read(2, remaining());
  *out = static_cast<uint16_t>(load_le(data_ + pos_, 2));
  pos_ += 2;
  return Status::ok();
}

Status ByteReader::read_u32(uint32_t* out) {
  if (remaining() < 4) return short_read(4, remaining());
  *out = static_cast<uint32_t>(load_le(data_ + pos_, 4));
  pos_ += 4;
  return Status::ok();
}

Status ByteReader::read_u64(uint64_t* out) {
  if (remaining() < 8) return short_read(8, remaining());
  *out = load_le(data_ + pos_, 8);
  pos_ += 8;
  return Status::ok();
}

Status ByteReader::read_f64(double* out) {
  uint64_t bits = 0;
  NMC_RETURN_IF_ERROR(read_u64(&bits));
  std::memcpy(out, &bits, sizeof bits);
  return Status::ok();
}

Status ByteReader::read_f32(float* out) {
  uint32_t bits = 0;
  NMC_RETURN_IF_ERROR(read_u32(&bits));
  std::memcpy(out, &bits, sizeof bits);
  return Status::ok();
}

VarintParse parse_varint(const uint8_t* data, size_t size, int max_bytes, uint64_t* value, size_t* length) {
  uint64_t v = 0;
  const int value_bits = max_bytes == 5 ? 32 : 64;
  for (int i = 0; i < max_bytes; ++i) {
    if (static_cast<size_t>(i) >= size) return VarintParse::kNeedMore;
    const uint8_t b = data[i];
    const uint64_t group = b & 0x7F;
    const int shift = 7 * i;
    // Bits of this group that land at or above value_bits must be zero.
    if (shift + 7 > value_bits && (group >> (value_bits - shift)) != 0) return VarintParse::kInvalid;
    v |= group << shift;
    if ((b & 0x80) == 0) {
      if (i > 0 && b == 0) return VarintParse::kInvalid;  // over-long: a zero last group
      *value = v;
      *length = static_cast<size_t>(i) + 1;
      return VarintParse::kOk;
    }
  }
  return VarintParse::kInvalid;  // continuation bit set on the last allowed byte
}

Status ByteReader::read_varint32(uint32_t* out) {
  uint64_t v = 0;
  size_t len = 0;
  switch (parse_varint(cursor(), remaining(), 5, &v, &len)) {
    case VarintParse::kNeedMore: return NMC_FAILURE(kTruncated, "varint: input ends inside it");
    case VarintParse::kInvalid: return NMC_FAILURE(kCorrupt, "varint: over-long or larger than 32 bits");
    case VarintParse::kOk: break;
  }
  *out = static_cast<uint32_t>(v);
  pos_ += len;
  return Status::ok();
}

Status ByteReader::read_varint64(uint64_t* out) {
  uint64_t v = 0;
  size_t len = 0;
  switch (parse_varint(cursor(), remaining(), 10, &v, &len)) {
    case VarintParse::kNeedMore: return NMC_FAILURE(kTruncated, "varint: input ends inside it");
    case VarintParse::kInvalid: return NMC_FAILURE(kCorrupt, "varint: over-long or larger than 64 bits");
    case VarintParse::kOk: break;
  }
  *out = v;
  pos_ += len;
  return Status::ok();
}

Status ByteReader::read_bytes(size_t n, ByteSpan* out) {
  if (remaining() < n) return short_read(n, remaining());
  out->data = data_ + pos_;
  out->size = n;
  pos_ += n;
  return Status::ok();
}

Status ByteReader::skip(size_t n) {
  if (remaining() < n) return short_read(n, remaining());
  pos_ += n;
  return Status::ok();
}

Status ByteReader::expect_end(const char* what) const {
  if (!at_end()) return NMC_FAILURE(kCorrupt, "%s: %zu trailing bytes", what, remaining());
  return Status::ok();
}

void ByteWriter::write_u16(uint16_t v) {
  for (int i = 0; i < 2; ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void ByteWriter::write_u32(uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void ByteWriter::write_u64(uint64_t v) {
  for (int i = 0; i < 8; ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void ByteWriter::write_f64(double v) {
  uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  write_u64(bits);
}
void ByteWriter::write_f32(float v) {
  uint32_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  write_u32(bits);
}
void ByteWriter::write_varint(uint64_t v) {
  while (v >= 0x80) {
    bytes_.push_back(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  bytes_.push_back(static_cast<uint8_t>(v));
}
void ByteWriter::write_bytes(const uint8_t* data, size_t size) {
  if (size) bytes_.insert(bytes_.end(), data, data + size);
}

size_t varint_size(uint64_t v) {
  size_t n = 1;
  while (v >= 0x80) {
    v >>= 7;
    ++n;
  }
  return n;
}

Status BitReader::read_bits(int count, uint32_t* out) {
  if (count < 0 || count > 32) return NMC_FAILURE(kInvalidArgument, "read_bits: count %d", count);
  if (bits_remaining() < static_cast<uint64_t>(count))
    return NMC_FAILURE(kTruncated, "needs %d bits, %llu remain", count,
                       static_cast<unsigned long long>(bits_remaining()));
  uint64_t v = 0;
  int got = 0;
  while (got < count) {
    const size_t byte = static_cast<size_t>(bit_pos_ >> 3);
    const int off = static_cast<int>(bit_pos_ & 7);
    const int take = (8 - off) < (count - got) ? (8 - off) : (count - got);
    const uint64_t bits = (static_cast<uint64_t>(data_[byte]) >> off) & ((1u << take) - 1);
    v |= bits << got;
    got += take;
    bit_pos_ += static_cast<uint64_t>(take);
  }
  *out = static_cast<uint32_t>(v);
  return Status::ok();
}

Status BitReader::expect_zero_padding_and_end(const char* what) const {
  const uint64_t used_bytes = (bit_pos_ + 7) >> 3;
  if (used_bytes != size_)
    return NMC_FAILURE(kCorrupt, "%s: %llu trailing bytes", what,
                       static_cast<unsigned long long>(size_ - used_bytes));
  const int off = static_cast<int>(bit_pos_ & 7);
  if (off != 0 && (data_[size_ - 1] >> off) != 0) return NMC_FAILURE(kCorrupt, "%s: non-zero padding bits", what);
  return Status::ok();
}

void BitWriter::write_bits(uint32_t value, int count) {
  if (count <= 0) return;
  acc_ |= static_cast<uint64_t>(value & (count == 32 ? 0xFFFFFFFFu : ((1u << count) - 1))) << acc_bits_;
  acc_bits_ += count;
  while (acc_bits_ >= 8) {
    bytes_.push_back(static_cast<uint8_t>(acc_));
    acc_ >>= 8;
    acc_bits_ -= 8;
  }
}

std::vector<uint8_t> BitWriter::finish() {
  if (acc_bits_ > 0) bytes_.push_back(static_cast<uint8_t>(acc_));
  acc_ = 0;
  acc_bits_ = 0;
  return std::move(bytes_);
}

}  // namespace nmc
