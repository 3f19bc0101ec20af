// nmc remesh — remesh a closed triangle mesh into a normal mesh (Guskov,
// Vidimče, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000): base domain
// and parameterization (stages 1–2), then patch parameterization, piercing
// and quadrisection (stages 5–7). The output is the semi-regular mesh of the
// finest level, vertices in the codec's canonical order (base vertices first,
// then level by level), which OBJ, OFF and PLY preserve: reading it back with
// the base vertex count from the report recovers the hierarchy.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <memory>
#include <sstream>
#include <string>

#include "cli.h"
#include "pipeline.h"
#include "nmc/remesh.h"

namespace nmc::cli {
namespace {

struct RemeshArgs {
  std::string in, out, report, stage, kappa;
  size_t base_vertices = 0;
  size_t max_input_vertices = EncodeMeshOptions().max_input_vertices;
  bool no_floater = false;
  bool no_reposition = false;
  bool no_curve_smoothing = false;
  bool no_base_flips = false;
  double area_cap = 0;  // BaseDomainOptions::area_cap
  bool untangle_after_stall = false;  // BaseDomainOptions::untangle_after_stall
  bool relax_folds_after_stall = false;  // BaseDomainOptions::relax_folds_after_stall
  int retry_charts = 0;                  // BaseDomainOptions::retry_charts
  bool eager_heap = false;               // !BaseDomainOptions::lazy_legality
  bool flip_after_stall = false;         // BaseDomainOptions::flip_after_stall
  double lag_relax = BaseDomainOptions().lag_relax;  // BaseDomainOptions::lag_relax
  bool fan_chart_after_stall = false;                // BaseDomainOptions::fan_chart_after_stall
  bool harmonic_fan_chart_after_stall = false;       // BaseDomainOptions::harmonic_fan_chart_after_stall
  bool weighted_chart_after_stall = false;           // BaseDomainOptions::weighted_chart_after_stall
  double keep_spike_deficit_deg = BaseDomainOptions().keep_spike_deficit_deg;
  double base_max_deviation = BaseDomainOptions().automatic_max_deviation;  // BaseDomainOptions::automatic_max_deviation
  std::string base_relocate;
  NormalRemeshOptions options;
};

std::vector<double> parse_kappa(const std::string& text) {
  std::vector<double> k;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      double v = std::stod(item, &used);
      if (used != item.size() || !(v >= 0)) throw std::invalid_argument(item);
      k.push_back(v);
    } catch (const std::exception&) {
      throw InputError("--kappa: '" + item + "' is not a non-negative number");
    }
  }
  if (k.empty()) throw InputError("--kappa: empty list");
  return k;
}

std::string without_extension(const std::string& path) {
  size_t slash = path.find_last_of('/');
  size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path;
  return path.substr(0, dot);
}

