// The streaming .nmc decoder: a state machine driven by the container
// reader's events (format/container.h). Base mesh chunk → hierarchy →
// coefficient decoder; bit-plane chunk bytes go to the coefficient decoder as
// they arrive, so a mesh can be shown mid-plane.
#include <algorithm>

#include "nmc/codec/base_mesh.h"
#include "nmc/codec/decoder.h"
#include "nmc/codec/transform.h"

namespace nmc {

const char* decode_event_name(DecodeEvent e) {
  switch (e) {
    case DecodeEvent::kHeader: return "header";
    case DecodeEvent::kBaseMesh: return "base mesh";
    case DecodeEvent::kPlaneComplete: return "bit-plane complete";
    case DecodeEvent::kEnd: return "end";
  }
  return "unknown";
}

namespace {
// V_L = V0 + E0·(4^L − 1)/3 (closed surfaces; spec/03), saturating.
uint64_t vertices_at_level(uint64_t v0, uint64_t e0, int level) {
  uint64_t v = v0, e = e0;
  for (int j = 0; j < level; ++j) {
    v += e;
    if (e > (uint64_t{1} << 60)) return UINT64_MAX;
    e *= 4;
  }
  return v;
}
}  // namespace

struct StreamDecoder::Impl {
  DecoderOptions options;
  ContainerReader reader;
  Status error;          // sticky fatal error
  Status salvage_error;  // corrupt chunk seen in salvage mode
  bool stopped = false;  // salvage: decoding stopped at a corrupt chunk
  bool have_header = false;
  CoderParams params;
  bool have_base = false;
  TriMesh base;  // faces; its points are refiner's
  std::optional<BaseRefiner> refiner;  // base positions as refinement bits arrive (spec/02 §8)
  int plane_index = -1;                // bit-plane chunk being read
  std::vector<Vec3> verified_base;     // salvage: base points at the last verified plane
  uint32_t base_edges = 0;
  std::optional<CoefficientDecoder> coefficients;
  bool in_plane = false;        // current chunk is a bit-plane being fed
  bool partial_plane = false;   // ... and the TOC marks it as cut by the encoder
  // A coefficient error in a chunk's unverified bytes is held until the
  // chunk's checksum is checked: a flipped bit must be reported as the
  // checksum mismatch naming the chunk, not as whatever the decoder made of it.
  Status plane_error;
  std::vector<std::vector<Vec3>> verified;  // salvage: details at the last verified plane
  int verified_planes = 0;
  std::deque<DecodeEvent> events;
  bool end = false;
  // Cached connectivity, built on demand up to the level asked for.
  mutable std::optional<Hierarchy> hierarchy;

  explicit Impl(const DecoderOptions& o) : options(o), reader(o.limits) {}

  Status on_header() {
    const FileHeader& h = reader.header();
    if (h.levels > options.limits.max_levels || h.levels > kMaxLevels)
      return NMC_FAILURE(kLimitExceeded, "header: %u levels exceed the limit of %u", unsigned(h.levels),
                         unsigned(std::min<int>(options.limits.max_levels, kMaxLevels)));
    if (h.predictor_id != 0) return NMC_FAILURE(kUnsupportedFeature, "header: unknown predictor id %u", unsigned(h.predictor_id));
    if (h.normal_id != 0) return NMC_FAILURE(kUnsupportedFeature, "header: unknown normal id %u", unsigned(h.normal_id));
    NMC_ASSIGN_OR_RETURN(params, read_coder_params(h.coder_params.data(), h.coder_params.size()));
    have_header = true;
    events.push_back(DecodeEvent::kHeader);
    return Status::ok();
  }

  Status on_toc() {
    const std::vector<ChunkInfo>& toc = reader.toc();
    size_t planes = 0;
    for (const ChunkInfo& c : toc) planes += c.type == ChunkType::kBitPlane;
    if (planes != params.plane_count)
      return NMC_FAILURE(kCorrupt, "toc: %zu bit-plane chunks but the coder parameters announce %u", planes,
                         unsigned(params.plane_count));
    return Status::ok();
  }

  Status on_base(ByteSpan bytes) {
    const FileHeader& h = reader.header();
    NMC_ASSIGN_OR_RETURN(DecodedBase decoded,
                         decode_base_chunk(bytes.data, bytes.size, position_grid(h), options.limits));
    base.faces = decoded.mesh.faces;
    base.points = decoded.mesh.points;
    verified_base = base.points;
    refiner.emplace(position_grid(h), std::move(decoded), params.plane_count);
    base_edges = static_cast<uint32_t>(base.faces.size() * 3 / 2);
    const uint64_t vl = vertices_at_level(base.points.size(), base_edges, h.levels);
    if (vl > options.limits.max_output_vertices)
      return NMC_FAILURE(kLimitExceeded, "%u levels over a %zu-vertex base give %llu vertices, above the limit of %llu",
                         unsigned(h.levels), base.points.size(), static_cast<unsigned long long>(vl),
                         static_cast<unsigned long long>(options.limits.max_output_vertices));
    CoefficientDecoderLimits cl;
    cl.max_levels = std::min<int>(options.limits.max_levels, kMaxLevels);
    cl.max_coefficients = options.limits.max_output_vertices * 3;
    NMC_ASSIGN_OR_RETURN(CoefficientDecoder dec, CoefficientDecoder::create(base_edges, h.levels, params, cl));
    coefficients.emplace(std::move(dec));
    have_base = true;
    events.push_back(DecodeEvent::kBaseMesh);
    return Status::ok();
  }

