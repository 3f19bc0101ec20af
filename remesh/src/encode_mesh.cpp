// The whole encoder for a closed input mesh: remesh (Guskov et al., "Normal
// Meshes", SIGGRAPH 2000) → code (Khodakovsky & Guskov, "Compression of
// Normal Meshes") → rate–distortion table → cut.
#include "nmc/remesh/encode_mesh.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "nmc/codec/decoder.h"

namespace nmc {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

uint32_t centi_db(double psnr) {
  if (!(psnr > 0)) return 0;
  return static_cast<uint32_t>(std::lround(std::min(psnr, 400.0) * 100.0));
}

// What a decoder outputs after `planes` complete planes (its automatic level).
TriMesh decoder_view(const EncodedStream& stream, const Hierarchy& h, int planes) {
  std::vector<std::vector<Vec3>> details;
  reconstruct_quantized(stream.coefficients.params, stream.quantized, planes, details);
  // The decoder's automatic level: levels with data plus one (decoder.h).
  return reconstruct_at_planes(stream, h, planes, std::min(h.depth(), levels_with_data(details) + 1));
}
}  // namespace

MeshReference::MeshReference(TriMesh mesh, const MetroOptions& options)
    : mesh_(std::move(mesh)), options_(options), tree_(mesh_), samples_(sample_surface(mesh_, options_)),
      diagonal_(bounding_box(mesh_.points).diagonal()) {}

MetroResult MeshReference::measure(const TriMesh& other) const { return metro(mesh_, tree_, samples_, other, options_); }

MetroOptions rd_table_metro_options() {
  MetroOptions o;
  o.samples_per_face = 2;
  o.min_samples = 50000;
  return o;
}

StatusOr<EncodeMeshResult> encode_mesh(const TriMesh& input, const EncodeMeshOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (input.points.size() > o.max_input_vertices)
    return NMC_FAILURE(kLimitExceeded, "the input has %zu vertices, above the limit of %zu", input.points.size(),
                       o.max_input_vertices);
  EncodeMeshResult res;
  EncodeInput in;
  in.input_vertices = input.points.size();
  in.input_faces = input.faces.size();
  in.input_box = bounding_box(input.points);
  in.position_bits = o.remesh.base_bits > 0 ? o.remesh.base_bits : 16;
  const PositionGrid grid = make_position_grid(in.input_box, in.position_bits);

  if (o.semi_regular) {
    int levels = o.levels;
    StatusOr<RemeshedInput> r = recognize_semi_regular(input, o.levels);
    if (!r.is_ok()) r = recognize_semi_regular_any(input, &levels);
    if (!r.is_ok()) return r.status();
    // Already a normal mesh: snap its base to the grid; finer levels stay.
    in.base = r->base;
    quantize_mesh_positions(in.base, grid);
    in.finest_points = r->finest_points;
    std::copy(in.base.points.begin(), in.base.points.end(), in.finest_points.begin());
    in.levels = levels;
    res.remeshed_input = true;
  } else {
    NormalRemeshOptions ro = o.remesh;
    ro.levels = o.levels;
    ro.base_bits = in.position_bits;
    NMC_ASSIGN_OR_RETURN(NormalRemeshResult r, remesh_to_normal_mesh(input, o.domain, ro));
    in.base = r.mesh.base;
    in.finest_points = std::move(r.finest_points);
    in.levels = o.levels;
    res.non_normal_vertices = r.non_normal_count;
    res.flipped_faces = r.flipped_faces;
    res.stage_seconds = r.stage_seconds;
  }
  // Base chunk method 2 codes the base in its own traversal order (spec/02 §7):
  // renumber now, before anything depends on the order.
  NMC_RETURN_IF_ERROR(reorder_base_for_coding(&in.base, &in.finest_points, in.levels));
  NMC_ASSIGN_OR_RETURN(Hierarchy h, build_hierarchy(in.base.faces, static_cast<uint32_t>(in.base.points.size()), in.levels));
  res.normal_mesh = TriMesh{in.finest_points, h.finest().faces};
  res.remesh_seconds = seconds_since(t0);
  res.levels = in.levels;
  res.base_vertices = in.base.points.size();
  res.base_faces = in.base.faces.size();
  res.output_vertices = in.finest_points.size();

  const auto t1 = std::chrono::steady_clock::now();
  EncodeOptions eo;
  eo.coder = o.coder;
  NMC_ASSIGN_OR_RETURN(res.stream, encode_stream(in, eo));
  EncodedStream& stream = res.stream;
  res.code_seconds = seconds_since(t1);

  const std::vector<uint64_t> ends = plane_end_offsets(stream);
  std::unique_ptr<MeshReference> ref;
  if (o.rd_table || o.target_psnr > 0 || o.trim_planes) {
    const auto t2 = std::chrono::steady_clock::now();
    ref = std::make_unique<MeshReference>(input, o.rd_metro);
    for (size_t k = 0; k < ends.size(); ++k) {
      const double psnr = ref->measure(decoder_view(stream, h, static_cast<int>(k + 1))).psnr;
      res.plane_psnr.emplace_back(ends[k], psnr);
      // chunk_bytes must increase strictly: a plane of zero bytes adds nothing.
      if (o.rd_table && (stream.header.rd_table.empty() || stream.header.rd_table.back().chunk_bytes < ends[k]))
        stream.header.rd_table.push_back({ends[k], centi_db(psnr)});
    }
    if (o.trim_planes && !res.plane_psnr.empty()) {
      double best = res.plane_psnr.front().second;
      for (const auto& p : res.plane_psnr) best = std::max(best, p.second);
      size_t keep = 0;
      while (res.plane_psnr[keep].second < best - o.trim_tolerance_db) ++keep;
      stream.coefficients.planes.resize(keep + 1);
      res.plane_psnr.resize(keep + 1);
      res.trimmed_planes = ends.size() - (keep + 1);
    }
    res.rd_seconds = seconds_since(t2);
  }

  NMC_ASSIGN_OR_RETURN(std::vector<uint8_t> full, write_stream(stream, 0));
  uint64_t budget = o.target_bytes;
  if (o.target_bpv > 0) budget = static_cast<uint64_t>(std::floor(o.target_bpv * in.input_vertices / 8.0));
  if (o.target_psnr > 0) {
    // The first plane that reaches the target, then bisection inside it.
    size_t k = 0;
    while (k < res.plane_psnr.size() && res.plane_psnr[k].second < o.target_psnr) ++k;
    if (k < res.plane_psnr.size()) {
      const uint64_t head = full.size() - (res.plane_psnr.empty() ? 0 : res.plane_psnr.back().first);
      uint64_t lo = head + (k == 0 ? stream.base_chunk.size() : ends[k - 1]), hi = head + ends[k] + 16;
      for (int it = 0; it < 8 && hi - lo > 16; ++it) {
        const uint64_t mid = lo + (hi - lo) / 2;
        StatusOr<std::vector<uint8_t>> cut = write_stream(stream, mid);
        StatusOr<DecodeResult> d = cut.is_ok() ? decode_buffer(cut->data(), cut->size()) : StatusOr<DecodeResult>(cut.status());
        if (d.is_ok() && ref->measure(d->mesh).psnr >= o.target_psnr) hi = mid; else lo = mid;
      }
      budget = hi;
    }  // else: the whole stream stays below the target; it is all written
  }
  if (budget > 0 && budget < full.size()) {
    NMC_ASSIGN_OR_RETURN(res.file, write_stream(stream, budget));
  } else {
    res.file = std::move(full);
  }
  res.seconds = seconds_since(t0);
  return res;
}

}  // namespace nmc
