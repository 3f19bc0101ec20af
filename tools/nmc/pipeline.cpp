#include "pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "cli.h"

namespace nmc::cli {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

TriMesh load_closed_mesh(const std::string& path, nlohmann::json* info) {
  MeshCleanReport clean;
  StatusOr<TriMesh> mesh = read_mesh(path, &clean);
  if (!mesh.is_ok()) throw InputError(mesh.status().message());
  SurfaceTopology topo;
  const Status valid = validate_closed_manifold(*mesh, &topo);
  if (!valid.is_ok()) throw InputError(path + ": " + valid.message());
  if (clean.triangulated_polygons > 0)
    warn(path + ": " + std::to_string(clean.triangulated_polygons) + " polygons triangulated");
  if (info) {
    (*info)["input_vertices"] = topo.vertices;
    (*info)["input_faces"] = topo.faces;
    (*info)["genus"] = topo.genus;
    (*info)["components"] = topo.components;
    (*info)["cleaning"] = {{"merged_vertices", clean.merged_vertices},
                           {"dropped_degenerate_faces", clean.dropped_degenerate_faces},
                           {"dropped_duplicate_faces", clean.dropped_duplicate_faces},
                           {"triangulated_polygons", clean.triangulated_polygons},
                           {"unreferenced_vertices_removed", clean.unreferenced_vertices_removed}};
  }
  return std::move(mesh).value();
}

Reference::Reference(TriMesh mesh, const MetroOptions& options)
    : mesh_(std::move(mesh)), options_(options), tree_(mesh_), samples_(sample_surface(mesh_, options_)),
      diagonal_(bounding_box(mesh_.points).diagonal()) {}

MetroResult Reference::measure(const TriMesh& other) const { return metro(mesh_, tree_, samples_, other, options_); }

MetroOptions rd_table_metro_options() {
  MetroOptions o;
  o.samples_per_face = 2;
  o.min_samples = 50000;
  return o;
}

namespace {

uint32_t centi_db(double psnr) {
  if (!(psnr > 0)) return 0;
  return static_cast<uint32_t>(std::lround(std::min(psnr, 400.0) * 100.0));
}

// What a decoder outputs after `planes` complete planes: the automatic level.
TriMesh decoder_view(const EncodedStream& stream, const Hierarchy& h, int planes) {
  std::vector<std::vector<Vec3>> details;
  reconstruct_quantized(stream.coefficients.params, stream.quantized, planes, details);
  return reconstruct_at_planes(stream, h, planes, levels_with_data(details));
}

}  // namespace

EncodePipelineResult encode_mesh(const TriMesh& input, const EncodePipelineOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  nlohmann::json report;
  EncodeInput in;
  in.input_vertices = input.points.size();
  in.input_faces = input.faces.size();
  in.input_box = bounding_box(input.points);
  in.position_bits = o.remesh.base_bits > 0 ? o.remesh.base_bits : 16;
  const PositionGrid grid = make_position_grid(in.input_box, in.position_bits);

  int levels = o.levels;
  StatusOr<RemeshedInput> recognized = NMC_FAILURE(kInvalidArgument, "not tried");
  if (o.semi_regular) {
    recognized = recognize_semi_regular(input, o.levels);
    if (!recognized.is_ok()) recognized = recognize_semi_regular_any(input, &levels);
    if (!recognized.is_ok()) throw InputError("--semi-regular: " + recognized.status().message());
  }
  // Only on request: a raw input can happen to have semi-regular connectivity
  // (a subdivided icosahedron does) without being a normal mesh.
  if (o.semi_regular) {
    // Already a normal mesh: snap its base to the grid; finer levels stay.
    in.base = recognized->base;
    quantize_mesh_positions(in.base, grid);
    in.finest_points = recognized->finest_points;
    std::copy(in.base.points.begin(), in.base.points.end(), in.finest_points.begin());
    in.levels = levels;
    report["remeshed_input"] = true;
  } else {
    levels = o.levels;
    NormalRemeshOptions ro = o.remesh;
    ro.levels = levels;
    ro.base_bits = in.position_bits;
    StatusOr<NormalRemeshResult> r = remesh_to_normal_mesh(input, o.domain, ro);
    if (!r.is_ok()) throw InputError("remesh: " + r.status().message());
    in.base = r->mesh.base;
    in.finest_points = r->finest_points;
    in.levels = levels;
    report["remeshed_input"] = false;
    report["non_normal_vertices"] = r->non_normal_count;
    report["non_normal_percent"] = 100.0 * r->non_normal_count / std::max<size_t>(1, r->finest_points.size() - in.base.points.size());
    report["flipped_faces"] = r->flipped_faces;
    for (const auto& [stage, s] : r->stage_seconds) report["stage_seconds"][stage] = s;
  }
  report["remesh_seconds"] = seconds_since(t0);
  report["base_vertices"] = in.base.points.size();
  report["base_faces"] = in.base.faces.size();
  report["levels"] = in.levels;
  report["output_vertices"] = in.finest_points.size();

  const auto t1 = std::chrono::steady_clock::now();
  EncodeOptions eo;
  eo.coder = o.coder;
  StatusOr<EncodedStream> encoded = encode_stream(in, eo);
  if (!encoded.is_ok()) throw InputError("encode: " + encoded.status().message());
  EncodedStream& stream = *encoded;
  report["code_seconds"] = seconds_since(t1);

  StatusOr<Hierarchy> h = build_hierarchy(in.base.faces, static_cast<uint32_t>(in.base.points.size()), in.levels);
  if (!h.is_ok()) throw InputError(h.status().message());
  const std::vector<uint64_t> ends = plane_end_offsets(stream);
  std::vector<double> plane_psnr;
  const bool need_rd = o.rd_table || o.target_psnr > 0;
  std::unique_ptr<Reference> ref;
  if (need_rd) {
    const auto t2 = std::chrono::steady_clock::now();
    ref = std::make_unique<Reference>(input, rd_table_metro_options());
    for (size_t k = 0; k < ends.size(); ++k) {
      const double psnr = ref->measure(decoder_view(stream, *h, static_cast<int>(k + 1))).psnr;
      plane_psnr.push_back(psnr);
      if (o.rd_table) stream.header.rd_table.push_back({ends[k], centi_db(psnr)});
    }
    // chunk_bytes must increase strictly: a plane of zero bytes adds nothing.
    auto& t = stream.header.rd_table;
    t.erase(std::unique(t.begin(), t.end(), [](const RdPoint& a, const RdPoint& b) { return a.chunk_bytes == b.chunk_bytes; }), t.end());
    report["rd_seconds"] = seconds_since(t2);
  }

  uint64_t budget = o.target_bytes;
  if (o.target_bpv > 0) budget = static_cast<uint64_t>(std::floor(o.target_bpv * in.input_vertices / 8.0));
  StatusOr<std::vector<uint8_t>> full = write_stream(stream, 0);
  if (!full.is_ok()) throw InputError(full.status().message());
  if (o.target_psnr > 0) {
    // The first plane that reaches the target, then bisection inside it.
    size_t k = 0;
    while (k < plane_psnr.size() && plane_psnr[k] < o.target_psnr) ++k;
    if (k == plane_psnr.size()) {
      warn("the whole stream reaches " + std::to_string(plane_psnr.empty() ? 0.0 : plane_psnr.back()) +
           " dB, below the --psnr target; writing all of it");
    } else {
      const uint64_t head = full->size() - (ends.empty() ? 0 : ends.back());
      uint64_t lo = head + (k == 0 ? stream.base_chunk.size() : ends[k - 1]), hi = head + ends[k] + 16;
      for (int it = 0; it < 8 && hi - lo > 16; ++it) {
        const uint64_t mid = lo + (hi - lo) / 2;
        StatusOr<std::vector<uint8_t>> cut = write_stream(stream, mid);
        StatusOr<DecodeResult> d = cut.is_ok() ? decode_buffer(cut->data(), cut->size()) : StatusOr<DecodeResult>(cut.status());
        if (d.is_ok() && ref->measure(d->mesh).psnr >= o.target_psnr) hi = mid; else lo = mid;
      }
      budget = hi;
    }
  }
  std::vector<uint8_t> file = std::move(full).value();
  if (budget > 0 && budget < file.size()) {
    StatusOr<std::vector<uint8_t>> cut = write_stream(stream, budget);
    if (!cut.is_ok()) throw InputError(cut.status().message());
    file = std::move(cut).value();
  }
  report["bytes"] = file.size();
  report["bits_per_input_vertex"] = 8.0 * file.size() / std::max<uint64_t>(1, in.input_vertices);
  report["planes"] = stream.coefficients.planes.size();
  report["base_bytes"] = stream.base_chunk.size();
  nlohmann::json rd = nlohmann::json::array();
  for (size_t k = 0; k < plane_psnr.size(); ++k) rd.push_back({{"chunk_bytes", ends[k]}, {"psnr", plane_psnr[k]}});
  report["rd"] = rd;
  report["seconds"] = seconds_since(t0);
  return {std::move(file), std::move(report)};
}

}  // namespace nmc::cli
