// The .nmc container: header, table of contents, chunks (spec/01-container.md).
// The reader is an explicit state machine (after zstd's ZSTD_dStage): each
// stage waits for exactly the bytes it needs, then validates them in full
// before anything derived from them is allocated.
#include "nmc/format/container.h"

#include <cmath>
#include <cstring>

namespace nmc {

namespace {

constexpr size_t kPreambleSize = 11;  // magic (8) + major + minor + flags
// Smallest header body: two 1-byte varints, 6 × f64, four u8, two 1-byte varints.
constexpr uint32_t kMinHeaderBody = 1 + 1 + 48 + 4 + 1 + 1;
// TOC entry: type u8 + flags u8 + size varint64 (1..10) + checksum u32:
// at least 7 bytes, at most 16. These ratios bound the entry count by the TOC
// size before the entry vector is allocated.
constexpr uint64_t kMinTocEntry = 7;
constexpr uint64_t kMaxTocEntry = 16;
constexpr int kMaxLevelsOnDisk = 31;
const double kMaxBoxMagnitude = std::ldexp(1.0, 1000);

// NMC_FAILURE with the code chosen at run time.
#define NMC_FAILURE_WITH(code, ...) ::nmc::make_failure(code, __FILE__, __LINE__, __VA_ARGS__)

uint32_t load_u32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

// Format-range rules of the header (spec/01 §4), reported with `code`
// (kCorrupt when reading, kInvalidArgument when writing).
Status check_header_ranges(const FileHeader& h, StatusCode code) {
  double extent = 0;
  for (int i = 0; i < 3; ++i) {
    // |coordinate| ≤ 2^1000 keeps every dequantized base position (and its
    // sums in the predictor) finite: no NaN or infinity by construction.
    if (!(std::fabs(h.box_min[i]) <= kMaxBoxMagnitude) || !(std::fabs(h.box_max[i]) <= kMaxBoxMagnitude))
      return NMC_FAILURE_WITH(code, "header: input bounding box is not finite or exceeds 2^1000");
    if (h.box_min[i] > h.box_max[i]) return NMC_FAILURE_WITH(code, "header: bounding box min > max on axis %d", i);
    const double side = h.box_max[i] - h.box_min[i];
    if (!std::isfinite(side)) return NMC_FAILURE_WITH(code, "header: bounding box side overflows");
    if (side > extent) extent = side;
  }
  if (!(extent > 0)) return NMC_FAILURE_WITH(code, "header: bounding box has no extent");
  if (h.levels > kMaxLevelsOnDisk) return NMC_FAILURE_WITH(code, "header: Levels %u > 31", unsigned(h.levels));
  if (h.position_bits < 1 || h.position_bits > 31)
    return NMC_FAILURE_WITH(code, "header: Position_Bits %u outside 1..31", unsigned(h.position_bits));
  uint64_t prev = 0;
  for (size_t i = 0; i < h.rd_table.size(); ++i) {
    if (h.rd_table[i].chunk_bytes <= prev)
      return NMC_FAILURE_WITH(code, "header: rd table entry %zu is not strictly increasing", i);
    prev = h.rd_table[i].chunk_bytes;
  }
  return Status::ok();
}

Status check_header_limits(const FileHeader& h, const DecodeLimits& limits) {
  if (h.levels > limits.max_levels)
    return NMC_FAILURE(kLimitExceeded, "header: %u levels, limit %u", unsigned(h.levels), limits.max_levels);
  return Status::ok();
}

void write_header_body(const FileHeader& h, ByteWriter* w) {
  w->write_varint(h.input_vertex_count);
  w->write_varint(h.input_face_count);
  for (int i = 0; i < 3; ++i) w->write_f64(h.box_min[i]);
  for (int i = 0; i < 3; ++i) w->write_f64(h.box_max[i]);
  w->write_u8(h.levels);
  w->write_u8(h.position_bits);
  w->write_u8(h.predictor_id);
  w->write_u8(h.normal_id);
  w->write_varint(h.coder_params.size());
  w->write_bytes(h.coder_params);
  w->write_varint(h.rd_table.size());
  uint64_t prev = 0;
  for (const RdPoint& p : h.rd_table) {
    w->write_varint(p.chunk_bytes - prev);  // delta ≥ 1
    w->write_varint(p.psnr_centi_db);
    prev = p.chunk_bytes;
  }
}

Status parse_header_body(const uint8_t* data, size_t size, FileHeader* h) {
  ByteReader r(data, size);
  // Inside a length-delimited, checksummed block a short read is corruption.
  auto corrupt = [](const Status& s, const char* field) {
    return s.is_ok() ? s : NMC_FAILURE(kCorrupt, "header: %s: %s", field, s.message().c_str());
  };
  Status s;
  if (!(s = corrupt(r.read_varint64(&h->input_vertex_count), "Input_Vertex_Count"))) return s;
  if (!(s = corrupt(r.read_varint64(&h->input_face_count), "Input_Face_Count"))) return s;
  for (int i = 0; i < 3; ++i)
    if (!(s = corrupt(r.read_f64(&h->box_min[i]), "Box_Min"))) return s;
  for (int i = 0; i < 3; ++i)
    if (!(s = corrupt(r.read_f64(&h->box_max[i]), "Box_Max"))) return s;
  if (!(s = corrupt(r.read_u8(&h->levels), "Levels"))) return s;
  if (!(s = corrupt(r.read_u8(&h->position_bits), "Position_Bits"))) return s;
  if (!(s = corrupt(r.read_u8(&h->predictor_id), "Predictor_Id"))) return s;
  if (!(s = corrupt(r.read_u8(&h->normal_id), "Normal_Id"))) return s;
  uint32_t params_size = 0;
  if (!(s = corrupt(r.read_varint32(&params_size), "Coder_Params_Size"))) return s;
  ByteSpan params;
  // read_bytes checks params_size against the bytes remaining before the copy.
  if (!(s = corrupt(r.read_bytes(params_size, &params), "Coder_Params"))) return s;
  h->coder_params.assign(params.data, params.data + params.size);
  uint32_t rd_count = 0;
  if (!(s = corrupt(r.read_varint32(&rd_count), "Rd_Count"))) return s;
  // Each entry is two varints of at least one byte each.
  if (uint64_t(rd_count) * 2 > r.remaining())
    return NMC_FAILURE(kCorrupt, "header: Rd_Count %u needs %llu bytes, %zu remain", rd_count,
                       static_cast<unsigned long long>(uint64_t(rd_count) * 2), r.remaining());
  h->rd_table.clear();
  h->rd_table.reserve(rd_count);
  uint64_t total = 0;
  for (uint32_t i = 0; i < rd_count; ++i) {
    uint64_t delta = 0;
    uint32_t psnr = 0;
    if (!(s = corrupt(r.read_varint64(&delta), "Rd_Bytes_Delta"))) return s;
    if (!(s = corrupt(r.read_varint32(&psnr), "Rd_Psnr"))) return s;
    if (delta == 0) return NMC_FAILURE(kCorrupt, "header: rd table entry %u has a zero byte delta", i);
    if (delta > UINT64_MAX - total) return NMC_FAILURE(kCorrupt, "header: rd table entry %u overflows", i);
    total += delta;
    h->rd_table.push_back({total, psnr});
  }
  if (!(s = r.expect_end("header"))) return s;
  return check_header_ranges(*h, StatusCode::kCorrupt);
}

// Chunk-order rules (spec/01 §5): exactly one base mesh chunk, before every
// bit-plane chunk; type 0 is invalid; flags are reserved. Fills ordinals.
Status check_chunk_list(std::vector<ChunkInfo>* toc, StatusCode code) {
  uint32_t counts[256] = {};
  bool partial_seen = false;
  for (size_t i = 0; i < toc->size(); ++i) {
    ChunkInfo& c = (*toc)[i];
    const uint8_t t = static_cast<uint8_t>(c.type);
    if (c.type == ChunkType::kReserved) return NMC_FAILURE_WITH(code, "toc: chunk %zu has reserved type 0", i);
    const uint8_t allowed = c.type == ChunkType::kBitPlane ? kChunkFlagPartial : 0;
    if ((c.flags & ~allowed) != 0)
      return NMC_FAILURE_WITH(code, "toc: chunk %zu has reserved flag bits set (0x%02x)", i, unsigned(c.flags));
    if (c.type == ChunkType::kBitPlane && partial_seen)
      return NMC_FAILURE_WITH(code, "toc: bit-plane chunk %zu follows a partial bit-plane", i);
    if (c.type == ChunkType::kBitPlane && (c.flags & kChunkFlagPartial)) partial_seen = true;
    if (c.type == ChunkType::kBitPlane && counts[uint8_t(ChunkType::kBaseMesh)] == 0)
      return NMC_FAILURE_WITH(code, "toc: bit-plane chunk %zu precedes the base mesh chunk", i);
    if (c.type == ChunkType::kBaseMesh && counts[t] == 1)
      return NMC_FAILURE_WITH(code, "toc: second base mesh chunk at %zu", i);
    c.ordinal = counts[t]++;
  }
  if (counts[uint8_t(ChunkType::kBaseMesh)] == 0) return NMC_FAILURE_WITH(code, "toc: no base mesh chunk");
  return Status::ok();
}

Status parse_toc_body(const uint8_t* data, size_t size, const DecodeLimits& limits, std::vector<ChunkInfo>* toc) {
  ByteReader r(data, size);
  uint32_t count = 0;
  Status s = r.read_varint32(&count);
  if (!s) return NMC_FAILURE(kCorrupt, "toc: Chunk_Count: %s", s.message().c_str());
  if (count > limits.max_chunk_count)
    return NMC_FAILURE(kLimitExceeded, "toc: %u chunks, limit %u", count, limits.max_chunk_count);
  if (uint64_t(count) * kMinTocEntry > r.remaining())
    return NMC_FAILURE(kCorrupt, "toc: %u entries need at least %llu bytes, %zu remain", count,
                       static_cast<unsigned long long>(uint64_t(count) * kMinTocEntry), r.remaining());
  toc->clear();
  toc->reserve(count);
  for (uint32_t i = 0; i < count; ++i) {
    ChunkInfo c;
    uint8_t type = 0;
    // Cannot fail short: count × 7 ≤ remaining was checked, but the varint
    // may be longer than one byte, so each read is still checked.
    if (!(s = r.read_u8(&type)) || !(s = r.read_u8(&c.flags)) || !(s = r.read_varint64(&c.size)) ||
        !(s = r.read_u32(&c.checksum)))
      return NMC_FAILURE(kCorrupt, "toc: entry %u: %s", i, s.message().c_str());
    c.type = static_cast<ChunkType>(type);
    if (c.size > limits.max_chunk_bytes)
      return NMC_FAILURE(kLimitExceeded, "toc: chunk %u is %llu bytes, limit %llu", i,
                         static_cast<unsigned long long>(c.size),
                         static_cast<unsigned long long>(limits.max_chunk_bytes));
    toc->push_back(c);
  }
  NMC_RETURN_IF_ERROR(r.expect_end("toc"));
  return check_chunk_list(toc, StatusCode::kCorrupt);
}

}  // namespace

const char* chunk_type_name(ChunkType type) {
  switch (type) {
    case ChunkType::kReserved: return "reserved";
    case ChunkType::kBaseMesh: return "base mesh";
    case ChunkType::kBitPlane: return "bit-plane";
    case ChunkType::kMetadata: return "metadata";
  }
  return "unknown";
}

std::string describe_chunk(const std::vector<ChunkInfo>& toc, size_t index) {
  std::string s = "chunk " + std::to_string(index);
  if (index >= toc.size()) return s;
  const ChunkInfo& c = toc[index];
  switch (c.type) {
    case ChunkType::kBaseMesh: return s + " (base mesh)";
    case ChunkType::kBitPlane: return s + " (bit-plane " + std::to_string(c.ordinal) + ")";
    case ChunkType::kMetadata: return s + " (metadata)";
    default: return s + " (unknown type " + std::to_string(unsigned(c.type)) + ")";
  }
}

const char* container_event_name(ContainerEvent e) {
  switch (e) {
    case ContainerEvent::kNone: return "none";
    case ContainerEvent::kHeader: return "header";
    case ContainerEvent::kToc: return "toc";
    case ContainerEvent::kChunkBegin: return "chunk begin";
    case ContainerEvent::kChunkData: return "chunk data";
    case ContainerEvent::kChunkEnd: return "chunk end";
    case ContainerEvent::kEnd: return "end";
  }
  return "unknown";
}

// ---------------------------------------------------------------- writer

namespace {

struct Serialized {
  std::vector<uint8_t> head;  // preamble .. TOC checksum
  std::vector<ChunkInfo> toc;
};

Status serialize_head(const FileHeader& header, const std::vector<ChunkPayload>& chunks, Serialized* out) {
  NMC_RETURN_IF_ERROR(check_header_ranges(header, StatusCode::kInvalidArgument));
  uint64_t total_chunk_bytes = 0;
  out->toc.clear();
  for (const ChunkPayload& p : chunks) {
    ChunkInfo c;
    c.type = p.type;
    c.flags = p.flags;
    c.size = p.bytes.size();
    c.checksum = checksum32(p.bytes.data(), p.bytes.size());
    total_chunk_bytes += c.size;
    out->toc.push_back(c);
  }
  NMC_RETURN_IF_ERROR(check_chunk_list(&out->toc, StatusCode::kInvalidArgument));
  if (!header.rd_table.empty() && header.rd_table.back().chunk_bytes > total_chunk_bytes)
    return NMC_FAILURE(kInvalidArgument, "rd table reaches byte %llu of %llu chunk bytes",
                       static_cast<unsigned long long>(header.rd_table.back().chunk_bytes),
                       static_cast<unsigned long long>(total_chunk_bytes));
  ByteWriter body;
  write_header_body(header, &body);
  if (body.size() > UINT32_MAX) return NMC_FAILURE(kInvalidArgument, "header too large");
  ByteWriter w;
  w.write_bytes(kMagic.data(), kMagic.size());
  w.write_u8(kFormatMajor);
  w.write_u8(kFormatMinor);
  w.write_u8(0);  // flags: all reserved
  w.write_varint(body.size());
  w.write_bytes(body.bytes());
  w.write_u32(checksum32(w.bytes().data(), w.size()));
  ByteWriter toc;
  toc.write_varint(out->toc.size());
  for (const ChunkInfo& c : out->toc) {
    toc.write_u8(static_cast<uint8_t>(c.type));
    toc.write_u8(c.flags);
    toc.write_varint(c.size);
    toc.write_u32(c.checksum);
  }
  const size_t toc_start = w.size();
  w.write_varint(toc.size());
  w.write_bytes(toc.bytes());
  w.write_u32(checksum32(w.bytes().data() + toc_start, w.size() - toc_start));
  out->head = w.take();
  return Status::ok();
}

}  // namespace

StatusOr<std::vector<uint8_t>> write_container(const FileHeader& header, const std::vector<ChunkPayload>& chunks) {
  Serialized s;
  NMC_RETURN_IF_ERROR(serialize_head(header, chunks, &s));
  std::vector<uint8_t> file = std::move(s.head);
  for (const ChunkPayload& p : chunks) file.insert(file.end(), p.bytes.begin(), p.bytes.end());
  return file;
}

uint64_t container_size(const FileHeader& header, const std::vector<ChunkPayload>& chunks) {
  Serialized s;
  if (!serialize_head(header, chunks, &s)) return 0;
  uint64_t n = s.head.size();
  for (const ChunkPayload& p : chunks) n += p.bytes.size();
  return n;
}

// ---------------------------------------------------------------- reader

ContainerReader::ContainerReader(const DecodeLimits& limits, const ContainerReaderOptions& options)
    : limits_(limits), options_(options) {}

Status ContainerReader::fail(Status s) {
  stage_ = Stage::kFailed;
  error_ = s;
  in_.clear();
  in_pos_ = 0;
  return s;
}

Status ContainerReader::feed(const uint8_t* data, size_t size) {
  if (stage_ == Stage::kFailed) return error_;
  if (closed_) return NMC_FAILURE(kInvalidArgument, "feed() after close()");
  if (size == 0) return Status::ok();
  if (data == nullptr) return NMC_FAILURE(kInvalidArgument, "feed(nullptr, %zu)", size);
  if (size > limits_.max_file_bytes - fed_)  // fed_ ≤ max_file_bytes always holds
    return fail(NMC_FAILURE(kLimitExceeded, "input exceeds %llu bytes",
                            static_cast<unsigned long long>(limits_.max_file_bytes)));
  fed_ += size;
  in_.insert(in_.end(), data, data + size);
  return Status::ok();
}

void ContainerReader::close() { closed_ = true; }

void ContainerReader::consume(size_t n) {
  in_pos_ += n;
  consumed_ += n;
  if (in_pos_ == in_.size()) {
    in_.clear();
    in_pos_ = 0;
  } else if (in_pos_ >= 4096 && in_pos_ * 2 >= in_.size()) {
    in_.erase(in_.begin(), in_.begin() + static_cast<std::ptrdiff_t>(in_pos_));
    in_pos_ = 0;
  }
}

Status ContainerReader::next(ContainerEvent* event) {
  *event = ContainerEvent::kNone;
  if (stage_ == Stage::kFailed) return error_;
  Status s = step(event);
  if (s.is_ok()) return s;
  if (s.code() != StatusCode::kNeedMoreInput) return fail(s);
  if (!closed_) return s;
  // Closed and blocked: say where the input ended.
  switch (stage_) {
    case Stage::kPreamble:
    case Stage::kHeaderSize:
    case Stage::kHeaderBody:
      return fail(NMC_FAILURE(kTruncated, "input ends in the file header (%llu bytes)",
                              static_cast<unsigned long long>(fed_)));
    case Stage::kTocSize:
    case Stage::kTocBody:
      return fail(NMC_FAILURE(kTruncated, "input ends in the table of contents (%llu bytes)",
                              static_cast<unsigned long long>(fed_)));
    case Stage::kChunkBody:
      return fail(NMC_FAILURE(kTruncated, "input ends in %s: %zu of %llu bytes (%zu of %zu chunks complete)",
                              describe_chunk(toc_, chunk_).c_str(), chunk_buf_.size(),
                              static_cast<unsigned long long>(toc_[chunk_].size), complete_, toc_.size()));
    default:
      return fail(NMC_FAILURE(kTruncated, "input ends before %s (%zu of %zu chunks complete)",
                              describe_chunk(toc_, next_chunk_).c_str(), complete_, toc_.size()));
  }
}

Status ContainerReader::step(ContainerEvent* event) {
  const Status need = Status(StatusCode::kNeedMoreInput, "need more input");
  for (;;) {
    switch (stage_) {
      case Stage::kPreamble: {
        // The magic is checked byte by byte as it arrives, so a non-.nmc file
        // is rejected at its first differing byte.
        const size_t n = available() < kMagic.size() ? available() : kMagic.size();
        if (n > 0 && std::memcmp(avail_data(), kMagic.data(), n) != 0)
          return NMC_FAILURE(kCorrupt, "not an .nmc file (bad magic)");
        if (available() < kPreambleSize) return need;
        const uint8_t* p = avail_data();
        if (p[8] != kFormatMajor || p[9] != kFormatMinor)
          return NMC_FAILURE(kUnsupportedVersion, "format version %u.%u, this decoder reads %u.%u", p[8], p[9],
                             kFormatMajor, kFormatMinor);
        if (p[10] != 0) return NMC_FAILURE(kCorrupt, "reserved file flag bits set (0x%02x)", p[10]);
        header_.format_major = p[8];
        header_.format_minor = p[9];
        prefix_.assign(p, p + kPreambleSize);
        consume(kPreambleSize);
        stage_ = Stage::kHeaderSize;
        break;
      }
      case Stage::kHeaderSize:
      case Stage::kTocSize: {
        const bool is_header = stage_ == Stage::kHeaderSize;
        uint64_t v = 0;
        size_t len = 0;
        switch (parse_varint(avail_data(), available(), 5, &v, &len)) {
          case VarintParse::kNeedMore: return need;
          case VarintParse::kInvalid:
            return NMC_FAILURE(kCorrupt, "%s size: invalid varint", is_header ? "header" : "toc");
          case VarintParse::kOk: break;
        }
        if (is_header) {
          if (v > limits_.max_header_bytes)
            return NMC_FAILURE(kLimitExceeded, "header is %llu bytes, limit %u", static_cast<unsigned long long>(v),
                               limits_.max_header_bytes);
          if (v < kMinHeaderBody)
            return NMC_FAILURE(kCorrupt, "header is %llu bytes, at least %u needed",
                               static_cast<unsigned long long>(v), kMinHeaderBody);
        } else {
          // A TOC of max_chunk_count entries of the largest size, plus its count.
          const uint64_t max_toc = 5 + kMaxTocEntry * uint64_t(limits_.max_chunk_count);
          if (v > max_toc)
            return NMC_FAILURE(kLimitExceeded, "toc is %llu bytes, limit %llu for %u chunks",
                               static_cast<unsigned long long>(v), static_cast<unsigned long long>(max_toc),
                               limits_.max_chunk_count);
          if (v < 1) return NMC_FAILURE(kCorrupt, "toc is empty");
          prefix_.clear();
        }
        prefix_.insert(prefix_.end(), avail_data(), avail_data() + len);
        consume(len);
        block_size_ = v;
        stage_ = is_header ? Stage::kHeaderBody : Stage::kTocBody;
        break;
      }
      case Stage::kHeaderBody:
      case Stage::kTocBody: {
        const bool is_header = stage_ == Stage::kHeaderBody;
        // block_size_ ≤ max_header_bytes or the TOC bound: both far below SIZE_MAX.
        const size_t body = static_cast<size_t>(block_size_);
        if (available() < 4 || available() - 4 < body) return need;
        const size_t start = prefix_.size();
        prefix_.insert(prefix_.end(), avail_data(), avail_data() + body);
        const uint32_t stored = load_u32(avail_data() + body);
        const uint32_t computed = checksum32(prefix_.data(), prefix_.size());
        if (stored != computed)
          return NMC_FAILURE(kCorrupt, "%s: checksum mismatch (stored %08x, computed %08x)",
                             is_header ? "header" : "toc", stored, computed);
        if (is_header) {
          NMC_RETURN_IF_ERROR(parse_header_body(prefix_.data() + start, body, &header_));
          NMC_RETURN_IF_ERROR(check_header_limits(header_, limits_));
        } else {
          NMC_RETURN_IF_ERROR(parse_toc_body(prefix_.data() + start, body, limits_, &toc_));
        }
        consume(body + 4);
        prefix_.clear();
        prefix_.shrink_to_fit();
        if (is_header) {
          stage_ = Stage::kTocSize;
          *event = ContainerEvent::kHeader;
          return Status::ok();
        }
        // Offsets, and the whole file size against the limit.
        chunk_area_offset_ = consumed_;
        uint64_t offset = consumed_;
        for (size_t i = 0; i < toc_.size(); ++i) {
          toc_[i].offset = offset;
          if (toc_[i].size > limits_.max_file_bytes || offset > limits_.max_file_bytes - toc_[i].size)
            return NMC_FAILURE(kLimitExceeded, "toc: file would exceed %llu bytes at %s",
                               static_cast<unsigned long long>(limits_.max_file_bytes),
                               describe_chunk(toc_, i).c_str());
          offset += toc_[i].size;
        }
        const uint64_t chunk_total = offset - chunk_area_offset_;
        if (!header_.rd_table.empty() && header_.rd_table.back().chunk_bytes > chunk_total)
          return NMC_FAILURE(kCorrupt, "header: rd table reaches byte %llu of %llu chunk bytes",
                             static_cast<unsigned long long>(header_.rd_table.back().chunk_bytes),
                             static_cast<unsigned long long>(chunk_total));
        stage_ = Stage::kChunkBegin;
        next_chunk_ = 0;
        *event = ContainerEvent::kToc;
        return Status::ok();
      }
      case Stage::kChunkBegin: {
        chunk_ = next_chunk_;
        chunk_buf_.clear();
        new_from_ = 0;
        if (chunk_ == toc_.size()) {
          stage_ = Stage::kEnd;
          end_emitted_ = true;
          *event = ContainerEvent::kEnd;
          return Status::ok();
        }
        stage_ = Stage::kChunkBody;
        *event = ContainerEvent::kChunkBegin;
        return Status::ok();
      }
      case Stage::kChunkBody: {
        const ChunkInfo& c = toc_[chunk_];
        const uint64_t missing = c.size - chunk_buf_.size();
        if (missing > 0) {
          if (available() == 0) return need;
          const size_t take = available() < missing ? available() : static_cast<size_t>(missing);
          new_from_ = chunk_buf_.size();
          chunk_buf_.insert(chunk_buf_.end(), avail_data(), avail_data() + take);
          consume(take);
          *event = ContainerEvent::kChunkData;
          return Status::ok();
        }
        new_from_ = chunk_buf_.size();
        if (options_.verify_checksums) {
          const uint32_t computed = checksum32(chunk_buf_.data(), chunk_buf_.size());
          if (computed != c.checksum)
            return NMC_FAILURE(kCorrupt, "%s: checksum mismatch (stored %08x, computed %08x)",
                               describe_chunk(toc_, chunk_).c_str(), c.checksum, computed);
        }
        ++complete_;
        next_chunk_ = chunk_ + 1;
        stage_ = Stage::kChunkBegin;
        *event = ContainerEvent::kChunkEnd;
        return Status::ok();
      }
      case Stage::kEnd: {
        if (available() > 0)
          return NMC_FAILURE(kCorrupt, "%zu trailing bytes after the last chunk", available());
        if (!closed_) return need;
        *event = ContainerEvent::kEnd;
        return Status::ok();
      }
      case Stage::kFailed:
        return error_;
    }
  }
}

Status ContainerReader::finish() {
  close();
  for (;;) {
    ContainerEvent ev;
    Status s = next(&ev);
    if (!s) return s;
    if (ev == ContainerEvent::kEnd) {
      // One more step rejects trailing bytes (closed: kOk/kEnd otherwise).
      Status t = next(&ev);
      return t;
    }
  }
}

// ---------------------------------------------------------------- one-shot parser

Status parse_container(const uint8_t* data, size_t size, const DecodeLimits& limits, ParsedContainer* out,
                       const ContainerReaderOptions& options) {
  *out = ParsedContainer();
  ContainerReader reader(limits, options);
  NMC_RETURN_IF_ERROR(reader.feed(data, size));
  reader.close();
  for (;;) {
    ContainerEvent ev;
    Status s = reader.next(&ev);
    if (!s) return s;
    switch (ev) {
      case ContainerEvent::kHeader:
        out->header = reader.header();
        out->have_header = true;
        break;
      case ContainerEvent::kToc:
        out->toc = reader.toc();
        out->have_toc = true;
        out->chunk_area_offset = reader.chunk_area_offset();
        break;
      case ContainerEvent::kChunkEnd: {
        // The reader verified the chunk; hand out a view of the caller's bytes.
        const ChunkInfo& c = out->toc[reader.chunk_index()];
        out->chunks.push_back({data + c.offset, static_cast<size_t>(c.size)});
        break;
      }
      case ContainerEvent::kEnd:
        return reader.finish();
      default:
        break;
    }
  }
}

}  // namespace nmc
