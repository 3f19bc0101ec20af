// The .nmc container: header, table of contents, chunks (spec/01-container.md).
// The reader is an explicit state machine (after zstd's ZSTD_dStage): each
// stage waits for exactly the bytes it needs, then validates them in full
// before anything derived from them is allocated.
#include "nmc/format/container.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace nmc {

namespace {

constexpr size_t kPreambleSize = 11;  // magic (8) + major + minor + flags
// Smallest head body: two 1-byte varints, 6 × f32, two u8, the params size,
// the base size, the plane field and the extra count (1 byte each).
constexpr uint32_t kMinHeadBody = 1 + 1 + 24 + 2 + 1 + 1 + 1 + 1;
constexpr uint64_t kMaxInputVertices = uint64_t(1) << 62;  // so 2V and F fit in 63 bits
constexpr uint64_t kMaxInputFaces = uint64_t(1) << 63;

// NMC_FAILURE with the code chosen at run time.
#define NMC_FAILURE_WITH(code, ...) ::nmc::make_failure(code, __FILE__, __LINE__, __VA_ARGS__)

uint32_t load_u32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

uint64_t zigzag(int64_t v) { return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63); }
int64_t unzigzag(uint64_t z) { return static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1); }

constexpr double kMaxF32 = std::numeric_limits<float>::max();
// Only values within the binary32 range are converted (others would be UB).
bool is_f32(double v) { return std::fabs(v) <= kMaxF32 && static_cast<double>(static_cast<float>(v)) == v; }

// Format-range rules of the header fields (spec/01 §4), reported with `code`
// (kCorrupt when reading, kInvalidArgument when writing). Binary32 values
// that are finite keep every dequantized base position finite (spec/02 §2):
// no NaN or infinity by construction.
Status check_header_ranges(const FileHeader& h, StatusCode code) {
  if (h.input_vertex_count >= kMaxInputVertices)
    return NMC_FAILURE_WITH(code, "header: Input_Vertex_Count %llu is not below 2^62",
                            static_cast<unsigned long long>(h.input_vertex_count));
  if (h.input_face_count >= kMaxInputFaces)
    return NMC_FAILURE_WITH(code, "header: input face count %llu is not below 2^63",
                            static_cast<unsigned long long>(h.input_face_count));
  double extent = 0;
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(h.box_min[i]) || !std::isfinite(h.box_max[i]) || !is_f32(h.box_min[i]) ||
        !is_f32(h.box_max[i]))
      return NMC_FAILURE_WITH(code, "header: bounding box coordinate on axis %d is not a finite binary32", i);
    if (h.box_min[i] > h.box_max[i]) return NMC_FAILURE_WITH(code, "header: bounding box min > max on axis %d", i);
    const double side = h.box_max[i] - h.box_min[i];  // exact bounds ≤ 2^129: finite
    if (side > extent) extent = side;
  }
  if (!(extent > 0)) return NMC_FAILURE_WITH(code, "header: bounding box has no extent");
  if (h.levels > 31) return NMC_FAILURE_WITH(code, "header: Levels %u > 31", unsigned(h.levels));
  if (h.position_bits < 1 || h.position_bits > 31)
    return NMC_FAILURE_WITH(code, "header: Position_Bits %u outside 1..31", unsigned(h.position_bits));
  if (h.predictor_id > 7 || h.normal_id > 7)
    return NMC_FAILURE_WITH(code, "header: Predictor_Id %u or Normal_Id %u above 7", unsigned(h.predictor_id),
                            unsigned(h.normal_id));
  return Status::ok();
}

Status check_header_limits(const FileHeader& h, const DecodeLimits& limits) {
  if (h.levels > limits.max_levels)
    return NMC_FAILURE(kLimitExceeded, "header: %u levels, limit %u", unsigned(h.levels), limits.max_levels);
  return Status::ok();
}

