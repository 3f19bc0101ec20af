// nmc metro — Metro-style distance between two meshes (Cignoni, Rocchini,
// Scopigno, CGF 1998): A→B, B→A and symmetric mean, RMS and max; the
// bounding-box diagonal of A; PSNR = 20·log10(diag(A) / symmetric RMS).
// Conventions are in nmc/remesh/metro.h.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "cli.h"
#include "nmc/remesh.h"

namespace nmc::cli {
namespace {

struct MetroArgs {
  std::string a, b, report;
  bool json = false;
  MetroOptions options;
};

nlohmann::json to_json(const OneWayDistance& d, double diag) {
  return {{"mean", d.mean}, {"rms", d.rms}, {"max", d.max}, {"samples", d.samples},
          {"mean_rel", d.mean / diag}, {"rms_rel", d.rms / diag}, {"max_rel", d.max / diag}};
}

// JSON has no infinity: a perfect match reports "psnr": "inf".
nlohmann::json psnr_json(double psnr) { return std::isinf(psnr) ? nlohmann::json("inf") : nlohmann::json(psnr); }

std::string psnr_text(double psnr) {
  if (std::isinf(psnr)) return "inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", psnr);
  return buf;
}

int run_metro(const MetroArgs& args) {
  const TriMesh a = value_or_throw(read_mesh(args.a), args.a);
  const TriMesh b = value_or_throw(read_mesh(args.b), args.b);
  const MetroResult r = metro(a, b, args.options);
  const double diag = r.diagonal_a;

  nlohmann::json j = {{"a", args.a},
                      {"b", args.b},
                      {"a_to_b", to_json(r.a_to_b, diag)},
                      {"b_to_a", to_json(r.b_to_a, diag)},
                      {"symmetric",
                       {{"mean", r.mean}, {"rms", r.rms}, {"hausdorff", r.hausdorff}, {"mean_rel", r.mean / diag},
                        {"rms_rel", r.rms / diag}, {"hausdorff_rel", r.hausdorff / diag}}},
                      {"diagonal_a", diag},
                      {"psnr", psnr_json(r.psnr)},
                      {"options",
                       {{"samples_per_face", args.options.samples_per_face},
                        {"min_samples", args.options.min_samples},
                        {"seed", args.options.seed}}}};
  if (!args.report.empty()) write_json_atomic(args.report, j);
  if (args.json) {
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  auto row = [&](const char* name, double mean, double rms, double max, size_t samples) {
    std::printf("%-10s %13.6e %13.6e %13.6e   %9.3e %9.3e %9.3e", name, mean, rms, max, mean / diag, rms / diag,
                max / diag);
    if (samples) std::printf(" %9zu", samples);
    std::printf("\n");
  };
  std::printf("%-10s %13s %13s %13s   %9s %9s %9s %9s\n", "", "mean", "rms", "max", "mean/d", "rms/d", "max/d",
              "samples");
  row("A->B", r.a_to_b.mean, r.a_to_b.rms, r.a_to_b.max, r.a_to_b.samples);
  row("B->A", r.b_to_a.mean, r.b_to_a.rms, r.b_to_a.max, r.b_to_a.samples);
  row("symmetric", r.mean, r.rms, r.hausdorff, 0);
  std::printf("diag(A)    %.9g\n", diag);
  std::printf("PSNR       %s dB\n", psnr_text(r.psnr).c_str());
  return kExitOk;
}

}  // namespace

void add_metro_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand(
      "metro", "Metro-style distance between two meshes: mean, RMS, max both ways, diag(A), PSNR");
  auto args = std::make_shared<MetroArgs>();
  app->add_option("A", args->a, "reference mesh (its bounding-box diagonal is the PSNR peak)")->required();
  app->add_option("B", args->b, "mesh to measure")->required();
  app->add_option("--samples-per-face", args->options.samples_per_face, "area samples per face, at least")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app->add_option("--min-samples", args->options.min_samples, "area samples per side, at least")
      ->capture_default_str();
  app->add_option("--seed", args->options.seed, "seed of the sample generator")->capture_default_str();
  app->add_option("--threads", args->options.threads, "query threads (0: all cores); results do not depend on it")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app->add_flag("--json", args->json, "print the result as JSON instead of a table");
  app->add_option("--report", args->report, "also write the JSON result to FILE");
  commands.push_back({app, [args] { return run_metro(*args); }});
}

}  // namespace nmc::cli
