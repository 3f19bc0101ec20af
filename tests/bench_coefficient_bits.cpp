// Where the high-rate bits of a coded mesh go and what they buy (issue 7). Not a
// test: a report tool. Encodes one mesh at a fixed base and level count (the
// encoder's defaults otherwise), then for every plane end at or above --min-db:
//   * the PSNR against the input (benchmark metro: 10 samples per face, 200000
//     per side) of the decoder's plane-end mesh at full depth;
//   * for each level j, the PSNR with level j's details replaced by their
//     full-precision values (all planes): the share of the error that level's
//     quantization causes at that rate;
//   * the bits the next plane spends, by level, symbol kind (spec/04 §4.2:
//     Sig_Lip, Sig_Child, Sign, Refine, Set_A, Set_B) and component class
//     (normal / tangential), as −log2 p of the adaptive contexts.
//
//   bench_coefficient_bits --base B --levels L [--gamma G] [--tangential-weight W]
//       [--tangential-slope S] [--min-db D] mesh.off
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "../codec/src/zerotree_encoder_internal.h"
#include "nmc/codec/base_mesh.h"
#include "nmc/codec/decoder.h"
#include "nmc/codec/encoder.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/codec/transform.h"
#include "nmc/remesh.h"

using namespace nmc;

namespace {

const char* const kKindNames[6] = {"Sig_Lip", "Sig_Child", "Sign", "Refine", "Set_A", "Set_B"};

// Bits (−log2 p) per plane, level, kind and component class.
struct PlaneLevelAccount : zt::SymbolObserver {
  std::vector<uint64_t> offsets;  // level offsets within a component
  uint64_t per_comp = 0;
  double bits[32][16][6][2] = {};
  uint64_t count[32][16][6][2] = {};
  PlaneLevelAccount(uint32_t e0, int levels) {
    offsets.assign(1, 0);
    uint64_t c = e0;
    for (int j = 0; j < levels; ++j) offsets.push_back(offsets.back() + c), c *= 4;
    per_comp = offsets.back();
  }
  void symbol(zt::Kind kind, uint32_t gid, uint32_t prob0, int bit, int plane) override {
    const uint64_t comp = gid / per_comp, id = gid - comp * per_comp;
    int j = 0;
    while (j + 2 < int(offsets.size()) && id >= offsets[j + 1]) ++j;
    const double p = bit ? 1.0 - prob0 / 65536.0 : prob0 / 65536.0;
    bits[plane][j][kind][comp > 0] += -std::log2(p);
    count[plane][j][kind][comp > 0] += 1;
  }
};

double arg_double(int argc, char** argv, const char* name, double def) {
  for (int i = 1; i + 1 < argc; ++i)
    if (!std::strcmp(argv[i], name)) return std::atof(argv[i + 1]);
  return def;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_coefficient_bits --base B --levels L [--gamma G] [--tangential-weight W] "
                         "[--tangential-slope S] [--min-db D] mesh.off\n");
    return 2;
  }
  const std::string path = argv[argc - 1];
  StatusOr<TriMesh> input = read_mesh(path);
  if (!input.is_ok()) {
    std::fprintf(stderr, "bench_coefficient_bits: %s\n", input.status().message().c_str());
    return 1;
  }
  EncodeMeshOptions o;
  o.domain.base_vertices = static_cast<size_t>(arg_double(argc, argv, "--base", 0));
  o.levels = static_cast<int>(arg_double(argc, argv, "--levels", 4));
  o.coder.gamma_eighths = static_cast<int>(std::lround(8 * arg_double(argc, argv, "--gamma", 0.5)));
  o.coder.tangential_eighths = static_cast<int>(std::lround(8 * arg_double(argc, argv, "--tangential-weight", 0)));
  o.coder.tangential_slope_eighths =
      static_cast<int>(std::lround(8 * arg_double(argc, argv, "--tangential-slope", 1)));
  o.base_search.steps = 0;
  const double min_db = arg_double(argc, argv, "--min-db", 60);
  StatusOr<EncodeMeshResult> r = encode_mesh(*input, o);
  if (!r.is_ok()) {
    std::fprintf(stderr, "bench_coefficient_bits: %s\n", r.status().message().c_str());
    return 1;
  }
  const EncodedStream& s = r->stream;
  const PositionGrid grid = position_grid(s.header);
  StatusOr<TriMesh> base = decode_base_mesh(s.base_chunk.data(), s.base_chunk.size(), grid, DecodeLimits());
  if (!base.is_ok()) return 1;
  const int levels = r->levels;
  StatusOr<Hierarchy> h = build_hierarchy(base->faces, static_cast<uint32_t>(base->points.size()), levels);
  if (!h.is_ok()) return 1;
  const uint32_t e0 = h->base().edge_count();
  const CoderParams& params = s.coefficients.params;
  const int P = static_cast<int>(s.coefficients.planes.size());
  PlaneLevelAccount acc(e0, levels);
  StatusOr<EncodedCoefficients> again = zt::encode_quantized_with(
      e0, levels, s.quantized, params, params.top_plane + 1 - params.plane_count, zt::ContextConfig(), &acc);
  if (!again.is_ok() || again->planes.size() < size_t(P) || again->planes[0] != s.coefficients.planes[0]) {
    std::fprintf(stderr, "bench_coefficient_bits: the re-coded planes differ from the stream's\n");
    return 1;
  }
  {  // Context-model variants (zerotree_scan.h ContextConfig): coefficient bytes up
     // to each plane end against the normative model's, planes from the first
     // whose file reaches 2 bpv.
    struct Variant {
      const char* name;
      void (*mutate)(zt::ContextConfig&);
    };
    const Variant variants[] = {
        {"+ parent significant", [](zt::ContextConfig& c) { c.parent = true; }},
        {"+ level (cap 3)", [](zt::ContextConfig& c) { c.level_cap = 3; }},
        {"+ level (cap 1)", [](zt::ContextConfig& c) { c.level_cap = 1; }},
        {"+ refine level (cap 3)", [](zt::ContextConfig& c) { c.refine_level_cap = 3; }},
        {"+ refine first", [](zt::ContextConfig& c) { c.refine_first = true; }},
        {"+ sign siblings", [](zt::ContextConfig& c) { c.sign_siblings = true; }},
        {"+ cross sign", [](zt::ContextConfig& c) { c.cross_sign = true; }},
        {"+ cross set B", [](zt::ContextConfig& c) { c.cross_set_b = true; }},
        {"- sign parent", [](zt::ContextConfig& c) { c.sign_parent = false; }},
    };
    const int min_plane = params.top_plane + 1 - params.plane_count;
    std::printf("context variants, coefficient bytes to each plane end relative to the normative model:\n%-24s",
                "plane:");
    for (int k = 0; k < P; ++k) std::printf(" %6d", params.top_plane - k);
    std::printf("\n");
    for (const Variant& var : variants) {
      zt::ContextConfig cfg;
      var.mutate(cfg);
      StatusOr<EncodedCoefficients> e = zt::encode_quantized_with(e0, levels, s.quantized, params, min_plane, cfg);
      if (!e.is_ok()) return 1;
      std::printf("%-24s", var.name);
      uint64_t a = 0, b = 0;
      for (int k = 0; k < P; ++k) {
        a += e->planes[k].size(), b += again->planes[k].size();
        std::printf(" %+5.1f%%", 100.0 * (double(a) / double(b) - 1));
      }
      std::printf("\n");
    }
  }
  MeshReference ref(*input, MetroOptions());
  const std::vector<uint64_t> ends = plane_end_offsets(s);
  std::vector<std::vector<Vec3>> exact;
  {
    CoderParams all = params;
    all.plane_count = static_cast<uint8_t>(params.top_plane + 1);
    reconstruct_quantized(all, s.quantized, all.plane_count, exact);
  }
  const double v = static_cast<double>(input->points.size());
  const double out_v = static_cast<double>(r->output_vertices);
  std::printf("%s: %zu input vertices, base %zu, %d levels, %zu output vertices (%.1fx), E0 %u, γ %d/8, τ %d/8 %d/8, "
              "%d planes (top %d)\n",
              path.c_str(), input->points.size(), r->base_vertices, levels, r->output_vertices, out_v / v, e0,
              params.gamma_eighths, params.tangential_eighths, params.tangential_slope_eighths, P, params.top_plane);
  auto psnr_of = [&](const std::vector<std::vector<Vec3>>& details, int planes) {
    const std::vector<Vec3> pts = refined_base_points(grid, s.base_q, s.base_refinement,
                                                      refinement_bits_known(s.base_refinement, planes, P));
    TriMesh m{synthesize(pts, details, *h, levels), h->levels[levels].faces};
    return ref.measure(m).psnr;
  };
  for (int k = 1; k <= P; ++k) {
    std::vector<std::vector<Vec3>> d;
    reconstruct_quantized(params, s.quantized, k, d);
    const double psnr = psnr_of(d, k);
    const int plane = params.top_plane + 1 - k;  // the last plane decoded
    std::printf("\nplane %d end: %.2f bpv, %.2f dB", plane, 8.0 * double(ends[k - 1]) / v, psnr);
    if (psnr < min_db) {
      std::printf("\n");
      continue;
    }
    std::printf("; level j exact:");
    for (int j = 0; j < levels; ++j) {
      std::vector<std::vector<Vec3>> m = d;
      m[j] = exact[j];
      std::printf(" L%d %+.2f", j, psnr_of(m, k) - psnr);
    }
    std::printf(" dB; all exact %+.2f dB\n", psnr_of(exact, k) - psnr);
    if (k == P) break;
    const int next = plane - 1;
    double total = 0;
    for (int j = 0; j < levels; ++j)
      for (int kind = 0; kind < 6; ++kind) total += acc.bits[next][j][kind][0] + acc.bits[next][j][kind][1];
    std::printf("  next plane %d: %.1f kbit, %.3f bit per output vertex; by level, kind (normal | tangential), "
                "kbit (bit/sym):\n",
                next, total / 1e3, total / out_v);
    {  // shares of the plane's bits
      std::printf("    shares: levels");
      for (int j = 0; j < levels; ++j) {
        double b = 0;
        for (int kind = 0; kind < 6; ++kind) b += acc.bits[next][j][kind][0] + acc.bits[next][j][kind][1];
        std::printf(" L%d %.1f%%", j, 100 * b / total);
      }
      std::printf("; kinds");
      double tan = 0;
      for (int kind = 0; kind < 6; ++kind) {
        double b = 0;
        for (int j = 0; j < levels; ++j) b += acc.bits[next][j][kind][0] + acc.bits[next][j][kind][1];
        for (int j = 0; j < levels; ++j) tan += acc.bits[next][j][kind][1];
        std::printf(" %s %.1f%%", kKindNames[kind], 100 * b / total);
      }
      std::printf("; tangential %.1f%%\n", 100 * tan / total);
    }
    for (int j = 0; j < levels; ++j) {
      std::printf("    L%d", j);
      for (int kind = 0; kind < 6; ++kind) {
        const double bn = acc.bits[next][j][kind][0], bt = acc.bits[next][j][kind][1];
        const uint64_t nn = acc.count[next][j][kind][0], nt = acc.count[next][j][kind][1];
        if (nn + nt == 0) continue;
        std::printf("  %s %.1f(%.2f)|%.1f(%.2f)", kKindNames[kind], bn / 1e3, nn ? bn / nn : 0.0, bt / 1e3,
                    nt ? bt / nt : 0.0);
      }
      std::printf("\n");
    }
  }
  return 0;
}