  Status on_event(ContainerEvent ev) {
    switch (ev) {
      case ContainerEvent::kHeader: return on_header();
      case ContainerEvent::kToc: return on_toc();
      case ContainerEvent::kChunkBegin: {
        const ChunkInfo& c = reader.toc()[reader.chunk_index()];
        in_plane = false;
        if (c.type == ChunkType::kBitPlane) {
          if (!have_base)
            return NMC_FAILURE(kCorrupt, "%s comes before the base mesh",
                               describe_chunk(reader.toc(), reader.chunk_index()).c_str());
          in_plane = true;
          ++plane_index;
          partial_plane = (c.flags & kChunkFlagPartial) != 0;
        } else if (c.type == ChunkType::kBaseMesh && have_base) {
          return NMC_FAILURE(kCorrupt, "%s: a second base mesh", describe_chunk(reader.toc(), reader.chunk_index()).c_str());
        }
        return Status::ok();
      }
      case ContainerEvent::kChunkData:
        if (in_plane && plane_error.is_ok()) {
          // The chunk's base refinement bytes first (spec/02 §8), then coefficients.
          const ByteSpan b = reader.new_bytes();
          size_t taken = 0;
          plane_error = refiner->feed(plane_index, b.data, b.size, &taken);
          if (plane_error.is_ok() && taken < b.size) plane_error = coefficients->feed(b.data + taken, b.size - taken);
        }
        return Status::ok();
      case ContainerEvent::kChunkEnd: {
        const ChunkInfo& c = reader.toc()[reader.chunk_index()];
        if (c.type == ChunkType::kBaseMesh) return on_base(reader.chunk_bytes());
        if (in_plane) {
          in_plane = false;
          if (!plane_error.is_ok()) return plane_error;  // the chunk is verified: the error is real
          if (!partial_plane) {
            if (refiner->fed(plane_index) < refiner->plane_bytes(plane_index))
              return NMC_FAILURE(kCorrupt, "%s: %llu bytes, its base refinement needs %llu",
                                 describe_chunk(reader.toc(), reader.chunk_index()).c_str(),
                                 static_cast<unsigned long long>(c.size),
                                 static_cast<unsigned long long>(refiner->plane_bytes(plane_index)));
            NMC_RETURN_IF_ERROR(coefficients->end_plane());
            if (options.salvage) {
              verified_base = refiner->points();
              coefficients->reconstruct(verified);
              verified_planes = coefficients->planes_done();
            }
            events.push_back(DecodeEvent::kPlaneComplete);
          }
        }
        return Status::ok();
      }
      case ContainerEvent::kEnd:
        if (!have_base) return NMC_FAILURE(kCorrupt, "the stream has no base mesh chunk");
        if (!end) events.push_back(DecodeEvent::kEnd);
        end = true;
        return Status::ok();
      case ContainerEvent::kNone: return Status::ok();
    }
    return Status::ok();
  }

  Status pump() {
    while (!end) {
      ContainerEvent ev;
      Status s = reader.next(&ev);
      if (s.code() == StatusCode::kNeedMoreInput) return Status::ok();
      if (!s.is_ok()) return s;
      NMC_RETURN_IF_ERROR(on_event(ev));
    }
    return Status::ok();
  }

  Status handle(Status s) {
    if (s.is_ok()) return s;
    if (options.salvage && s.code() == StatusCode::kCorrupt && have_base) {
      salvage_error = s;
      stopped = true;
      return Status::ok();
    }
    error = s;
    return s;
  }

  int auto_level() const {
    if (!have_base) return 0;
    const int L = reader.header().levels;
    // Automatic: the levels that carry coefficients, plus one level of pure
    // Butterfly subdivision. That extra level costs 4x the faces but is where
    // the interpolating predictor pays: on a bumpy sphere it measured up to
    // +5 dB at equal bytes over stopping at the last level with data.
    // Salvage: only verified planes count (the corrupt chunk's bytes may have been fed).
    const int with_data = stopped ? levels_with_data(verified) : coefficients ? coefficients->levels_with_data() : 0;
    int level = options.force_level >= 0 ? std::min(options.force_level, L) : std::min(L, with_data + 1);
    if (options.max_output_faces > 0) {
      while (level > 0 && (uint64_t{base.faces.size()} << (2 * level)) > options.max_output_faces) --level;
    }
    return level;
  }

