// nmc encode — remesh a closed mesh (or take an already remeshed normal mesh)
// and code it as a .nmc stream, optionally cut at a byte, bit-rate or PSNR target.
#include <iostream>

#include "cli.h"
#include "pipeline.h"

namespace nmc::cli {

void add_encode_command(CLI::App& root, Commands& commands) {
  struct Args {
    std::string in, out, report;
    EncodeMeshOptions o;
    size_t base_vertices = 0;
    std::vector<double> kappa;
    int base_bits = 14, planes = 16;
    double gamma = ZerotreeOptions().gamma_eighths / 8.0;  // γ (spec/04 §9)
    double tangential_weight = ZerotreeOptions().tangential_eighths / 8.0;       // τ_0 (spec/04 §2)
    double tangential_slope = ZerotreeOptions().tangential_slope_eighths / 8.0;  // τ_1
    bool no_tangential = false, no_rd = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand("encode", "remesh and encode a mesh into a .nmc file");
  app->add_option("IN", a->in, "input mesh (OBJ, OFF, PLY, STL), or a semi-regular mesh from nmc remesh")->required();
  app->add_option("OUT", a->out, "output .nmc file ('-' for standard output)")->required();
  app->add_option("--levels", a->o.levels, "quadrisection levels")->capture_default_str()->check(CLI::Range(0, 8));
  app->add_option("--base-vertices", a->base_vertices, "base mesh size (0: chosen from the input)")->capture_default_str();
  app->add_option("--base-search-steps", a->o.base_search.steps,
                  "with an automatic base: also try bases 2x, 4x, ... larger while the measured rate-distortion score improves, at most N more remeshes (0: the remesher's automatic base only)")
      ->capture_default_str()->check(CLI::Range(0, 8));
  app->add_option("--kappa", a->kappa, "aperture per level, comma separated (>= 1: accept every hit)")->delimiter(',');
  app->add_option("--tolerance", a->o.remesh.adaptive_tolerance,
                  "adaptive refinement: stop refining where the surface is within this distance, relative to the "
                  "bounding-box diagonal (0: uniform)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  add_finest_fit_options(app, a->o.remesh.finest_fit);
  add_area_cap_option(app, a->o.domain.area_cap);
  add_area_cap_retry_option(app, a->o.base_search.retry_area_cap);
  add_base_split_retry_option(app, a->o.base_search.retry_base_split);
  add_base_split_options(app, a->o.remesh.base_split);
  app->add_option("--base-bits", a->base_bits, "base position quantization bits")->capture_default_str()->check(CLI::Range(8, 24));
  app->add_option("--planes", a->planes, "coefficient bit-planes")->capture_default_str()->check(CLI::Range(1, 30));
  app->add_option("--gamma", a->gamma, "level weight exponent: level j is weighted 2^(-gamma*j)")->capture_default_str()->check(CLI::Range(0.0, 4.0));
  app->add_flag("--no-tangential", a->no_tangential, "drop the tangential components of non-normal vertices");
  app->add_option("--tangential-weight", a->tangential_weight,
                  "tangential components of level j get a step 2^(W + S*j) times the normal one: W (rounded to eighths)")
      ->capture_default_str()->check(CLI::Range(0.0, 8.0));
  app->add_option("--tangential-slope", a->tangential_slope, "S of --tangential-weight (rounded to eighths)")
      ->capture_default_str()->check(CLI::Range(0.0, 4.0));
  app->add_flag("--semi-regular", a->o.semi_regular, "the input is already a normal mesh in nmc's vertex order");
  app->add_flag("--no-rd-table", a->no_rd, "do not measure and store the rate-distortion table");
  auto* bytes = app->add_option("--bytes", a->o.target_bytes, "cut the stream to at most N bytes");
  auto* bpv = app->add_option("--bpv", a->o.target_bpv, "cut the stream to X bits per input vertex");
  auto* psnr = app->add_option("--psnr", a->o.target_psnr, "cut the stream where it reaches P dB against the input");
  bytes->excludes(bpv)->excludes(psnr);
  bpv->excludes(psnr);
  app->add_option("--report", a->report, "write a JSON report");
  app->add_option("--max-input-vertices", a->o.max_input_vertices, "refuse larger inputs")->capture_default_str();
  commands.push_back({app, [a] {
    a->o.domain.base_vertices = a->base_vertices;
    a->o.remesh.kappa = a->kappa;
    a->o.remesh.base_bits = a->base_bits;
    a->o.coder.planes = a->planes;
    a->o.coder.gamma_eighths = static_cast<int>(std::lround(a->gamma * 8));
    a->o.coder.code_tangential = !a->no_tangential;
    a->o.coder.tangential_eighths = static_cast<int>(std::lround(a->tangential_weight * 8));
    a->o.coder.tangential_slope_eighths = static_cast<int>(std::lround(a->tangential_slope * 8));
    a->o.rd_table = !a->no_rd;
    nlohmann::json info;
    const TriMesh input = load_closed_mesh(a->in, &info);
    StatusOr<EncodeMeshResult> r = encode_mesh(input, a->o);
    if (!r.is_ok()) check(r.status(), a->in);
    write_file_atomic(a->out, r->file);
    info.update(encode_report(*r, input.points.size()));
    for (const BaseCandidate& c : r->base_candidates)
      info["base_search"].push_back({{"requested", c.requested}, {"levels", c.levels}, {"base_vertices", c.base_vertices},
                                     {"area_cap", c.area_cap}, {"base_split", c.base_split}, {"ok", c.ok},
                                     {"full_psnr", c.full_psnr}, {"score", c.score}, {"seconds", c.seconds}, {"kept", c.kept}});
    if (!a->report.empty()) write_json_atomic(a->report, info);
    if (a->out != "-")
      std::cerr << "nmc encode: " << a->out << ": " << r->file.size() << " bytes, "
                << info["bits_per_input_vertex"].get<double>() << " bits per input vertex, "
                << info["base_vertices"].get<size_t>() << " base vertices, " << info["levels"].get<int>() << " levels\n";
    return kExitOk;
  }});
}

}  // namespace nmc::cli