int run_remesh(RemeshArgs& args) {
  auto t0 = std::chrono::steady_clock::now();
  check(check_mesh_output_path(args.out), args.out);  // before the work, not after it
  const TriMesh input = value_or_throw(read_mesh(args.in), args.in);
  SurfaceTopology topo;
  check(validate_closed_manifold(input, &topo), args.in);
  // Refuse what would exhaust memory rather than try (the encoder does the same).
  if (input.points.size() > args.max_input_vertices)
    throw InputError(args.in + ": " + std::to_string(input.points.size()) + " vertices exceed --max-input-vertices " +
                     std::to_string(args.max_input_vertices));
  if (!args.kappa.empty()) args.options.kappa = parse_kappa(args.kappa);
  args.options.floater = !args.no_floater;
  args.options.net.reposition = !args.no_reposition;
  args.options.net.smooth_curves = !args.no_curve_smoothing;
  args.options.base_flips.enabled = !args.no_base_flips;
  if (!args.base_relocate.empty()) {
    args.options.base_relocate.enabled = true;
    using O = BaseRelocateOptions::Objective;
    args.options.base_relocate.objective = args.base_relocate == "area"    ? O::kArea
                                           : args.base_relocate == "plane" ? O::kPlane
                                                                           : O::kQuality;
  }

  // What the report measures on the input alone (its self-intersections,
  // its distance tree and surface samples for metro) runs on a second thread
  // while the remesher works: most of that (the simplification) is serial.
  // Each part is computed exactly as without the thread, so the report is
  // the same on any thread count.
  struct InputMeasures {
    size_t intersections = 0;
    std::unique_ptr<SurfaceDistance> tree;
    std::vector<Vec3> samples;
  };
  const MetroOptions metro_options;
  const std::launch side = args.options.threads > 1 ? std::launch::async : std::launch::deferred;
  std::future<InputMeasures> input_measures;
  if (!args.report.empty() && args.stage.empty())
    input_measures = std::async(side, [&input, &metro_options] {
      InputMeasures m;
      m.intersections = count_self_intersections(input);
      m.tree = std::make_unique<SurfaceDistance>(input);
      m.samples = sample_surface(input, metro_options);
      return m;
    });

  BaseDomainOptions bo;
  bo.base_vertices = args.base_vertices;
  bo.area_cap = args.area_cap;
  bo.untangle_after_stall = args.untangle_after_stall;
  bo.relax_folds_after_stall = args.relax_folds_after_stall;
  bo.retry_charts = args.retry_charts;
  bo.lazy_legality = !args.eager_heap;
  bo.flip_after_stall = args.flip_after_stall;
  bo.lag_relax = args.lag_relax;
  bo.fan_chart_after_stall = args.fan_chart_after_stall;
  bo.harmonic_fan_chart_after_stall = args.harmonic_fan_chart_after_stall;
  bo.weighted_chart_after_stall = args.weighted_chart_after_stall;
  bo.keep_spike_deficit_deg = args.keep_spike_deficit_deg;
  bo.automatic_max_deviation = args.base_max_deviation;
  bo.threads = args.options.threads;
  auto td = std::chrono::steady_clock::now();
  BaseDomain domain = value_or_throw(build_base_domain(input, bo), "base domain");
  const double t_domain = std::chrono::duration<double>(std::chrono::steady_clock::now() - td).count();
  BaseFlipStats flip_stats;
  const auto tf = std::chrono::steady_clock::now();
  BaseRelocateStats relocate_stats;
  BaseSplitStats split_stats;
  check(improve_base(input, domain, args.options, &flip_stats, &relocate_stats, &split_stats), "base shape");
  const double t_flips = std::chrono::duration<double>(std::chrono::steady_clock::now() - tf).count();

  if (args.stage == "param") {
    // The base mesh to OUT, the parameterization pictures beside it.
    AtomicOutput out(args.out);
    check(write_mesh(out.temp_path(), domain.base), args.out);
    check(write_parameterization_visualization(input, domain, without_extension(args.out)), args.out);
    out.commit();
    return kExitOk;
  }

  NormalRemeshResult r = value_or_throw(remesh_normal(input, domain, args.options), "remesh");
  const TriMesh mesh = r.finest_mesh();
  // The output's self-intersections (report only) beside the output write.
  std::future<size_t> output_intersections;
  if (!args.report.empty()) output_intersections = std::async(side, [&mesh] { return count_self_intersections(mesh); });
  {
    AtomicOutput out(args.out);
    check(write_mesh(out.temp_path(), mesh), args.out);
    out.commit();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const size_t added = mesh.points.size() - domain.base.points.size();
  const double pct = added ? 100.0 * double(r.non_normal_count) / double(added) : 0.0;
  std::printf("%s: %zu vertices -> base %zu -> %zu vertices (%d levels), %zu non-normal (%.2f%%), %zu flipped, %.2f s\n",
              args.in.c_str(), input.points.size(), domain.base.points.size(), mesh.points.size(),
              args.options.levels, r.non_normal_count, pct, r.flipped_faces, seconds);
  if (!args.report.empty()) {
    // metro(input, mesh), with the input's tree and samples made above.
    const InputMeasures in = input_measures.get();
    const MetroResult m = metro(input, *in.tree, in.samples, mesh, metro_options);
    // The self-intersection counts are measured for the report only: the
    // remesher does not use them, and they cost about as much as the metro pass.
    const size_t input_intersections = in.intersections;
    const size_t output_intersection_count = output_intersections.get();
    const double diag = bounding_box(input.points).diagonal();
    nlohmann::json stages = nlohmann::json::object();
    stages["base_domain"] = t_domain;
    stages["base_flips"] = t_flips;
    for (const auto& s : domain.stage_seconds) stages["base_domain/" + s.first] = s.second;
    for (const auto& s : r.stage_seconds) stages[s.first] = s.second;
    nlohmann::json kappa = nlohmann::json::array();
    for (int j = 0; j < args.options.levels; ++j) kappa.push_back(aperture_for_level(args.options, j));
    nlohmann::json j = {{"input", args.in},
                        {"output", args.out},
                        {"input_vertices", input.points.size()},
                        {"input_faces", input.faces.size()},
                        {"genus", topo.genus},
                        {"components", topo.components},
                        {"base_vertices", domain.base.points.size()},
                        {"base_target_vertices", domain.target_vertices},
                        {"base_deviation", domain.deviation},
                        {"stall_flips", domain.stall_flips},
                        {"base_flips", {{"flips", flip_stats.flips},
                                        {"refused_by_check", flip_stats.refused_by_check},
                                        {"crease_edges", flip_stats.crease_edges},
                                        {"rounds", flip_stats.rounds},
                                        {"min_quality_before", flip_stats.min_quality_before},
                                        {"min_quality_after", flip_stats.min_quality_after}}},
                        {"base_split", {{"enabled", args.options.base_split.enabled},
                                        {"splits", split_stats.splits},
                                        {"candidates", split_stats.candidates},
                                        {"refused_by_check", split_stats.refused_by_check},
                                        {"rounds", split_stats.rounds},
                                        {"ratio_before", split_stats.ratio_before},
                                        {"ratio_after", split_stats.ratio_after}}},
                        {"base_relocate", {{"moves", relocate_stats.moves},
                                           {"refused_by_check", relocate_stats.refused_by_check},
                                           {"rounds", relocate_stats.rounds}}},
                        {"base_faces", domain.base.faces.size()},
                        {"levels", args.options.levels},
                        {"kappa", kappa},
                        {"naive", args.options.naive},
                        {"options",
                         {{"reposition", args.options.net.reposition},
                          {"smooth_curves", args.options.net.smooth_curves},
                          {"resolve_folded", args.options.net.resolve_folded},
                          {"untangle_after_stall", args.untangle_after_stall},
                          {"relax_folds_after_stall", args.relax_folds_after_stall},
                          {"retry_charts", args.retry_charts},
                          {"eager_heap", args.eager_heap},
                          {"flip_after_stall", args.flip_after_stall},
                          {"lag_relax", args.lag_relax},
                          {"fan_chart_after_stall", args.fan_chart_after_stall},
                          {"harmonic_fan_chart_after_stall", args.harmonic_fan_chart_after_stall},
                          {"weighted_chart_after_stall", args.weighted_chart_after_stall},
                          {"keep_spike_deficit_deg", args.keep_spike_deficit_deg},
                          {"floater", args.options.floater}}},
                        {"output_vertices", mesh.points.size()},
                        {"output_faces", mesh.faces.size()},
                        {"non_normal_vertices", r.non_normal_count},
                        {"non_normal_percent", pct},
                        {"non_normal_per_level", r.non_normal_per_level},
                        {"adaptive_tolerance", args.options.adaptive_tolerance},
                        {"stopped_vertices", r.stopped_vertices},
                        {"no_hit", r.no_hit},
                        {"rejected_aperture", r.rejected_aperture},
                        {"rejected_fold", r.rejected_fold},
                        {"naive_hits", r.naive_hits},
                        {"line_fallbacks", r.line_fallbacks},
                        {"resolve_patches", {{"enabled", args.options.resolve_patches},
                                             {"max_level_ratio", args.options.resolve_max_level_ratio},
                                             {"free", r.resolve_free},
                                             {"unlocated", r.resolve_unlocated},
                                             {"inverted_pieces", r.resolve_inverted_pieces}}},
                        {"finest_line_tolerance", args.options.finest_line_tolerance},
                        {"finest_line_max_shift", args.options.finest_line_max_shift},
                        {"no_hit_per_level", r.no_hit_per_level},
                        {"rejected_aperture_per_level", r.rejected_aperture_per_level},
                        {"rejected_fold_per_level", r.rejected_fold_per_level},
                        {"naive_hits_per_level", r.naive_hits_per_level},
                        {"naive_finest_levels", args.options.naive_finest_levels},
                        {"finest_fold_check", args.options.finest_fold_check},
                        {"finest_revert_must_help", args.options.finest_revert_must_help},
                        {"finest_untangle", {{"sweeps", args.options.finest_untangle.sweeps},
                                             {"intersections", args.options.finest_untangle.intersections},
                                             {"cluster_rounds", args.options.finest_untangle.cluster_rounds},
                                             {"max_shift", args.options.finest_untangle.max_shift},
                                             {"coarse_levels", args.options.finest_untangle.coarse_levels},
                                             {"planar_rings", args.options.finest_untangle.planar_rings},
                                             {"line_hits", args.options.finest_untangle.line_hits},
                                             {"normal_bound", args.options.finest_untangle.normal_bound},
                                             {"zero_detail_rings", args.options.finest_untangle.zero_detail_rings},
                                             {"normalize_rest", args.options.finest_untangle.normalize_rest},
                                             {"normal_coarse", args.options.finest_untangle.normal_coarse},
                                             {"zero_detail_moves", r.untangle_zero_detail_moves},
                                             {"normal_line_moves", r.untangle_normal_line_moves},
                                             {"normalized", r.untangle_normalized},
                                             {"moved", r.untangle_moved},
                                             {"coarse_moved", r.untangle_coarse_moved},
                                             {"coarse_flipped_before", r.untangle_coarse_flipped_before},
                                             {"coarse_flipped_after", r.untangle_coarse_flipped_after},
                                             {"flipped_before", r.untangle_flipped_before},
                                             {"flipped_with_flipped_parent", r.untangle_parent_flipped}}},
                        {"finest_fit", {{"enabled", args.options.finest_fit.enabled},
                                        {"moved", r.fit_moved},
                                        {"clamped", r.fit_clamped},
                                        {"reverted", r.fit_reverted},
                                        {"mean_offset_rel", r.fit_mean_offset}}},
                        {"flipped_faces", r.flipped_faces},
                        {"self_intersections", output_intersection_count},  // pairs of output faces
                        {"input_self_intersections", input_intersections},
                        {"seconds", seconds},
                        {"stage_seconds", stages},
                        {"rms_rel", m.rms / diag},
                        {"hausdorff_rel", m.hausdorff / diag},
                        {"vertex_order", "canonical: base vertices first, then level by level (V_j + edge)"}};
    write_json_atomic(args.report, j);
  }
  return kExitOk;
}

}  // namespace