// The TOC fields of the head (spec/01 §5), from the chunk list in file order.
void write_toc(const std::vector<ChunkInfo>& toc, ByteWriter* w) {
  size_t planes = 0;
  while (1 + planes < toc.size() && toc[1 + planes].type == ChunkType::kBitPlane) ++planes;
  const bool partial = planes > 0 && (toc[planes].flags & kChunkFlagPartial) != 0;
  w->write_varint(toc[0].size);
  w->write_varint(2 * uint64_t(planes) + (partial ? 1 : 0));
  for (size_t k = 1; k <= planes; ++k) w->write_varint(toc[k].size);
  w->write_varint(toc.size() - 1 - planes);
  for (size_t i = 1 + planes; i < toc.size(); ++i) {
    w->write_u8(static_cast<uint8_t>(toc[i].type));
    w->write_varint(toc[i].size);
  }
}

void write_head_body(const FileHeader& h, const std::vector<ChunkInfo>& toc, ByteWriter* w) {
  w->write_varint(h.input_vertex_count);
  w->write_varint(zigzag(static_cast<int64_t>(h.input_face_count) - static_cast<int64_t>(2 * h.input_vertex_count)));
  for (int i = 0; i < 3; ++i) w->write_f32(static_cast<float>(h.box_min[i]));
  for (int i = 0; i < 3; ++i) w->write_f32(static_cast<float>(h.box_max[i]));
  w->write_u8(static_cast<uint8_t>(h.levels | h.predictor_id << 5));
  w->write_u8(static_cast<uint8_t>(h.position_bits | h.normal_id << 5));
  w->write_varint(h.coder_params.size());
  w->write_bytes(h.coder_params);
  write_toc(toc, w);
}

// Inside the length-delimited, checksummed head a short read is corruption.
Status head_field(const Status& s, const char* field) {
  return s.is_ok() ? s : NMC_FAILURE(kCorrupt, "header: %s: %s", field, s.message().c_str());
}

Status parse_header_fields(ByteReader& r, FileHeader* h) {
  Status s;
  if (!(s = head_field(r.read_varint64(&h->input_vertex_count), "Input_Vertex_Count"))) return s;
  if (h->input_vertex_count >= kMaxInputVertices)
    return NMC_FAILURE(kCorrupt, "header: Input_Vertex_Count %llu is not below 2^62",
                       static_cast<unsigned long long>(h->input_vertex_count));
  uint64_t face_delta = 0;
  if (!(s = head_field(r.read_varint64(&face_delta), "Input_Face_Delta"))) return s;
  // F = 2V + d must lie in [0, 2^63); 2V < 2^63, so compare without overflow.
  const int64_t d = unzigzag(face_delta);
  const uint64_t twice_v = 2 * h->input_vertex_count;
  if (d < 0 ? uint64_t(-(d + 1)) + 1 > twice_v : uint64_t(d) >= kMaxInputFaces - twice_v)
    return NMC_FAILURE(kCorrupt, "header: Input_Face_Delta %lld gives a face count outside [0, 2^63)",
                       static_cast<long long>(d));
  h->input_face_count = d < 0 ? twice_v - (uint64_t(-(d + 1)) + 1) : twice_v + uint64_t(d);
  for (int i = 0; i < 6; ++i) {
    float v = 0;
    if (!(s = head_field(r.read_f32(&v), i < 3 ? "Box_Min" : "Box_Max"))) return s;
    (i < 3 ? h->box_min[i] : h->box_max[i - 3]) = v;
  }
  uint8_t a = 0, b = 0;
  if (!(s = head_field(r.read_u8(&a), "Levels_Predictor"))) return s;
  if (!(s = head_field(r.read_u8(&b), "Bits_Normal"))) return s;
  h->levels = a & 31;
  h->predictor_id = a >> 5;
  h->position_bits = b & 31;
  h->normal_id = b >> 5;
  uint32_t params_size = 0;
  if (!(s = head_field(r.read_varint32(&params_size), "Coder_Params_Size"))) return s;
  ByteSpan params;
  // read_bytes checks params_size against the bytes remaining before the copy.
  if (!(s = head_field(r.read_bytes(params_size, &params), "Coder_Params"))) return s;
  h->coder_params.assign(params.data, params.data + params.size);
  h->rd_table.clear();
  return check_header_ranges(*h, StatusCode::kCorrupt);
}

