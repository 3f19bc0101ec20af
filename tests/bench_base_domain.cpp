// Stage times are wall-clock (the machine may be shared); "cpu" is the
// process CPU time of build_base_domain.
// Measures stages 1–2 of the normal-mesh remesher (MAPS base domain, global
// parameterization, net of curves; Guskov et al., "Normal Meshes", SIGGRAPH
// 2000, §3) on mesh files or generated shapes. Not a test: a report tool.
//
//   bench_base_domain [--base N] [--dot D] [--quality Q] [--no-flip-check] [--no-relax]
//                     [--area-weight W] [--area-power P] [--area-cap C] [--repair ROUNDS] [--recheck|--no-recheck]
//                     [--id-ties|--no-id-ties] [--narrow] [--retry-charts N] [--lazy|--no-lazy] [--no-checks]
//                     [--refuse-base-flips] [--[no-]pass-unchartable] [--[no-]untangle] [--[no-]relax-folds] [--threads T]
//                     [--stall-flips] [--stall-flip-gain G] [--lag-relax L] [--fan-chart] [--harmonic-fan-chart]
//                     [--weighted-chart] [--keep-spike DEG]
//                     [--chart-memo 0|1|2] [--vis PREFIX] mesh.obj ...
// "target" is what the simplification aimed at (the automatic size as chosen),
// "deviation" the base's base_deviation. A base that stopped above its request prints the last pass's refusals by test.
// "area max/med" is the max/median input surface area carried by a base face
// (base_face_surface_areas).
//   bench_base_domain                       # generated shapes up to ~40k vertices
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/mesh_io.h"
#include "shapes.h"

using namespace nmc;

static BaseDomainOptions g_opt;

// FNV-1a over the base positions and every input vertex's (face, barycentrics):
// equal hashes mean bit-identical results (to compare speed-ups).
static uint64_t result_hash(const BaseDomain& r) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* p, size_t n) {
    for (size_t i = 0; i < n; ++i) h = (h ^ static_cast<const unsigned char*>(p)[i]) * 1099511628211ull;
  };
  for (const Vec3& p : r.base.points) mix(&p, sizeof p);
  for (const BaryPoint& q : r.input_param) mix(&q.face, sizeof q.face), mix(q.b, sizeof q.b);
  return h;
}

static int run(const std::string& name, const TriMesh& mesh, size_t base, const std::string& vis) {
  BaseDomainOptions opt = g_opt;
  opt.base_vertices = base;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  auto r = build_base_domain(mesh, opt);
  const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!r.is_ok()) {
    std::printf("%-14s FAILED: %s\n", name.c_str(), r.status().to_string().c_str());
    return 1;
  }
  const auto t1 = std::chrono::steady_clock::now();
  const ParamCheck c = check_parameterization(mesh, *r);
  const double check_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  std::printf("%-14s V=%-6zu base=%-4zu target=%-4zu deviation=%.3f levels=%-2d", name.c_str(), mesh.points.size(),
              r->base.points.size(), r->target_vertices, r->deviation, r->levels);
  for (const auto& [stage, s] : r->stage_seconds) std::printf(" %s=%.2fs", stage.c_str(), s);
  std::vector<double> areas = base_face_surface_areas(mesh, *r);
  std::sort(areas.begin(), areas.end());
  const double med = areas.empty() ? 0 : areas[areas.size() / 2];
  double sum = 0;
  for (double a : areas) sum += a;
  std::printf(" area max/med=%.1f p90/med=%.1f max/mean=%.1f", med > 0 ? areas.back() / med : 0.0,
              med > 0 ? areas[areas.size() * 9 / 10] / med : 0.0,
              sum > 0 ? areas.back() * double(areas.size()) / sum : 0.0);
  std::printf(" total=%.2fs (cpu %.2fs) check=%.2fs | outside=%zu flipped=%zu degenerate=%zu unchecked=%zu crossings=%zu "
              "curve_failures=%zu base_flipped=%zu min_q=%.3f euler=%d/%d stall_flips=%zu hash=%016llx\n",
              total, cpu, check_s, c.vertices_outside, c.flipped_triangles, c.degenerate_triangles, c.unchecked_triangles,
              c.crossing_curves, r->curve_failures, c.base_flipped_faces, c.min_base_quality, c.base_euler,
              c.input_euler, r->stall_flips, (unsigned long long)result_hash(*r));
  if (!r->stall_refusals.empty()) {  // why the request was not reached
    std::printf("  stalled, refusals in the last pass:");
    for (size_t i = 0; i < r->stall_refusals.size(); ++i)
      if (r->stall_refusals[i]) std::printf(" %s=%zu", BaseDomain::kRefusalNames[i], r->stall_refusals[i]);
    std::printf("\n");
  }
  if (!vis.empty()) {
    const Status s = write_parameterization_visualization(mesh, *r, vis + "_" + name);
    if (!s.is_ok()) std::printf("  visualization: %s\n", s.to_string().c_str());
  }
  return 0;
}