void add_remesh_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand("remesh", "remesh a closed triangle mesh into a normal mesh");
  auto args = std::make_shared<RemeshArgs>();
  app->add_option("IN", args->in, "input mesh (OBJ, OFF, PLY, STL), closed manifold")->required();
  app->add_option("OUT", args->out, "output semi-regular mesh (OBJ, OFF, PLY), canonical vertex order")->required();
  app->add_option("--levels", args->options.levels, "uniform quadrisection levels")
      ->capture_default_str()
      ->check(CLI::Range(0, 8));
  app->add_option("--base-vertices", args->base_vertices, "target base vertex count (0: automatic)")
      ->capture_default_str();
  app->add_option("--base-max-deviation", args->base_max_deviation,
                  "automatic base: grow it (up to min(234, V/20) vertices) until its RMS distance from the input, over its "
                  "face size, is at most this (0: max(40, V/250) vertices only)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  app->add_option("--kappa", args->kappa,
                  "aperture per level, comma-separated (last value repeats; >= 1 accepts every hit); "
                  "default 0.3,0.5,0.7 on levels 0-2, then (and on the finest) accept-all");
  app->add_option("--tolerance", args->options.adaptive_tolerance,
                  "adaptive refinement: stop refining where the surface is within this distance, relative to the "
                  "bounding-box diagonal (0: uniform)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--base-bits", args->options.base_bits, "quantize base positions to this grid (0: exact)")
      ->capture_default_str()
      ->check(CLI::Range(0, 30));
  app->add_option("--naive-finest-levels", args->options.naive_finest_levels,
                  "on this many finest levels a miss takes the line's nearest hit on the whole input")
      ->capture_default_str();
  app->add_option("--finest-line-tolerance", args->options.finest_line_tolerance,
                  "finest level: a non-normal vertex moves onto its normal line where that passes this close to the "
                  "input (fraction of the edge; 0: off)")
      ->capture_default_str();
  app->add_option("--finest-line-max-shift", args->options.finest_line_max_shift,
                  "with --finest-line-tolerance: only where that point is within this many edge lengths of the "
                  "vertex's fallback position (0: no bound)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  app->add_option("--naive-reach", args->options.naive_reach,
                  "that hit at most this many edge lengths from the Butterfly point")
      ->capture_default_str();
  app->add_flag("--finest-revert-must-help", args->options.finest_revert_must_help,
                "on the finest level revert a normal vertex for a flipped face only if that leaves fewer flips");
  app->add_option("--untangle-sweeps", args->options.finest_untangle.sweeps,
                  "finest level: sweeps moving vertices beside flipped or intersecting faces to other input points "
                  "(0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  app->add_option("--untangle-cluster-rounds", args->options.finest_untangle.cluster_rounds,
                  "with --untangle-sweeps: joint smoothing rounds of the regions still flipped (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  app->add_option("--untangle-max-deviation", args->options.finest_untangle.max_deviation,
                  "with --untangle-sweeps: no face centroid around a move ends farther from the input than before or "
                  "this many parent-edge lengths (0: no bound)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  app->add_option("--untangle-max-shift", args->options.finest_untangle.max_shift,
                  "with --untangle-sweeps: a vertex moves at most this many parent-edge lengths (0: no bound)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  auto* with_pairs = app->add_flag("--untangle-intersections", args->options.finest_untangle.intersections,
                                   "with --untangle-sweeps: also move vertices beside intersecting face pairs (one test "
                                   "of the whole finest level; the default)");
  app->add_flag_function("--no-untangle-intersections",
                         [&o = args->options.finest_untangle](int64_t) { o.intersections = false; },
                         "with --untangle-sweeps: only vertices beside faces facing against the input")
      ->excludes(with_pairs);
  app->add_option("--untangle-coarse-levels", args->options.finest_untangle.coarse_levels,
                  "with --untangle-sweeps: also untangle the new vertices of this many levels before the finest, "
                  "each before the next level is pierced (0: finest only)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  app->add_option("--untangle-planar-rings", args->options.finest_untangle.planar_rings,
                  "with --untangle-sweeps: re-place the new vertices within this many rings of flipped faces by a "
                  "planar Tutte solve lifted onto the input (0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0, 20));
  app->add_flag("--untangle-line-hits", args->options.finest_untangle.line_hits,
                "with --untangle-sweeps: a vertex also tries the other hits of its own normal line (stays normal)");
  app->add_option("--untangle-normal-bound", args->options.finest_untangle.normal_bound,
                  "with --untangle-sweeps: flipped regions also try their Butterfly points and other points of their "
                  "normal lines (they stay normal) within this many parent-edge lengths of the input (0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  app->add_option("--untangle-zero-detail-rings", args->options.finest_untangle.zero_detail_rings,
                  "with --untangle-normal-bound: flipped regions grown by 0, 1, ... up to this many rings of new vertices")
      ->capture_default_str()
      ->check(CLI::Range(0, 20));
  app->add_flag("--untangle-normal-coarse", args->options.finest_untangle.normal_coarse,
                "with --untangle-normal-bound: also on the coarse levels untangled (off: the finest only)");
  app->add_flag("--untangle-normalize-rest", args->options.finest_untangle.normalize_rest,
                "with --untangle-normal-bound: finest non-normal vertices beside no flip also try their normal lines");
  add_finest_fit_options(app, args->options.finest_fit);
  add_area_cap_option(app, args->area_cap);
  app->add_flag("--untangle-after-stall", args->untangle_after_stall,
                "base simplification: once it stalls, re-place the carried points of collapses refused for "
                "parameter-domain flips instead of refusing them (reaches smaller bases; off: the encoder's bases score better)");
  app->add_flag("--relax-folds-after-stall", args->relax_folds_after_stall,
                "base simplification: once it stalls at its loosest thresholds, one more step without the normal-dot "
                "tests, every collapse checked not to flip a base face over its patch (reaches smaller bases)");
  app->add_flag("--eager-heap", args->eager_heap,
                "base simplification: judge every vertex's collapses when a pass starts, as OpenMesh's decimater "
                "does (the encoder's way; slower), instead of when the vertex leaves the heap");
  app->add_option("--retry-charts", args->retry_charts,
                  "base simplification: once it stalls, a collapse refused for parameter-domain flips also tries up "
                  "to N other z^a chart powers")
      ->check(CLI::Range(0, 4))
      ->capture_default_str();
  app->add_flag("--flip-after-stall", args->flip_after_stall,
                "base simplification: once it stalls for good, flip base edges that round their two faces and "
                "resume, while that lets collapses through (reaches smaller bases)");
  app->add_option("--keep-spike-deficit", args->keep_spike_deficit_deg,
                  "base simplification: input vertices with an angle deficit above this many degrees stay base "
                  "vertices (spike tips; 0 = off)")
      ->check(CLI::Range(0.0, 360.0))
      ->capture_default_str();
  app->add_option("--lag-relax", args->lag_relax,
                  "base simplification: a star whose faces are L^r times smaller than the level's mean face gets "
                  "relax step r's thresholds (0 = off)")
      ->capture_default_str();
  app->add_flag("--fan-chart-after-stall", args->fan_chart_after_stall,
                "base simplification: once it stalls, a collapse refused for parameter-domain flips also tries the "
                "new fan unfolded isometrically as its chart (reaches smaller bases)");
  app->add_flag("--harmonic-fan-chart-after-stall", args->harmonic_fan_chart_after_stall,
                "base simplification: once it stalls, such a collapse also tries the fan chart with the removed "
                "vertex at the cotangent-weighted mean of its ring");
  app->add_flag("--weighted-chart-after-stall", args->weighted_chart_after_stall,
                "base simplification: once it stalls, such a collapse also tries the z^a chart with the cone angle "
                "taken up by the faces that carry the fewest points");
  app->add_flag("--resolve-patches", args->options.resolve_patches,
                "stage 7 as in the paper: after each level re-solve the patches so the new vertices sit at the "
                "parametric midpoints (Floater weights), then re-cut");
  app->add_option("--resolve-max-level-ratio", args->options.resolve_max_level_ratio,
                  "--resolve-patches: re-solve after a level only while the next has at most this many vertices per "
                  "input vertex")
      ->check(CLI::NonNegativeNumber);
  app->add_flag("--resolve-arc-length", args->options.resolve_arc_length,
                "--resolve-patches: on level 0 the new curves' points by arc length along each half");
  app->add_flag("--finest-fold-check", args->options.finest_fold_check,
                "on the finest level also revert vertices whose child faces fold in the parameter plane");
  app->add_flag("--naive", args->options.naive, "naive piercing against the whole mesh (no parameterization)");
  app->add_flag("--no-floater", args->no_floater, "keep the base-domain parameterization inside the patches");
  app->add_flag("--no-reposition", args->no_reposition, "skip stage 3 (base vertices stay where simplification left them)");
  app->add_flag("--no-curve-smoothing", args->no_curve_smoothing, "skip stage 4 (curves as the base domain made them)");
  app->add_flag("--no-base-flips", args->no_base_flips, "keep the base edges as the simplification left them");
  app->add_option("--base-flip-chord-growth", args->options.base_flips.max_chord_growth,
                  "base flips: refuse a flip that grows the patches' RMS distance to their base planes "
                  "by more than this factor (0: no test)")
      ->capture_default_str();
  app->add_option("--base-flip-crease-share", args->options.base_flips.max_crease_share,
                  "base flips: keep a base edge whose curve runs along input creases for more than this share "
                  "of its length (0: no test)")
      ->capture_default_str();
  add_base_split_options(app, args->options.base_split);
  app->add_option("--base-relocate", args->base_relocate,
                  "relocate base vertices after the flips (off by default), optimising the fan's smallest face "
                  "quality, its largest patch area, or the patches' distance to their base planes")
      ->check(CLI::IsMember({"quality", "area", "plane"}));
  app->add_option("--base-relocate-rounds", args->options.base_relocate.max_rounds,
                  "base relocation: rounds over independent base vertices")
      ->capture_default_str();
  app->add_option("--base-relocate-fit-growth", args->options.base_relocate.max_fit_growth,
                  "base relocation: refuse a move that fits the fan's input vertices worse by more than this "
                  "factor (0: no test)")
      ->capture_default_str();
  app->add_flag("--resolve-folded", args->options.net.resolve_folded,
                "stage 4 re-solves a diamond with inverted pieces whenever that leaves fewer, even at a worse fit");
  app->add_option("--threads", args->options.threads, "threads (simplification heap builds, piercing, report)")->capture_default_str();
  app->add_option("--stage", args->stage, "stop after a stage: 'param' writes the base mesh to OUT and "
                                          "OUT-prefix parameterization pictures")
      ->check(CLI::IsMember({"param"}));
  app->add_option("--report", args->report, "write a JSON report to FILE");
  app->add_option("--max-input-vertices", args->max_input_vertices, "refuse larger inputs")->capture_default_str();
  commands.push_back({app, [args] { return run_remesh(*args); }});
}

}  // namespace nmc::cli