// The TOC fields (spec/01 §5): every count is bounded by the bytes it needs,
// then by the limits, before the entry vector is allocated.
Status parse_toc_fields(ByteReader& r, const DecodeLimits& limits, std::vector<ChunkInfo>* toc) {
  Status s;
  ChunkInfo base;
  base.type = ChunkType::kBaseMesh;
  if (!(s = head_field(r.read_varint64(&base.size), "Base_Size"))) return s;
  uint32_t plane_field = 0;
  if (!(s = head_field(r.read_varint32(&plane_field), "Plane_Field"))) return s;
  const uint32_t planes = plane_field >> 1;
  const bool partial = (plane_field & 1) != 0;
  if (partial && planes == 0) return NMC_FAILURE(kCorrupt, "toc: Partial is set but there is no bit-plane");
  if (planes > r.remaining())  // each Plane_Size takes at least one byte
    return NMC_FAILURE(kCorrupt, "toc: %u bit-plane sizes need at least %u bytes, %zu remain", planes, planes,
                       r.remaining());
  if (uint64_t(planes) + 1 > limits.max_chunk_count)
    return NMC_FAILURE(kLimitExceeded, "toc: %llu chunks, limit %u", static_cast<unsigned long long>(planes + 1ull),
                       limits.max_chunk_count);
  toc->clear();
  toc->reserve(size_t(planes) + 2);
  toc->push_back(base);
  for (uint32_t k = 0; k < planes; ++k) {
    ChunkInfo c;
    c.type = ChunkType::kBitPlane;
    c.ordinal = k;
    if (!(s = head_field(r.read_varint64(&c.size), "Plane_Size"))) return s;
    if (partial && k + 1 == planes) c.flags = kChunkFlagPartial;
    toc->push_back(c);
  }
  uint32_t extras = 0;
  if (!(s = head_field(r.read_varint32(&extras), "Extra_Count"))) return s;
  if (uint64_t(extras) * 2 > r.remaining())  // type byte + size varint
    return NMC_FAILURE(kCorrupt, "toc: %u extra chunks need at least %llu bytes, %zu remain", extras,
                       static_cast<unsigned long long>(uint64_t(extras) * 2), r.remaining());
  if (uint64_t(planes) + 1 + extras > limits.max_chunk_count)
    return NMC_FAILURE(kLimitExceeded, "toc: %llu chunks, limit %u",
                       static_cast<unsigned long long>(uint64_t(planes) + 1 + extras), limits.max_chunk_count);
  uint32_t counts[256] = {};
  for (uint32_t x = 0; x < extras; ++x) {
    ChunkInfo c;
    uint8_t type = 0;
    if (!(s = head_field(r.read_u8(&type), "Extra_Type")) || !(s = head_field(r.read_varint64(&c.size), "Extra_Size")))
      return s;
    const size_t index = toc->size();
    if (type == uint8_t(ChunkType::kReserved)) return NMC_FAILURE(kCorrupt, "toc: chunk %zu has reserved type 0", index);
    if (type == uint8_t(ChunkType::kBaseMesh) || type == uint8_t(ChunkType::kBitPlane))
      return NMC_FAILURE(kCorrupt, "toc: extra chunk %zu has type %u (base mesh and bit-planes are implicit)", index,
                         unsigned(type));
    if (type == uint8_t(ChunkType::kRdTable) && counts[type] > 0)
      return NMC_FAILURE(kCorrupt, "toc: second rate-distortion table chunk at %zu", index);
    c.type = static_cast<ChunkType>(type);
    c.ordinal = counts[type]++;
    toc->push_back(c);
  }
  for (size_t i = 0; i < toc->size(); ++i)
    if ((*toc)[i].size > limits.max_chunk_bytes)
      return NMC_FAILURE(kLimitExceeded, "toc: %s is %llu bytes, limit %llu", describe_chunk(*toc, i).c_str(),
                         static_cast<unsigned long long>((*toc)[i].size),
                         static_cast<unsigned long long>(limits.max_chunk_bytes));
  return Status::ok();
}