  // Levels 0..level of the connectivity, kept and extended as the output
  // level grows (a streaming decoder asks for the mesh many times).
  const Hierarchy& hierarchy_to(int level) const {
    // The base was validated by decode_base_mesh and the level by the limits.
    if (!hierarchy) {
      StatusOr<Hierarchy> h = build_hierarchy(base.faces, static_cast<uint32_t>(base.points.size()), level);
      hierarchy.emplace(std::move(h).value());
    } else if (hierarchy->depth() < level) {
      (void)extend_hierarchy(*hierarchy, level);
    }
    return *hierarchy;
  }

  TriMesh mesh_at(int level) const {
    TriMesh out;
    if (!have_base) return out;
    level = std::max(0, std::min<int>(level, reader.header().levels));
    // Synthesis of level `level` reads levels 0..level−1; the output level
    // itself needs only its faces.
    const Hierarchy& h = hierarchy_to(std::max(0, level - 1));
    if (stopped) {
      synthesize_into(verified_base, verified, h, level, out.points);
    } else {
      // Dequantize straight into the output array and synthesize in place:
      // no separate detail pyramid.
      const uint32_t v0 = static_cast<uint32_t>(base.points.size());
      coefficients->reconstruct_into_points(v0, level, out.points);
      const std::vector<Vec3>& base_points = refiner->points();
      std::copy(base_points.begin(), base_points.end(), out.points.begin());
      synthesize_in_place(h, level, out.points);
    }
    if (level == 0) {
      out.faces = base.faces;
    } else {
      quadrisect_faces(h.levels[level - 1], out.faces);
    }
    return out;
  }
};

StreamDecoder::StreamDecoder(const DecoderOptions& options) : impl_(std::make_unique<Impl>(options)) {}
StreamDecoder::StreamDecoder(StreamDecoder&&) noexcept = default;
StreamDecoder& StreamDecoder::operator=(StreamDecoder&&) noexcept = default;
StreamDecoder::~StreamDecoder() = default;

Status StreamDecoder::feed(const uint8_t* data, size_t size) {
  Impl& d = *impl_;
  if (!d.error.is_ok()) return d.error;
  if (d.stopped) return Status::ok();
  Status s = d.reader.feed(data, size);
  if (!s.is_ok()) return d.handle(s);
  return d.handle(d.pump());
}

Status StreamDecoder::finish() {
  Impl& d = *impl_;
  if (!d.error.is_ok()) return d.error;
  if (d.stopped) return d.salvage_error;
  d.reader.close();
  Status s = d.handle(d.pump());
  if (!s.is_ok()) return s;
  if (d.stopped) return d.salvage_error;
  Status fin = d.reader.finish();
  if (fin.code() == StatusCode::kTruncated && !d.have_base) return fin;  // nothing to show
  if (fin.code() != StatusCode::kOk && fin.code() != StatusCode::kTruncated) return d.handle(fin);
  return fin;
}

bool StreamDecoder::next_event(DecodeEvent* event) {
  if (impl_->events.empty()) return false;
  *event = impl_->events.front();
  impl_->events.pop_front();
  return true;
}

bool StreamDecoder::has_header() const { return impl_->have_header; }
const FileHeader& StreamDecoder::header() const { return impl_->reader.header(); }
bool StreamDecoder::has_mesh() const { return impl_->have_base; }
int StreamDecoder::planes_done() const {
  if (impl_->stopped) return impl_->verified_planes;
  return impl_->coefficients ? impl_->coefficients->planes_done() : 0;
}
int StreamDecoder::plane_count() const { return impl_->have_header ? impl_->params.plane_count : 0; }
int StreamDecoder::output_level() const { return impl_->auto_level(); }
uint64_t StreamDecoder::bytes_consumed() const { return impl_->reader.bytes_fed(); }
TriMesh StreamDecoder::current_mesh() const { return impl_->mesh_at(impl_->auto_level()); }
TriMesh StreamDecoder::mesh_at_level(int level) const { return impl_->mesh_at(level); }

StatusOr<DecodeResult> decode_buffer(const uint8_t* data, size_t size, const DecoderOptions& options) {
  StreamDecoder dec(options);
  NMC_RETURN_IF_ERROR(dec.feed(data, size));
  Status end = dec.finish();
  if (!dec.has_mesh()) {
    if (end.is_ok()) return NMC_FAILURE(kCorrupt, "the stream has no base mesh");
    return end;
  }
  if (!end.is_ok() && end.code() != StatusCode::kTruncated && !options.salvage) return end;
  DecodeResult r;
  r.stream_status = end;
  r.header = dec.header();
  r.level = dec.output_level();
  r.planes_done = dec.planes_done();
  r.plane_count = dec.plane_count();
  r.mesh = dec.current_mesh();
  return r;
}

}  // namespace nmc

namespace nmc {

int levels_with_data(const std::vector<std::vector<Vec3>>& details) {
  for (int j = static_cast<int>(details.size()) - 1; j >= 0; --j)
    for (const Vec3& d : details[j])
      if (d.x != 0 || d.y != 0 || d.z != 0) return j + 1;
  return 0;
}

}  // namespace nmc