int main(int argc, char** argv) {
  size_t base = 0;
  std::string vis;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--base" && i + 1 < argc) base = std::strtoul(argv[++i], nullptr, 10);
    else if (a == "--vis" && i + 1 < argc) vis = argv[++i];
    else if (a == "--dot" && i + 1 < argc) g_opt.min_normal_dot = std::strtod(argv[++i], nullptr);
    else if (a == "--quality" && i + 1 < argc) g_opt.min_triangle_quality = std::strtod(argv[++i], nullptr);
    else if (a == "--no-flip-check") g_opt.refuse_flips = false;
    else if (a == "--no-relax") g_opt.max_relax_steps = 0;
    else if (a == "--area-weight" && i + 1 < argc) g_opt.area_weight = std::strtod(argv[++i], nullptr);
    else if (a == "--area-power" && i + 1 < argc) g_opt.area_power = std::strtod(argv[++i], nullptr);
    else if (a == "--area-cap" && i + 1 < argc) g_opt.area_cap = std::strtod(argv[++i], nullptr);
    else if (a == "--repair" && i + 1 < argc) g_opt.flip_repair_rounds = std::atoi(argv[++i]);
    else if (a == "--recheck") g_opt.recheck = true;
    else if (a == "--lazy") g_opt.lazy_legality = true;
    else if (a == "--no-lazy") g_opt.lazy_legality = false;
    else if (a == "--no-checks") g_opt.clean_fallback = 0;  // the run's own base, as it is
    else if (a == "--id-ties") g_opt.id_ties = true;
    else if (a == "--no-id-ties") g_opt.id_ties = false;
    else if (a == "--narrow") g_opt.wide_flip_check = false;
    else if (a == "--no-recheck") g_opt.recheck = false;
    else if (a == "--retry-charts" && i + 1 < argc) g_opt.retry_charts = std::atoi(argv[++i]);
    else if (a == "--refuse-base-flips") g_opt.refuse_base_flips = true;
    else if (a == "--pass-unchartable") g_opt.pass_unchartable = true;
    else if (a == "--no-pass-unchartable") g_opt.pass_unchartable = false;
    else if (a == "--untangle") g_opt.untangle_after_stall = true;
    else if (a == "--no-untangle") g_opt.untangle_after_stall = false;
    else if (a == "--relax-folds") g_opt.relax_folds_after_stall = true;
    else if (a == "--no-relax-folds") g_opt.relax_folds_after_stall = false;
    else if (a == "--stall-flips") g_opt.flip_after_stall = true;
    else if (a == "--stall-flip-gain" && i + 1 < argc) g_opt.stall_flip_min_gain = std::strtod(argv[++i], nullptr);
    else if (a == "--fan-chart") g_opt.fan_chart_after_stall = true;
    else if (a == "--harmonic-fan-chart") g_opt.harmonic_fan_chart_after_stall = true;
    else if (a == "--weighted-chart") g_opt.weighted_chart_after_stall = true;
    else if (a == "--keep-spike" && i + 1 < argc) g_opt.keep_spike_deficit_deg = std::strtod(argv[++i], nullptr);
    else if (a == "--lag-relax" && i + 1 < argc) g_opt.lag_relax = std::strtod(argv[++i], nullptr);
    else if (a == "--threads" && i + 1 < argc) g_opt.threads = std::atoi(argv[++i]);
    else if (a == "--chart-memo" && i + 1 < argc) g_opt.chart_memo = std::atoi(argv[++i]);
    else files.push_back(a);
  }
  int failures = 0;
  if (files.empty()) {
    failures += run("icosphere6", test::icosphere(6), base, vis);
    failures += run("bumpy6", test::bumpy_sphere(6), base, vis);
    failures += run("torus", test::torus(256, 96), base, vis);
    failures += run("slab3", test::genus_slab(3, 4), base, vis);
    failures += run("two_comp5", test::two_components(5), base, vis);
  }
  for (const std::string& f : files) {
    auto m = read_mesh(f);
    if (!m.is_ok()) {
      std::printf("%s: %s\n", f.c_str(), m.status().to_string().c_str());
      ++failures;
      continue;
    }
    const Status v = validate_closed_manifold(*m);
    if (!v.is_ok()) {
      std::printf("%s: %s\n", f.c_str(), v.to_string().c_str());
      ++failures;
      continue;
    }
    std::string name = f.substr(f.find_last_of('/') + 1);
    name = name.substr(0, name.find('.'));
    failures += run(name, *m, base, vis);
  }
  return failures ? 1 : 0;
}