// Offsets, and the whole file against the limit: chunk i's payload starts
// after its checksum. *total is the chunk area's size.
Status assign_offsets(std::vector<ChunkInfo>* toc, uint64_t chunk_area_offset, uint64_t max_file_bytes,
                      uint64_t* total) {
  uint64_t at = chunk_area_offset;
  for (size_t i = 0; i < toc->size(); ++i) {
    ChunkInfo& c = (*toc)[i];
    if (at > max_file_bytes || max_file_bytes - at < kChunkChecksumSize ||
        c.size > max_file_bytes - at - kChunkChecksumSize)
      return NMC_FAILURE(kLimitExceeded, "toc: file would exceed %llu bytes at %s",
                         static_cast<unsigned long long>(max_file_bytes), describe_chunk(*toc, i).c_str());
    c.offset = at + kChunkChecksumSize;
    at = c.offset + c.size;
  }
  *total = at - chunk_area_offset;
  return Status::ok();
}

// Index of the last base mesh or bit-plane chunk (they come first).
size_t last_coded_chunk(const std::vector<ChunkInfo>& toc) {
  size_t k = 0;
  while (k + 1 < toc.size() && toc[k + 1].type == ChunkType::kBitPlane) ++k;
  return k;
}

// The rate–distortion chunk (spec/01 §5.4): Rd_Count, then per point the step
// to the chunk it ends with and the PSNR change, both from the previous point.
void write_rd_table(const std::vector<RdPoint>& points, const std::vector<uint32_t>& chunk_of, ByteWriter* w) {
  w->write_varint(points.size());
  int64_t prev_chunk = -1;
  int64_t prev_psnr = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    w->write_varint(static_cast<uint64_t>(int64_t(chunk_of[i]) - prev_chunk));
    w->write_varint(zigzag(int64_t(points[i].psnr_centi_db) - prev_psnr));
    prev_chunk = chunk_of[i];
    prev_psnr = points[i].psnr_centi_db;
  }
}

// Payload bytes of chunks 0..k (checksums not counted), k ≤ last_coded_chunk.
uint64_t payload_bytes_through(const std::vector<ChunkInfo>& toc, size_t k) {
  uint64_t n = 0;
  for (size_t i = 0; i <= k; ++i) n += toc[i].size;  // bounded by the file limit: no overflow
  return n;
}

Status parse_rd_table(ByteSpan payload, const std::vector<ChunkInfo>& toc, std::vector<RdPoint>* out) {
  ByteReader r(payload);
  auto field = [](const Status& s, const char* name) {
    return s.is_ok() ? s : NMC_FAILURE(kCorrupt, "rate-distortion table: %s: %s", name, s.message().c_str());
  };
  Status s;
  uint32_t count = 0;
  if (!(s = field(r.read_varint32(&count), "Rd_Count"))) return s;
  const size_t last = last_coded_chunk(toc);
  // Points end with distinct base mesh or bit-plane chunks.
  if (count == 0 || count > last + 1)
    return NMC_FAILURE(kCorrupt, "rate-distortion table: Rd_Count %u outside 1..%zu", count, last + 1);
  out->clear();
  out->reserve(count);
  int64_t chunk = -1;
  int64_t psnr = 0;
  for (uint32_t i = 0; i < count; ++i) {
    uint32_t step = 0;
    uint64_t delta = 0;
    if (!(s = field(r.read_varint32(&step), "Rd_Chunk_Step")) || !(s = field(r.read_varint64(&delta), "Rd_Psnr_Delta")))
      return s;
    if (step == 0 || int64_t(step) > int64_t(last) - chunk)
      return NMC_FAILURE(kCorrupt, "rate-distortion table: point %u: Rd_Chunk_Step %u does not reach a chunk in 0..%zu",
                         i, step, last);
    chunk += step;
    const int64_t d = unzigzag(delta);
    // psnr is in [0, 2^32): the sum must stay there (and cannot overflow).
    if (d < -psnr || d > int64_t(UINT32_MAX) - psnr)
      return NMC_FAILURE(kCorrupt, "rate-distortion table: point %u: PSNR outside 0..2^32-1", i);
    psnr += d;
    RdPoint p;
    p.chunk = static_cast<uint32_t>(chunk);
    p.chunk_bytes = payload_bytes_through(toc, static_cast<size_t>(chunk));
    p.psnr_centi_db = static_cast<uint32_t>(psnr);
    out->push_back(p);
  }
  return r.expect_end("rate-distortion table");
}

}  // namespace

