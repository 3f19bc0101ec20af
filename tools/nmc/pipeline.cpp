#include "pipeline.h"

#include <algorithm>

#include "cli.h"

namespace nmc::cli {

void add_finest_fit_options(CLI::App* app, FinestFitOptions& o) {
  const std::string by_default = o.enabled ? " (the default)" : "";
  auto* on = app->add_flag("--finest-fit", o.enabled,
                           "fit the finest level to the input in the least-squares sense (vertices moved along their "
                           "frame normals)" + by_default);
  app->add_flag_function("--no-finest-fit", [&o](int64_t) { o.enabled = false; },
                         "leave the finest level interpolating the input" + (o.enabled ? "" : std::string(" (the default)")))
      ->excludes(on);
  app->add_option("--fit-lambda", o.lambda, "finest fit: Tikhonov weight relative to each vertex's data term")
      ->capture_default_str()->check(CLI::Range(0.0, 1e6));
  app->add_option("--fit-iterations", o.outer_iterations, "finest fit: outer iterations (closest points re-found)")
      ->capture_default_str()->check(CLI::Range(1, 10));
  app->add_option("--fit-max-offset", o.max_offset, "finest fit: offset bound, relative to the vertex's edge length")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  app->add_option("--fit-levels", o.levels, "finest fit: levels fitted jointly, the finest ones (1: the finest only)")
      ->capture_default_str()->check(CLI::Range(1, 12));
  app->add_option("--fit-coarser-lambda", o.coarser_lambda,
                  "finest fit: Tikhonov weight of the coarser fitted levels (with --fit-levels 2 or more)")
      ->capture_default_str()->check(CLI::Range(0.0, 1e6));
  app->add_option("--fit-joint-max-levels", o.joint_max_levels,
                  "finest fit: fit several levels jointly only on normal meshes of at most this many levels, the "
                  "finest level alone on deeper ones (0: no limit)")
      ->capture_default_str()->check(CLI::Range(0, 12));
  app->add_option("--fit-input-weight", o.input_weight,
                  "finest fit: share of the input-to-output term in the symmetric distance")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  app->add_flag("--fit-include-stopped", o.include_stopped,
                "finest fit: also move the vertices adaptive refinement left at their Butterfly point");
}

void add_area_cap_option(CLI::App* app, double& area_cap) {
  app->add_option("--area-cap", area_cap,
                  "base simplification: refuse a collapse whose heaviest new face would carry more than X times the "
                  "mean input area per requested base face (relaxed when nothing else is legal; 0: no cap)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
}

void add_base_split_options(CLI::App* app, BaseSplitOptions& o) {
  app->add_flag("--base-split", o.enabled,
                "split base edges at their parametric midpoint while a base face carries more than "
                "--base-split-ratio times the median face's measure (off by default)");
  app->add_option("--base-split-ratio", o.max_ratio,
                  "base splits: split while the heaviest face exceeds this multiple of the median")
      ->capture_default_str()->check(CLI::Range(0.0, 1e6));
  app->add_option("--base-split-max-added", o.max_added_fraction,
                  "base splits: add at most this share of the base's vertex count")
      ->capture_default_str()->check(CLI::Range(0.0, 100.0));
  app->add_option_function<std::string>(
         "--base-split-measure",
         [&o](const std::string& m) {
           o.measure = m == "chord" ? BaseSplitOptions::Measure::kChord : BaseSplitOptions::Measure::kArea;
         },
         "base splits: judge faces by the input area they carry (area), or by that times the mean squared "
         "distance of their input vertices to the face's plane (chord)")
      ->check(CLI::IsMember({"area", "chord"}));
  app->add_flag("--base-split-mean", o.relative_to_mean,
                "base splits: --base-split-ratio is relative to the mean face measure instead of the median");
  app->add_flag("--base-split-after-flips", o.after_flips, "base splits: after the edge flips instead of before");
}

void add_area_cap_retry_option(CLI::App* app, double& retry_area_cap) {
  app->add_option("--area-cap-retry", retry_area_cap,
                  "base search: last, remesh the kept base and levels with --area-cap X, kept if it scores better "
                  "(0: no retry)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
}

void add_base_split_retry_option(CLI::App* app, bool& retry_base_split) {
  app->add_flag("--base-split-retry,!--no-base-split-retry", retry_base_split,
                "base search: after the capped retry, remesh the kept base and levels with base edge splits "
                "(chord measure), kept if it scores better")
      ->capture_default_str();
}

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

nlohmann::json encode_report(const EncodeMeshResult& r, uint64_t input_vertices) {
  nlohmann::json report;
  report["remeshed_input"] = r.remeshed_input;
  report["levels"] = r.levels;
  report["base_vertices"] = r.base_vertices;
  report["base_faces"] = r.base_faces;
  report["output_vertices"] = r.output_vertices;
  if (!r.remeshed_input) {
    report["non_normal_vertices"] = r.non_normal_vertices;
    report["non_normal_percent"] =
        100.0 * r.non_normal_vertices / std::max<size_t>(1, r.output_vertices - r.base_vertices);
    report["flipped_faces"] = r.flipped_faces;
    for (const auto& [stage, s] : r.stage_seconds) report["stage_seconds"][stage] = s;
  }
  report["bytes"] = r.file.size();
  report["bits_per_input_vertex"] = 8.0 * r.file.size() / std::max<uint64_t>(1, input_vertices);
  report["planes"] = r.stream.coefficients.planes.size();
  report["base_bytes"] = r.stream.base_chunk.size();
  report["trimmed_planes"] = r.trimmed_planes;
  nlohmann::json rd = nlohmann::json::array();
  for (const auto& [bytes, psnr] : r.plane_psnr) rd.push_back({{"chunk_bytes", bytes}, {"psnr", psnr}});
  report["rd"] = rd;
  report["remesh_seconds"] = r.remesh_seconds;
  report["code_seconds"] = r.code_seconds;
  report["rd_seconds"] = r.rd_seconds;
  report["seconds"] = r.seconds;
  return report;
}

}  // namespace nmc::cli
