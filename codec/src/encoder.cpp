// The .nmc encoder: base mesh chunk, then the coefficient bit-planes of the
// unlifted Butterfly transform (Guskov et al., "Normal Meshes", SIGGRAPH 2000;
// Khodakovsky & Guskov, "Compression of Normal Meshes", 2003).
#include <algorithm>
#include <cmath>

#include "nmc/codec/decoder.h"
#include "nmc/codec/encoder.h"
#include "prefix_nudge.h"

namespace nmc {

namespace {

Status validate_input(const EncodeInput& in, const Hierarchy& h, const PositionGrid& grid) {
  const uint32_t v0 = static_cast<uint32_t>(in.base.points.size());
  if (in.finest_points.size() != h.finest().vertex_count)
    return NMC_FAILURE(kInvalidArgument, "%zu finest points but %d levels over this base need %u",
                       in.finest_points.size(), in.levels, h.finest().vertex_count);
  for (size_t i = 0; i < in.finest_points.size(); ++i) {
    const Vec3& p = in.finest_points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return NMC_FAILURE(kInvalidArgument, "vertex %zu has a non-finite coordinate", i);
  }
  for (uint32_t v = 0; v < v0; ++v) {
    if (in.finest_points[v] != in.base.points[v])
      return NMC_FAILURE(kInvalidArgument, "finest point %u differs from base vertex %u", v, v);
    if (dequantize_position(grid, quantize_position(grid, in.base.points[v])) != in.base.points[v])
      return NMC_FAILURE(kInvalidArgument, "base vertex %u is not on the position grid", v);
  }
  return Status::ok();
}

// Closed loop: every component is taken in the frame the decoder will have
// at full rate, from the coarse points it will have reconstructed, not from
// the exact coarse levels. (Open-loop tangential parts, applied in the
// decoder's slightly rotated frame, left full-rate errors above the finest
// step; found by roundtrip_fuzzer.) `nudges` (prefix_nudge.h) move chosen
// values across a refinement boundary; the finer levels follow the moved
// vertices.
Status closed_loop(const EncodeInput& in, const Hierarchy& h, const CoderParams& params,
                   const std::vector<PrefixNudge>& nudges, QuantizedPyramid& q) {
  q.assign(in.levels, {});
  std::vector<Vec3> points = in.base.points;
  std::vector<Vec3> dequantized;
  const double max_move = PrefixNudgeOptions().max_move;
  for (int j = 0; j < in.levels; ++j) {
    const Level& level = h.levels[j];
    const uint32_t V = level.vertex_count, E = level.edge_count();
    q[j].resize(E);
    dequantized.assign(E, Vec3());
    for (uint32_t e = 0; e < E; ++e) {
      const Vec3 s = butterfly_predict(level, points, e);
      const Frame f = edge_frame(level, points, e);
      const Vec3 d = in.finest_points[V + e] - s;
      std::array<int32_t, 3>& qe = q[j][e];
      qe = {0, 0, 0};
      bool ok = quantize_value(params, j, 0, dot(d, f.n), qe[0]);
      if (params.code_tangential()) {
        ok = ok && quantize_value(params, j, 1, dot(d, f.t1), qe[1]);
        ok = ok && quantize_value(params, j, 2, dot(d, f.t2), qe[2]);
      }
      if (!ok) return NMC_FAILURE(kInvalidArgument, "level %d edge %u: coefficient out of the quantizer's range", j, e);
    }
    // In the order found, higher planes first (each keeps the bits above its plane).
    for (const PrefixNudge& nd : nudges)
      if (int(nd.level) == j) apply_prefix_nudge(nd, max_move, q[j][nd.edge][nd.comp]);
    for (uint32_t e = 0; e < E; ++e) {
      const std::array<int32_t, 3>& qe = q[j][e];
      dequantized[e] = Vec3(dequantize_value(params, j, 0, qe[0], 0), dequantize_value(params, j, 1, qe[1], 0),
                            dequantize_value(params, j, 2, qe[2], 0));
    }
    synthesize_level(h, j, dequantized, points);
  }
  return Status::ok();
}

}  // namespace

StatusOr<EncodedStream> encode_stream(const EncodeInput& in, const EncodeOptions& options) {
  if (in.levels < 0 || in.levels > kMaxLevels)
    return NMC_FAILURE(kInvalidArgument, "levels must be in [0, %d]", kMaxLevels);
  if (in.position_bits < 1 || in.position_bits > 31)
    return NMC_FAILURE(kInvalidArgument, "position bits must be in [1, 31]");
  NMC_ASSIGN_OR_RETURN(Hierarchy h, build_hierarchy(in.base.faces, static_cast<uint32_t>(in.base.points.size()), in.levels));
  const PositionGrid grid = make_position_grid(in.input_box, in.position_bits);
  NMC_RETURN_IF_ERROR(validate_input(in, h, grid));
  const uint32_t e0 = h.base().edge_count();

  // Open-loop details choose the quantizer.
  const NormalMesh open = analyze(in.base, in.finest_points, h);
  NMC_ASSIGN_OR_RETURN(CoderParams params, choose_coder_params(e0, in.levels, open.details, options.coder));

  QuantizedPyramid q;
  std::vector<PrefixNudge> nudges;
  NMC_RETURN_IF_ERROR(closed_loop(in, h, params, nudges, q));
  if (options.guard_plane_ends) {
    // Bounded: every round moves on by at least one plane.
    for (int from = 1, k; (k = find_prefix_nudges(in, h, params, options.coder.min_plane, q, from,
                                                    PrefixNudgeOptions(), nudges)) >= 0;
         from = k + 1)
      NMC_RETURN_IF_ERROR(closed_loop(in, h, params, nudges, q));
  }

  EncodedStream out;
  NMC_ASSIGN_OR_RETURN(out.coefficients, encode_quantized(e0, in.levels, q, params, options.coder.min_plane));
  out.quantized = std::move(q);
  FileHeader& hd = out.header;
  hd.input_vertex_count = in.input_vertices;
  hd.input_face_count = in.input_faces;
  set_header_grid(&hd, in.input_box, in.position_bits);
  hd.levels = static_cast<uint8_t>(in.levels);
  hd.predictor_id = 0;
  hd.normal_id = 0;
  hd.rd_table = options.rd_table;
  out.base_q.resize(in.base.points.size());
  for (size_t v = 0; v < out.base_q.size(); ++v) out.base_q[v] = quantize_position(grid, in.base.points[v]);
  BaseMeshEncodeOptions base_options = options.base;
  const CoderParams& cp = out.coefficients.params;
  base_options.refinement = options.progressive_base ? choose_base_refinement(grid, cp.step, cp.top_plane,
                                                                              cp.plane_count, options.base_refine_shift)
                                                     : BaseRefinement();
  out.base_refinement = base_options.refinement;
  out.base_chunk = encode_base_mesh(in.base, grid, base_options);
  return out;
}

std::vector<uint8_t> plane_chunk_payload(const EncodedStream& stream, int k, int plane_count) {
  std::vector<uint8_t> out = pack_refinement(stream.base_q, stream.base_refinement, k, plane_count);
  const std::vector<uint8_t>& plane = stream.coefficients.planes[size_t(k)];
  out.insert(out.end(), plane.begin(), plane.end());
  return out;
}

StatusOr<std::vector<uint8_t>> write_stream(const EncodedStream& stream, uint64_t max_bytes) {
  FileHeader header = stream.header;
  CoderParams params = stream.coefficients.params;
  const auto layout = [&](size_t planes, size_t last_bytes, std::vector<ChunkPayload>* chunks) {
    chunks->clear();
    chunks->push_back({ChunkType::kBaseMesh, stream.base_chunk});
    for (size_t k = 0; k < planes; ++k) {
      ChunkPayload c{ChunkType::kBitPlane, plane_chunk_payload(stream, int(k), int(planes))};
      if (k + 1 == planes && last_bytes < c.bytes.size()) {
        c.bytes.resize(last_bytes);
        c.flags = kChunkFlagPartial;
      }
      chunks->push_back(std::move(c));
    }
    params.plane_count = static_cast<uint8_t>(planes);
    // The rate–distortion table can only describe prefixes that are there:
    // a point is kept where it is still a chunk end. With fewer planes a
    // plane's payload can differ from the whole stream's (base refinement
    // bits scheduled after the last plane travel in it), and so can its end.
    std::vector<uint64_t> ends;
    uint64_t chunk_bytes = 0;
    for (const ChunkPayload& c : *chunks) ends.push_back(chunk_bytes += c.bytes.size());
    header.rd_table.clear();
    for (const RdPoint& p : stream.header.rd_table)
      if (std::binary_search(ends.begin(), ends.end(), p.chunk_bytes)) header.rd_table.push_back(p);
    header.coder_params.resize(kCoderParamsSize);
    write_coder_params(params, header.coder_params.data());
  };
  const size_t total = stream.coefficients.planes.size();
  std::vector<ChunkPayload> chunks;
  layout(total, SIZE_MAX, &chunks);
  if (max_bytes > 0 && container_size(header, chunks) > max_bytes) {
    // Largest number of planes, the last possibly cut, that fits.
    size_t planes = 0;
    size_t last = 0;
    for (size_t k = 1; k <= total; ++k) {
      layout(k, 0, &chunks);
      const uint64_t fixed = container_size(header, chunks);  // with plane k empty
      if (fixed > max_bytes) break;
      planes = k;
      const size_t full = plane_chunk_payload(stream, int(k - 1), int(k)).size();
      last = static_cast<size_t>(std::min<uint64_t>(max_bytes - fixed, full));
      // The size varint may grow with `last`; shrink until it fits.
      for (;;) {
        layout(k, last, &chunks);
        if (container_size(header, chunks) <= max_bytes || last == 0) break;
        --last;
      }
      if (last < full) break;
    }
    layout(planes, last, &chunks);
    if (planes == 0 && container_size(header, chunks) > max_bytes)
      return NMC_FAILURE(kInvalidArgument, "%llu bytes cannot hold the header and base mesh (%llu bytes)",
                         static_cast<unsigned long long>(max_bytes),
                         static_cast<unsigned long long>(container_size(header, chunks)));
    // A cut plane of zero bytes carries nothing: drop it.
    if (planes > 0 && chunks.back().bytes.empty()) layout(planes - 1, SIZE_MAX, &chunks);
  }
  return write_container(header, chunks);
}

std::vector<uint64_t> plane_end_offsets(const EncodedStream& stream) {
  std::vector<uint64_t> ends;
  uint64_t at = stream.base_chunk.size();
  const int P = int(stream.coefficients.planes.size());
  for (int k = 0; k < P; ++k)
    ends.push_back(at += stream.coefficients.planes[size_t(k)].size() +
                         refinement_bytes_in_plane(stream.base_refinement, stream.base_q.size(), k, P));
  return ends;
}

TriMesh reconstruct_at_planes(const EncodedStream& stream, const Hierarchy& h, int planes, int level) {
  std::vector<std::vector<Vec3>> details;
  reconstruct_quantized(stream.coefficients.params, stream.quantized, planes, details);
  TriMesh out;
  const PositionGrid grid = position_grid(stream.header);
  const int P = int(stream.coefficients.planes.size());
  const std::vector<Vec3> base = refined_base_points(grid, stream.base_q, stream.base_refinement,
                                                     refinement_bits_known(stream.base_refinement, planes, P));
  level = std::max(0, std::min(level, h.depth()));
  out.points = synthesize(base, details, h, level);
  out.faces = h.levels[level].faces;
  return out;
}

StatusOr<RemeshedInput> recognize_semi_regular_any(const TriMesh& mesh, int* levels) {
  int top = 0;
  while (top < kMaxLevels && mesh.faces.size() % (size_t{1} << (2 * (top + 1))) == 0 &&
         mesh.faces.size() / (size_t{1} << (2 * (top + 1))) >= 4)
    ++top;
  for (int l = top; l >= 1; --l) {
    StatusOr<RemeshedInput> r = recognize_semi_regular(mesh, l);
    if (r.is_ok()) {
      *levels = l;
      return r;
    }
  }
  return NMC_FAILURE(kInvalidArgument, "not a semi-regular mesh in canonical order");
}

}  // namespace nmc