double round_down_f32(double v) {
  if (std::isnan(v)) return v;
  if (v > kMaxF32) return kMaxF32;
  if (v < -kMaxF32) return -std::numeric_limits<double>::infinity();
  float f = static_cast<float>(v);  // round to nearest
  if (static_cast<double>(f) > v) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

double round_up_f32(double v) {
  if (std::isnan(v)) return v;
  if (v > kMaxF32) return std::numeric_limits<double>::infinity();
  if (v < -kMaxF32) return -kMaxF32;
  float f = static_cast<float>(v);
  if (static_cast<double>(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

const char* chunk_type_name(ChunkType type) {
  switch (type) {
    case ChunkType::kReserved: return "reserved";
    case ChunkType::kBaseMesh: return "base mesh";
    case ChunkType::kBitPlane: return "bit-plane";
    case ChunkType::kMetadata: return "metadata";
    case ChunkType::kRdTable: return "rd table";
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
    case ChunkType::kRdTable: return s + " (rd table)";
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
  std::vector<uint8_t> head;      // preamble .. head checksum
  std::vector<ChunkInfo> toc;     // with checksums and offsets
  std::vector<uint8_t> rd_chunk;  // payload of the kRdTable chunk (empty: none)
};

// Chunk order (spec/01 §5): the base mesh, the bit-planes, then other types;
// Partial only on the last bit-plane.
Status check_chunk_order(const std::vector<ChunkPayload>& chunks) {
  if (chunks.empty() || chunks[0].type != ChunkType::kBaseMesh)
    return NMC_FAILURE(kInvalidArgument, "toc: chunk 0 must be the base mesh");
  size_t planes = 0;
  while (1 + planes < chunks.size() && chunks[1 + planes].type == ChunkType::kBitPlane) ++planes;
  for (size_t i = 0; i < chunks.size(); ++i) {
    const ChunkPayload& c = chunks[i];
    const bool last_plane = planes > 0 && i == planes;
    if (i > planes && (c.type == ChunkType::kReserved || c.type == ChunkType::kBaseMesh ||
                       c.type == ChunkType::kBitPlane || c.type == ChunkType::kRdTable))
      return NMC_FAILURE(kInvalidArgument, "toc: chunk %zu has type %u after the bit-planes", i, unsigned(c.type));
    if (c.flags != 0 && !(last_plane && c.flags == kChunkFlagPartial))
      return NMC_FAILURE(kInvalidArgument, "toc: chunk %zu has flags 0x%02x (only the last bit-plane may be partial)",
                         i, unsigned(c.flags));
  }
  return Status::ok();
}

Status serialize_head(const FileHeader& header, const std::vector<ChunkPayload>& chunks, Serialized* out) {
  NMC_RETURN_IF_ERROR(check_header_ranges(header, StatusCode::kInvalidArgument));
  NMC_RETURN_IF_ERROR(check_chunk_order(chunks));
  out->toc.clear();
  uint32_t counts[256] = {};
  for (const ChunkPayload& p : chunks) {
    ChunkInfo c;
    c.type = p.type;
    c.flags = p.flags;
    c.size = p.bytes.size();
    c.checksum = checksum32(p.bytes.data(), p.bytes.size());
    c.ordinal = counts[uint8_t(p.type)]++;
    out->toc.push_back(c);
  }
  // Every rd point must end with a base mesh or bit-plane chunk: its
  // chunk_bytes is a sum of their payload sizes (the first chunk reaching it).
  out->rd_chunk.clear();
  if (!header.rd_table.empty()) {
    const size_t last = last_coded_chunk(out->toc);
    std::vector<uint32_t> chunk_of;
    size_t k = 0;
    uint64_t sum = out->toc[0].size;
    for (size_t i = 0; i < header.rd_table.size(); ++i) {
      const uint64_t want = header.rd_table[i].chunk_bytes;
      if (i > 0 && want <= header.rd_table[i - 1].chunk_bytes)
        return NMC_FAILURE(kInvalidArgument, "rd table point %zu is not above the previous one", i);
      while (k < last && sum < want) sum += out->toc[++k].size;
      if (sum != want || (i > 0 && k == chunk_of.back()))
        return NMC_FAILURE(kInvalidArgument, "rd table point %zu: chunk byte %llu is not the end of a coded chunk", i,
                           static_cast<unsigned long long>(want));
      chunk_of.push_back(static_cast<uint32_t>(k));  // strictly increasing, as chunk_bytes is
    }
    ByteWriter rd;
    write_rd_table(header.rd_table, chunk_of, &rd);
    out->rd_chunk = rd.take();
    ChunkInfo c;
    c.type = ChunkType::kRdTable;
    c.size = out->rd_chunk.size();
    c.checksum = checksum32(out->rd_chunk.data(), out->rd_chunk.size());
    out->toc.push_back(c);
  }
  ByteWriter body;
  write_head_body(header, out->toc, &body);
  if (body.size() > UINT32_MAX) return NMC_FAILURE(kInvalidArgument, "head too large");
  ByteWriter w;
  w.write_bytes(kMagic.data(), kMagic.size());
  w.write_u8(kFormatMajor);
  w.write_u8(kFormatMinor);
  w.write_u8(0);  // flags: all reserved
  w.write_varint(body.size());
  w.write_bytes(body.bytes());
  w.write_u32(checksum32(w.bytes().data(), w.size()));
  out->head = w.take();
  uint64_t total = 0;
  return assign_offsets(&out->toc, out->head.size(), UINT64_MAX, &total);
}

void append_chunk(const ChunkInfo& c, const std::vector<uint8_t>& bytes, std::vector<uint8_t>* file) {
  for (int i = 0; i < 4; ++i) file->push_back(static_cast<uint8_t>(c.checksum >> (8 * i)));
  file->insert(file->end(), bytes.begin(), bytes.end());
}

}  // namespace

StatusOr<std::vector<uint8_t>> write_container(const FileHeader& header, const std::vector<ChunkPayload>& chunks) {
  Serialized s;
  NMC_RETURN_IF_ERROR(serialize_head(header, chunks, &s));
  std::vector<uint8_t> file = std::move(s.head);
  for (size_t i = 0; i < chunks.size(); ++i) append_chunk(s.toc[i], chunks[i].bytes, &file);
  if (!s.rd_chunk.empty()) append_chunk(s.toc.back(), s.rd_chunk, &file);
  return file;
}

uint64_t container_size(const FileHeader& header, const std::vector<ChunkPayload>& chunks) {
  Serialized s;
  if (!serialize_head(header, chunks, &s)) return 0;
  return s.toc.back().offset + s.toc.back().size;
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
    case Stage::kHeadSize:
    case Stage::kHeadBody:
      return fail(NMC_FAILURE(kTruncated, "input ends in the file head (header and table of contents, %llu bytes)",
                              static_cast<unsigned long long>(fed_)));
    case Stage::kChunkChecksum:
      return fail(NMC_FAILURE(kTruncated, "input ends in the checksum of %s (%zu of %zu chunks complete)",
                              describe_chunk(toc_, chunk_).c_str(), complete_, toc_.size()));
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
        stage_ = Stage::kHeadSize;
        break;
      }
      case Stage::kHeadSize: {
        uint64_t v = 0;
        size_t len = 0;
        switch (parse_varint(avail_data(), available(), 5, &v, &len)) {
          case VarintParse::kNeedMore: return need;
          case VarintParse::kInvalid: return NMC_FAILURE(kCorrupt, "head size: invalid varint");
          case VarintParse::kOk: break;
        }
        if (v < kMinHeadBody)
          return NMC_FAILURE(kCorrupt, "head is %llu bytes, at least %u needed", static_cast<unsigned long long>(v),
                             kMinHeadBody);
        if (v > limits_.max_header_bytes)
          return NMC_FAILURE(kLimitExceeded, "head is %llu bytes, limit %u", static_cast<unsigned long long>(v),
                             limits_.max_header_bytes);
        prefix_.insert(prefix_.end(), avail_data(), avail_data() + len);
        consume(len);
        block_size_ = v;
        stage_ = Stage::kHeadBody;
        break;
      }
      case Stage::kHeadBody: {
        // block_size_ ≤ max_header_bytes: far below SIZE_MAX.
        const size_t body = static_cast<size_t>(block_size_);
        if (available() < 4 || available() - 4 < body) return need;
        const size_t start = prefix_.size();
        prefix_.insert(prefix_.end(), avail_data(), avail_data() + body);
        const uint32_t stored = load_u32(avail_data() + body);
        const uint32_t computed = checksum32(prefix_.data(), prefix_.size());
        if (stored != computed)
          return NMC_FAILURE(kCorrupt, "head: checksum mismatch (stored %08x, computed %08x)", stored, computed);
        ByteReader r(prefix_.data() + start, body);
        NMC_RETURN_IF_ERROR(parse_header_fields(r, &header_));
        NMC_RETURN_IF_ERROR(check_header_limits(header_, limits_));
        NMC_RETURN_IF_ERROR(parse_toc_fields(r, limits_, &toc_));
        NMC_RETURN_IF_ERROR(r.expect_end("head"));
        consume(body + 4);
        prefix_.clear();
        prefix_.shrink_to_fit();
        chunk_area_offset_ = consumed_;
        uint64_t total = 0;
        NMC_RETURN_IF_ERROR(assign_offsets(&toc_, chunk_area_offset_, limits_.max_file_bytes, &total));
        stage_ = Stage::kTocEvent;
        *event = ContainerEvent::kHeader;
        return Status::ok();
      }
      case Stage::kTocEvent:
        stage_ = Stage::kChunkBegin;
        next_chunk_ = 0;
        *event = ContainerEvent::kToc;
        return Status::ok();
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
        stage_ = Stage::kChunkChecksum;
        *event = ContainerEvent::kChunkBegin;
        return Status::ok();
      }
      case Stage::kChunkChecksum: {
        if (available() < kChunkChecksumSize) return need;
        toc_[chunk_].checksum = load_u32(avail_data());
        consume(kChunkChecksumSize);
        stage_ = Stage::kChunkBody;
        break;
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
        if (c.type == ChunkType::kRdTable)
          NMC_RETURN_IF_ERROR(parse_rd_table({chunk_buf_.data(), chunk_buf_.size()}, toc_, &header_.rd_table));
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
        out->toc = reader.toc();  // checksums are copied as each chunk completes
        out->have_toc = true;
        out->chunk_area_offset = reader.chunk_area_offset();
        break;
      case ContainerEvent::kChunkEnd: {
        // The reader verified the chunk; hand out a view of the caller's bytes.
        const ChunkInfo& c = reader.toc()[reader.chunk_index()];
        out->chunks.push_back({data + c.offset, static_cast<size_t>(c.size)});
        out->toc[reader.chunk_index()].checksum = c.checksum;
        if (c.type == ChunkType::kRdTable) out->header.rd_table = reader.header().rd_table;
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
