// Where the normal remesh's distance to its input comes from, per sample
// (Guskov et al., "Normal Meshes", SIGGRAPH 2000, §3 stages 3–7; issues 4 and
// 7). Not a test: a report tool. It remeshes with the CLI's defaults (nmc
// remesh), draws the metro samples of both surfaces (sample_surface, the
// report's sampling: area samples plus vertices), measures every sample's
// squared distance to the other surface (SurfaceDistance) and splits the sum:
//   - by output face (in->out: the output face closest to the input sample),
//     the worst 1 % / 10 % of faces by summed d²;
//   - the worst 1 % of samples;
//   - output faces by their non-normal corners (0..3), faces flipped against
//     the input and their 1-ring, faces over inverted pieces of the
//     parameterization the remesher pierced (the input triangle nearest the
//     sample has a piece of negative area after stages 3–5) and their 2-ring
//     in the input;
//   - by base patch (output face >> 2L) in bins of its surface area over the
//     median patch's;
//   - by the level its nearest corner was made on (B = base vertex);
//   - at spike tips: input faces with a corner of angle deficit > --sharp-deg
//     (default 90) and their 2-ring;
//   - near the densest cluster(s) of base vertices (where a genus > 0 base
//     crowds around the tunnels): within --near-radius of the cluster centre;
//   - by output-face category (a face may be in several):
//       NN     touches a non-normal vertex
//       FLIP   faces against the input at its centroid's closest point
//       FLIP1  shares a vertex with a FLIP face (FLIP included)
//       SI     in a self-intersecting pair of output faces
//       BASE   has a base vertex as corner
//       LONG   longest edge > 2x the median longest edge
//       CREASE the sample's input face has an edge with dihedral > 40 deg
//       WILD   a corner more than 0.75 |a - c| from the midpoint of the edge
//              it was made on (WILDNN: such a corner that is non-normal)
//       REST   none of NN, FLIP1, SI, LONG;
//   - by the face's RMS distance over its longest edge, and by its longest
//     edge over the median;
//   - the worst 5 % of base patches by summed d² against their share of the
//     input surface, and the patches of more than 3x the median area.
// A rough estimate of what balancing the patches' output densities to their
// error would give at the same output size (chord error ∝ area per face).
// Then the worst --worst samples each way: where they are, and what the
// output face there is (patch and its area ratio, corner levels and
// non-normal flags, longest edge, flipped) and how far the nearest output
// vertex is. --patches also lists the 8 worst patches each way and
// describes the named ones (flipped, self-intersecting, non-normal and wild
// faces, edge lengths).
//
//   bench_error_sources [--levels L] [--base-vertices N] [--worst K] [--near-radius r] [--area-cap c] [--sharp-deg d]
//                       [--kappa k0,k1,..] [--closest-midpoint] [--no-base-flips] [--base-relocate]
//                       [--patches f0,f1,..] [--no-reposition] [--no-curve-smoothing]
//                       [--base-split | --base-split-chord] mesh.off ...
// The base is the remesher's (improve_base): after the edge flips
// (--no-base-flips: without) and, with --base-relocate, the relocation;
// --base-split(-chord): with the base edge splits (base_split.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "../remesh/src/floater.h"
#include "../remesh/src/input_tree.h"
#include "../remesh/src/net_smoothing.h"
#include "../remesh/src/param_charts.h"
#include "../remesh/src/param_overlay.h"
#include "nmc/remesh.h"
#include "nmc/remesh/self_intersections.h"

using namespace nmc;

namespace {

struct Args {
  int levels = 4;
  size_t base_vertices = 0;
  size_t worst = 8;
  double near_radius = 0.05;  // relative to the diagonal
  double area_cap = 0;        // BaseDomainOptions::area_cap
  double sharp_deg = 90;      // angle deficit of a spike tip
  bool reposition = true, smooth_curves = true;  // stages 3 and 4 (NormalRemeshOptions::net)
  std::vector<double> kappa;                     // NormalRemeshOptions::kappa (empty: the default)
  bool closest_midpoint = false, base_flips = true, base_relocate = false;
  std::vector<uint32_t> patches;  // --patches: base faces to describe
  bool list_patches = false;
  int base_split = 0;  // 1: --base-split (area measure), 2: --base-split-chord
  std::vector<std::string> files;
};

// What the remesher pierces, per input triangle, from stages 3–4
// (smooth_net) and the stage-5 Floater solve on the remesher's own domain
// copy: whether it has a piece of negative or zero area in the parameter
// plane, and its stretch: its pieces' parameter area over the share of its
// patch's parameter area that its 3D area would get (1 = the patch's mean; a
// region of small stretch gets few output vertices per unit of surface).
struct ParamStats {
  std::vector<uint8_t> inverted;
  std::vector<double> stretch;
  // Output faces per unit of its surface over the output's mean (stretch
  // times the mean patch area over its patch's area): how densely uniform
  // refinement samples it.
  std::vector<double> density;
};

ParamStats param_stats(const TriMesh& input, const BaseDomain& domain, const NormalRemeshOptions& opt) {
  TriMesh base = domain.base;
  std::vector<uint32_t> b2i = domain.base_to_input;
  std::vector<BaryPoint> P = domain.input_param;
  detail::BaseCharts charts(domain.base);
  detail::put_base_at_corners(charts, b2i, P);
  detail::Overlay ov;
  detail::smooth_net(input, charts, base, b2i, P, opt.net, opt.threads, &ov);
  detail::put_base_at_corners(charts, b2i, P);
  detail::update_overlay(ov, P, opt.threads);
  for (auto& pa : ov.patches) detail::floater_solve(pa, detail::FloaterOptions(), nullptr);
  ParamStats st;
  st.inverted.assign(input.faces.size(), 0);
  std::vector<double> uv_area(input.faces.size(), 0), expected(input.faces.size(), 0), area3d(input.faces.size(), 0);
  double total3 = 0;
  for (const auto& pa : ov.patches) {
    double area3 = 0;
    for (const auto& T : pa.tris) area3 += 0.5 * norm(cross(pa.pos[T[1]] - pa.pos[T[0]], pa.pos[T[2]] - pa.pos[T[0]]));
    const double scale = std::sqrt(3.0) / 4 / std::max(area3, 1e-300);  // reference area per unit of surface
    for (size_t t = 0; t < pa.tris.size(); ++t) {
      const auto& T = pa.tris[t];
      const double a2 = detail::signed_area2(pa.uv[T[0]], pa.uv[T[1]], pa.uv[T[2]]);
      if (!(a2 > 0)) st.inverted[pa.tri_input[t]] = 1;
      uv_area[pa.tri_input[t]] += a2;
      const double a3 = 0.5 * norm(cross(pa.pos[T[1]] - pa.pos[T[0]], pa.pos[T[2]] - pa.pos[T[0]]));
      expected[pa.tri_input[t]] += scale * a3;
      area3d[pa.tri_input[t]] += a3;
    }
    total3 += area3;
  }
  const double mean_patch = total3 / double(ov.patches.size()), ref = std::sqrt(3.0) / 4;
  st.density.resize(input.faces.size());
  for (size_t t = 0; t < input.faces.size(); ++t)
    st.density[t] = area3d[t] > 0 ? uv_area[t] / ref / area3d[t] * mean_patch : 0;
  st.stretch.resize(input.faces.size());
  for (size_t t = 0; t < input.faces.size(); ++t) st.stretch[t] = expected[t] > 0 ? uv_area[t] / expected[t] : 0;
  return st;
}

// Grows a per-face mark by `rings` vertex rings.
std::vector<uint8_t> grow(const TriMesh& m, std::vector<uint8_t> mark, int rings) {
  for (int r = 0; r < rings; ++r) {
    std::vector<uint8_t> v(m.points.size(), 0);
    for (size_t f = 0; f < m.faces.size(); ++f)
      if (mark[f])
        for (uint32_t x : m.faces[f]) v[x] = 1;
    for (size_t f = 0; f < m.faces.size(); ++f)
      for (uint32_t x : m.faces[f]) mark[f] |= v[x];
  }
  return mark;
}

// Input faces with a corner whose angle deficit (2π minus the sum of its
// face angles) exceeds `deg`: spike and needle tips, which a parameterization
// squeezes into a tiny parameter area.
std::vector<uint8_t> sharp_faces(const TriMesh& m, double deg) {
  const std::vector<double> deficit = angle_deficits(m);
  std::vector<uint8_t> mark(m.faces.size(), 0);
  for (size_t t = 0; t < m.faces.size(); ++t)
    for (uint32_t v : m.faces[t]) mark[t] |= deficit[v] > deg * M_PI / 180;
  return mark;
}

// Barycentrics of p's projection on triangle (a, b, c).
std::array<double, 3> bary3(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 e1 = b - a, e2 = c - a, d = p - a;
  const double d11 = dot(e1, e1), d12 = dot(e1, e2), d22 = dot(e2, e2), den = d11 * d22 - d12 * d12;
  if (!(den > 0)) return {1, 0, 0};
  const double v = (d22 * dot(d, e1) - d12 * dot(d, e2)) / den, w = (d11 * dot(d, e2) - d12 * dot(d, e1)) / den;
  return {1 - v - w, v, w};
}

// Per input face: 1 if one of its edges has a dihedral angle above `deg`.
std::vector<uint8_t> crease_faces(const TriMesh& m, double deg) {
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> first;
  std::vector<uint8_t> c(m.faces.size(), 0);
  auto normal = [&](uint32_t t) {
    const Face& f = m.faces[t];
    const Vec3 n = cross(m.points[f[1]] - m.points[f[0]], m.points[f[2]] - m.points[f[0]]);
    return n / std::max(norm(n), 1e-300);
  };
  const double cmax = std::cos(deg * M_PI / 180);
  for (uint32_t t = 0; t < m.faces.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = m.faces[t][k], w = m.faces[t][(k + 1) % 3];
      const auto key = std::make_pair(std::min(u, w), std::max(u, w));
      const auto it = first.find(key);
      if (it == first.end()) first.emplace(key, t);
      else if (dot(normal(t), normal(it->second)) < cmax) c[t] = c[it->second] = 1;
    }
  return c;
}

// Output-face categories (bits of a mask; a face may be in several).
enum { NN, FLIP, FLIP1, SI, BASE, LONG, CREASE, WILD, WILDNN, REST, NCAT };
const char* const kCategory[NCAT] = {"NN", "FLIP", "FLIP1", "SI", "BASE", "LONG", "CREASE", "WILD", "WILDNN", "REST"};

struct Sample {
  double d2;
  uint32_t out_face;  // output face (sampled, or closest to the input sample)
  uint32_t in_face;   // input face (sampled... closest)
  int corner;         // output corner nearest the sample (0..2)
  Vec3 p;
};

// Shares (in %) of samples and of squared distance in `mask`.
struct Share {
  double n = 0, d2 = 0;
};

void print_share(const char* name, const Share& s, double n, double d2) {
  std::printf(" %s %.1f/%.1f", name, 100 * s.n / n, 100 * s.d2 / d2);
}

// d² by the output face's RMS distance over its own longest edge (the chord
// error of a sound face is small against its size; a face spanning the wrong
// way is not) and by its longest edge over the median.
void print_bins(const std::vector<double>& fd2, const std::vector<double>& fn, double n, double tot,
                const std::vector<double>& longest, double med_long) {
  const double rb[4] = {0.01, 0.03, 0.1, 1e300}, lb[4] = {1, 2, 4, 1e300};
  Share rel[4], len[4];
  for (size_t f = 0; f < longest.size(); ++f) {
    if (fn[f] == 0) continue;
    const double r = std::sqrt(fd2[f] / fn[f]) / std::max(longest[f], 1e-300), l = longest[f] / med_long;
    int i = 0, k = 0;
    while (r > rb[i]) ++i;
    while (l > lb[k]) ++k;
    rel[i].n += fn[f], rel[i].d2 += fd2[f];
    len[k].n += fn[f], len[k].d2 += fd2[f];
  }
  std::printf("    by face RMS / longest edge (<.01, <.03, <.1, >.1):");
  for (const Share& x : rel) print_share("", x, n, tot);
  std::printf(" | by longest edge / median (<1, <2, <4, >4):");
  for (const Share& x : len) print_share("", x, n, tot);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    if (s == "--levels" && i + 1 < argc) a.levels = std::atoi(argv[++i]);
    else if (s == "--base-vertices" && i + 1 < argc) a.base_vertices = size_t(std::atol(argv[++i]));
    else if (s == "--worst" && i + 1 < argc) a.worst = size_t(std::atol(argv[++i]));
    else if (s == "--near-radius" && i + 1 < argc) a.near_radius = std::atof(argv[++i]);
    else if (s == "--area-cap" && i + 1 < argc) a.area_cap = std::atof(argv[++i]);
    else if (s == "--sharp-deg" && i + 1 < argc) a.sharp_deg = std::atof(argv[++i]);
    else if (s == "--no-reposition") a.reposition = false;
    else if (s == "--no-curve-smoothing") a.smooth_curves = false;
    else if (s == "--closest-midpoint") a.closest_midpoint = true;
    else if (s == "--no-base-flips") a.base_flips = false;
    else if (s == "--base-relocate") a.base_relocate = true;
    else if ((s == "--kappa" || s == "--patches") && i + 1 < argc) {
      std::stringstream ss(argv[++i]);
      std::string item;
      while (std::getline(ss, item, ','))
        if (s == "--kappa") a.kappa.push_back(std::stod(item));
        else a.patches.push_back(uint32_t(std::stoul(item)));
      a.list_patches |= s == "--patches";
    } else if (s == "--base-split") a.base_split = 1;
    else if (s == "--base-split-chord") a.base_split = 2;
    else a.files.push_back(s);
  }
  for (const std::string& path : a.files) {
    auto in = read_mesh(path);
    if (!in.is_ok()) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), in.status().message().c_str());
      return 1;
    }
    const TriMesh& input = *in;
    NormalRemeshOptions opt;
    opt.levels = a.levels;
    opt.net.reposition = a.reposition;
    opt.net.smooth_curves = a.smooth_curves;
    if (!a.kappa.empty()) opt.kappa = a.kappa;
    opt.closest_midpoint = a.closest_midpoint;
    opt.base_flips.enabled = a.base_flips;
    opt.base_relocate.enabled = a.base_relocate;
    opt.base_split.enabled = a.base_split > 0;
    if (a.base_split == 2) opt.base_split.measure = BaseSplitOptions::Measure::kChord;
    BaseDomainOptions bo;
    bo.base_vertices = a.base_vertices;
    bo.threads = opt.threads;
    bo.area_cap = a.area_cap;
    auto dom = build_base_domain(input, bo);
    if (!dom.is_ok()) return 1;
    if (!improve_base(input, *dom, opt).is_ok()) return 1;
    auto rr = remesh_normal(input, *dom, opt);
    if (!rr.is_ok()) return 1;
    const NormalRemeshResult& r = *rr;
    const TriMesh out = r.finest_mesh();
    const int L = a.levels;
    const double diag = bounding_box(input.points).diagonal();
    const uint32_t V0 = uint32_t(r.mesh.base.points.size());
    const size_t nF = out.faces.size(), nB = r.mesh.base.faces.size();
    auto hh = build_hierarchy(r.mesh.base.faces, V0, L);
    if (!hh.is_ok()) return 1;
    auto level_of = [&](uint32_t v) {
      int j = 0;
      while (j <= L && v >= hh->levels[j].vertex_count) ++j;
      return j;  // 0 = base, j = made on level j-1 edges
    };

    const ParamStats ps = param_stats(input, *dom, opt);
    const std::vector<uint8_t>& inv_in = ps.inverted;
    const std::vector<uint8_t> inv_in2 = grow(input, inv_in, 2);
    const std::vector<uint8_t> sharp = sharp_faces(input, a.sharp_deg), sharp2 = grow(input, sharp, 2);
    std::printf("  input faces at a vertex with angle deficit > %g deg: %zu (with their 2-ring %zu)\n", a.sharp_deg,
                size_t(std::accumulate(sharp.begin(), sharp.end(), size_t(0))),
                size_t(std::accumulate(sharp2.begin(), sharp2.end(), size_t(0))));
    detail::InputTree in_tree(input), out_tree(out);
    SurfaceDistance in_dist(input), out_dist(out);

    // Per output face: flipped (count_flipped_faces' test), its 1-ring, non-normal corners.
    std::vector<uint8_t> flip(nF, 0);
    for (size_t i = 0; i < nF; ++i) {
      const Face& f = out.faces[i];
      const Vec3 &p = out.points[f[0]], &q = out.points[f[1]], &s = out.points[f[2]];
      const Face& g = input.faces[in_tree.closest_face((p + q + s) / 3.0)];
      const Vec3 ni = cross(input.points[g[1]] - input.points[g[0]], input.points[g[2]] - input.points[g[0]]);
      flip[i] = dot(ni, cross(q - p, s - p)) < 0;
    }
    const std::vector<uint8_t> flip1 = grow(out, flip, 1);
    std::vector<double> longest(nF);
    for (size_t i = 0; i < nF; ++i) {
      const Face& f = out.faces[i];
      longest[i] = std::max({norm(out.points[f[0]] - out.points[f[1]]), norm(out.points[f[1]] - out.points[f[2]]),
                             norm(out.points[f[2]] - out.points[f[0]])});
    }
    std::vector<double> sorted_long = longest;
    std::nth_element(sorted_long.begin(), sorted_long.begin() + nF / 2, sorted_long.end());
    const double med_long = sorted_long[nF / 2];
    std::vector<uint8_t> si(nF, 0);
    for (const auto& [f, g] : self_intersecting_face_pairs(out)) si[f] = si[g] = 1;
    const std::vector<uint8_t> crease = crease_faces(input, 40);
    // A vertex is wild if it lies farther than 0.75 |a - c| from the midpoint of its edge {a, c}.
    std::vector<uint8_t> wild(out.points.size(), 0);
    {
      size_t wn[2] = {0, 0}, cnt[2] = {0, 0};
      for (int j = 0; j < L; ++j) {
        const Level& lev = hh->levels[j];
        for (uint32_t e = 0; e < lev.edge_count(); ++e) {
          const uint32_t v = lev.vertex_count + e;
          const Vec3 p = out.points[lev.edges[e].a], q = out.points[lev.edges[e].c];
          wild[v] = norm(out.points[v] - (p + q) * 0.5) > 0.75 * norm(p - q);
          ++cnt[r.non_normal[v]];
          wn[r.non_normal[v]] += wild[v];
        }
      }
      std::printf("  wild vertices (> 0.75 |a-c| from the edge midpoint): normal %zu of %zu, non-normal %zu of %zu\n",
                  wn[0], cnt[0], wn[1], cnt[1]);
    }
    // Per output face: its categories but CREASE (that is the sample's input face).
    std::vector<uint32_t> cats(nF, 0);
    for (size_t i = 0; i < nF; ++i) {
      uint32_t m = 0;
      for (uint32_t v : out.faces[i]) {
        if (r.non_normal[v]) m |= 1u << NN;
        if (v < V0) m |= 1u << BASE;
        if (wild[v]) m |= 1u << WILD;
        if (wild[v] && r.non_normal[v]) m |= 1u << WILDNN;
      }
      if (flip[i]) m |= 1u << FLIP;
      if (flip1[i]) m |= 1u << FLIP1;
      if (si[i]) m |= 1u << SI;
      if (longest[i] > 2 * med_long) m |= 1u << LONG;
      if (!(m & ((1u << NN) | (1u << FLIP1) | (1u << SI) | (1u << LONG)))) m |= 1u << REST;
      cats[i] = m;
    }
    for (uint32_t pf : a.patches) {
      if (pf >= nB) continue;
      size_t fl = 0, sif = 0, nn = 0, wl = 0;
      double lmax = 0, lsum = 0;
      const size_t first = size_t(pf) << (2 * L), end = size_t(pf + 1) << (2 * L);
      for (size_t i = first; i < end; ++i) {
        fl += flip[i], sif += si[i], nn += (cats[i] >> NN) & 1, wl += (cats[i] >> WILD) & 1;
        lmax = std::max(lmax, longest[i]), lsum += longest[i];
      }
      std::printf("  patch %u: flipped %zu, self-int %zu, NN faces %zu, WILD faces %zu, longest edge max %.3g mean %.3g "
                  "(/diag)\n",
                  pf, fl, sif, nn, wl, lmax / diag, lsum / double(end - first) / diag);
    }
    // Patch areas on the input, binned by ratio to the median.
    std::vector<double> parea = base_face_surface_areas(input, *dom);
    parea.resize(nB, 0);
    std::vector<double> sorted = parea;
    std::sort(sorted.begin(), sorted.end());
    const double med_area = sorted[nB / 2];
    const double abins[5] = {1, 3, 10, 100, 1e300};
    auto area_bin = [&](uint32_t patch) {
      int k = 0;
      while (parea[patch] / med_area > abins[k]) ++k;
      return k;
    };
    // Base-vertex clusters: greedy densest within 0.04 of the diagonal.
    std::vector<Vec3> centres;
    {
      const auto& bp = r.mesh.base.points;
      std::vector<uint8_t> taken(V0, 0);
      for (int c = 0; c < 3; ++c) {
        uint32_t best = UINT32_MAX;
        int best_n = 0;
        for (uint32_t v = 0; v < V0; ++v) {
          if (taken[v]) continue;
          int n = 0;
          for (uint32_t w = 0; w < V0; ++w) n += !taken[w] && norm(bp[w] - bp[v]) < 0.04 * diag;
          if (n > best_n) best_n = n, best = v;
        }
        if (best == UINT32_MAX || best_n < 6) break;
        centres.push_back(bp[best]);
        int n = 0;
        for (uint32_t w = 0; w < V0; ++w)
          if (norm(bp[w] - bp[best]) < 0.08 * diag) taken[w] = 1, ++n;
        std::printf("  cluster %d: base vertex %u at (%.4g %.4g %.4g), %d base vertices within 0.04, %d within 0.08\n", c,
                    best, bp[best].x, bp[best].y, bp[best].z, best_n, n);
      }
    }
    auto near_cluster = [&](const Vec3& p) {
      for (const Vec3& c : centres)
        if (norm(p - c) < a.near_radius * diag) return true;
      return false;
    };

    std::printf("%s: V %zu base %u, L %d, output V %zu, non-normal %.2f%%, flipped %zu, inverted input triangles %zu\n",
                path.c_str(), input.points.size(), V0, L, out.points.size(),
                100.0 * double(r.non_normal_count) / double(out.points.size() - V0), r.flipped_faces,
                size_t(std::accumulate(inv_in.begin(), inv_in.end(), size_t(0))));
    std::printf("  per level non-normal:");
    for (size_t x : r.non_normal_per_level) std::printf(" %zu", x);
    std::printf(" (no_hit %zu, aperture %zu, fold %zu); self-intersecting faces %zu\n", r.no_hit,
                r.rejected_aperture, r.rejected_fold, size_t(std::accumulate(si.begin(), si.end(), size_t(0))));
    std::printf("  patch area / median patch area: max %.1f; patches per bin (<=1, 1-3, 3-10, 10-100, >100):", sorted.back() / med_area);
    {
      int cnt[5] = {};
      double ar[5] = {}, tot = 0;
      for (uint32_t f = 0; f < nB; ++f) ++cnt[area_bin(f)], ar[area_bin(f)] += parea[f], tot += parea[f];
      for (int k = 0; k < 5; ++k) std::printf(" %d (%.1f%% area)", cnt[k], 100 * ar[k] / tot);
      std::printf("\n");
    }

    const MetroOptions mo;
    for (int dir = 0; dir < 2; ++dir) {
      // dir 0: input samples -> output (A->B); dir 1: output samples -> input.
      const TriMesh& from = dir == 0 ? input : out;
      const std::vector<Vec3> pts = sample_surface(from, mo);
      std::vector<Sample> S(pts.size());
      const SurfaceDistance& to = dir == 0 ? out_dist : in_dist;
      for (size_t k = 0; k < pts.size(); ++k) {
        Sample& s = S[k];
        s.p = pts[k];
        s.d2 = to.squared_distance(pts[k]);
        s.out_face = out_tree.closest_face(dir == 0 ? out_dist.closest_point(pts[k]) : pts[k]);
        s.in_face = in_tree.closest_face(dir == 0 ? pts[k] : in_dist.closest_point(pts[k]));
        const Face& f = out.faces[s.out_face];
        const auto b = bary3(dir == 0 ? out_dist.closest_point(pts[k]) : pts[k], out.points[f[0]], out.points[f[1]],
                             out.points[f[2]]);
        s.corner = int(std::max_element(b.begin(), b.end()) - b.begin());
      }
      double tot = 0, n = double(S.size());
      for (const Sample& s : S) tot += s.d2;
      std::printf("  %s: %zu samples, rms_rel %.3e, max_rel %.3e\n", dir == 0 ? "in->out" : "out->in", S.size(),
                  std::sqrt(tot / n) / diag,
                  std::sqrt(std::max_element(S.begin(), S.end(), [](auto& x, auto& y) { return x.d2 < y.d2; })->d2) / diag);
      // Worst faces and samples.
      std::vector<double> fd2(nF, 0), fn(nF, 0);
      for (const Sample& s : S) fd2[s.out_face] += s.d2, fn[s.out_face] += 1;
      std::vector<uint32_t> order(nF);
      std::iota(order.begin(), order.end(), 0u);
      std::sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return fd2[x] > fd2[y]; });
      std::printf("    worst output faces (share of samples/d2 %%):");
      for (double q : {0.001, 0.01, 0.1}) {
        double d = 0, c = 0;
        for (size_t i = 0; i < size_t(q * double(nF)); ++i) d += fd2[order[i]], c += fn[order[i]];
        std::printf(" %.1f%% %.1f/%.1f", 100 * q, 100 * c / n, 100 * d / tot);
      }
      std::vector<double> all(S.size());
      for (size_t k = 0; k < S.size(); ++k) all[k] = S[k].d2;
      std::sort(all.begin(), all.end(), std::greater<double>());
      double w1 = 0;
      for (size_t k = 0; k < S.size() / 100; ++k) w1 += all[k];
      std::printf(" | worst 1%% samples %.1f%% d2\n", 100 * w1 / tot);
      // Chord error scales as the area per output face: d ≈ c/ρ, ρ a patch's
      // output faces per unit of surface (∝ 1/its area). With the same
      // number of output faces, Σ A·c²/ρ² is least for ρ ∝ c^(2/3): the RMS
      // an error-balanced allocation over the same patches would give
      // (adaptive refinement, or a base whose patch areas follow the error).
      std::vector<double> pn(nB, 0), pd2(nB, 0);
      for (const Sample& s : S) pn[s.out_face >> (2 * L)] += 1, pd2[s.out_face >> (2 * L)] += s.d2;
      {
        // The worst 5 % of patches by d², against their share of the input
        // surface; the patches of more than 3x the median area.
        std::vector<uint32_t> po(nB);
        std::iota(po.begin(), po.end(), 0u);
        std::sort(po.begin(), po.end(), [&](uint32_t x, uint32_t y) { return pd2[x] > pd2[y]; });
        const double area_total = std::accumulate(parea.begin(), parea.end(), 0.0);
        double d = 0, ai = 0;
        for (size_t i = 0; i < std::max<size_t>(1, nB / 20); ++i) d += pd2[po[i]], ai += parea[po[i]];
        std::printf("    worst 5%% patches: %.1f%% d2, %.1f%% input area", 100 * d / tot, 100 * ai / area_total);
        double bd = 0, ba = 0;
        size_t bn = 0;
        for (uint32_t f = 0; f < nB; ++f)
          if (parea[f] > 3 * med_area) bd += pd2[f], ba += parea[f], ++bn;
        std::printf(" | %zu patches > 3x median area: %.1f%% d2, %.1f%% input area\n", bn, 100 * bd / tot,
                    100 * ba / area_total);
        if (a.list_patches) {
          std::printf("    top patches (d2 %%, input area %%):");
          for (size_t i = 0; i < std::min<size_t>(8, nB); ++i)
            std::printf(" #%u %.1f/%.1f", po[i], 100 * pd2[po[i]] / tot, 100 * parea[po[i]] / area_total);
          std::printf("\n");
        }
      }
      {
        double budget = 0, norm_c = 0;
        std::vector<double> c2(nB, 0);
        for (uint32_t f = 0; f < nB; ++f) {
          if (pn[f] == 0 || !(parea[f] > 0)) continue;
          const double rho = 1 / parea[f];
          c2[f] = pd2[f] / pn[f] * rho * rho;
          budget += pn[f] * rho;
          norm_c += pn[f] * std::cbrt(c2[f]);
        }
        double mse = 0;
        for (uint32_t f = 0; f < nB; ++f) {
          if (pn[f] == 0 || !(c2[f] > 0)) continue;
          const double rho = budget / norm_c * std::cbrt(c2[f]);
          mse += pn[f] * c2[f] / (rho * rho);
        }
        std::printf("    chord-error estimate with patch densities balanced to the error (same output size): rms_rel %.3e\n",
                    std::sqrt(mse / n) / diag);
      }
      // Categories.
      Share nn[4], fl, fl1, iv, iv2, bins[5], lev[16], near, dens[5], str[5], sh, sh2, cat[NCAT];
      const double dbins[5] = {0.1, 0.3, 1, 3, 1e300};
      auto dbin = [&](double x) {
        int k = 0;
        while (x > dbins[k]) ++k;
        return k;
      };
      for (const Sample& s : S) {
        const Face& f = out.faces[s.out_face];
        int k = 0;
        for (uint32_t v : f) k += r.non_normal[v];
        auto add = [&](Share& x) { x.n += 1, x.d2 += s.d2; };
        add(nn[k]);
        if (flip[s.out_face]) add(fl);
        if (flip1[s.out_face]) add(fl1);
        if (inv_in[s.in_face]) add(iv);
        if (inv_in2[s.in_face]) add(iv2);
        add(bins[area_bin(s.out_face >> (2 * L))]);
        add(lev[std::min(level_of(f[s.corner]), 15)]);
        if (near_cluster(s.p)) add(near);
        add(dens[dbin(ps.density[s.in_face])]);
        if (sharp[s.in_face]) add(sh);
        if (sharp2[s.in_face]) add(sh2);
        add(str[dbin(ps.stretch[s.in_face])]);
        const uint32_t m = cats[s.out_face] | uint32_t(crease[s.in_face]) << CREASE;
        for (int c = 0; c < NCAT; ++c)
          if (m >> c & 1) add(cat[c]);
      }
      std::printf("    by output-face category (samples/d2 %%):");
      for (int c = 0; c < NCAT; ++c) print_share(kCategory[c], cat[c], n, tot);
      std::printf("\n");
      print_bins(fd2, fn, n, tot, longest, med_long);
      std::printf("    by non-normal corners (samples/d2 %%):");
      for (int k = 0; k < 4; ++k) print_share(std::to_string(k).c_str(), nn[k], n, tot);
      std::printf(" | flipped");
      print_share("", fl, n, tot);
      std::printf(", 1-ring");
      print_share("", fl1, n, tot);
      std::printf(" | over inverted pieces");
      print_share("", iv, n, tot);
      std::printf(", 2-ring");
      print_share("", iv2, n, tot);
      std::printf("\n    by patch area/median (<=1, 1-3, 3-10, 10-100, >100):");
      for (int k = 0; k < 5; ++k) print_share("", bins[k], n, tot);
      std::printf(" | by nearest corner's level (B, 0..L-1):");
      for (int k = 0; k <= L; ++k) print_share(k == 0 ? "B" : std::to_string(k - 1).c_str(), lev[k], n, tot);
      std::printf(" | within %.3g of a cluster", a.near_radius);
      print_share("", near, n, tot);
      std::printf("\n    by the input triangle's output density / stretch (<0.1, 0.1-0.3, 0.3-1, 1-3, >3):");
      for (int k = 0; k < 5; ++k) print_share("", dens[k], n, tot);
      std::printf(" /");
      for (int k = 0; k < 5; ++k) print_share("", str[k], n, tot);
      std::printf(" | at a spike tip");
      print_share("", sh, n, tot);
      std::printf(", 2-ring");
      print_share("", sh2, n, tot);
      std::printf("\n");
      // The worst samples, at most one per output face.
      std::vector<size_t> so(S.size());
      std::iota(so.begin(), so.end(), size_t(0));
      std::sort(so.begin(), so.end(), [&](size_t x, size_t y) { return S[x].d2 > S[y].d2; });
      std::vector<uint8_t> seen(nF, 0);
      size_t shown = 0;
      for (size_t k : so) {
        if (shown >= a.worst) break;
        const Sample& s = S[k];
        if (seen[s.out_face]) continue;
        seen[s.out_face] = 1;
        ++shown;
        const Face& f = out.faces[s.out_face];
        double vd = INFINITY;
        for (const Vec3& q : out.points) vd = std::min(vd, norm(q - s.p));
        const uint32_t patch = s.out_face >> (2 * L);
        std::printf("    d %.3e at (%.4g %.4g %.4g): out face %u patch %u (area %.2fx median), corners L%d%s L%d%s L%d%s, "
                    "longest edge %.2e, %s; input tri %u%s%s density %.3g stretch %.3g; nearest output vertex %.3e%s\n",
                    std::sqrt(s.d2) / diag, s.p.x, s.p.y, s.p.z, s.out_face, patch, parea[patch] / med_area,
                    level_of(f[0]) - 1, r.non_normal[f[0]] ? "nn" : "", level_of(f[1]) - 1, r.non_normal[f[1]] ? "nn" : "",
                    level_of(f[2]) - 1, r.non_normal[f[2]] ? "nn" : "", longest[s.out_face] / diag,
                    flip[s.out_face] ? "FLIPPED" : "not flipped", s.in_face, inv_in[s.in_face] ? " (inverted piece)" : "",
                    sharp[s.in_face] ? " (spike tip)" : "", ps.density[s.in_face], ps.stretch[s.in_face], vd / diag, near_cluster(s.p) ? ", near a cluster" : "");
      }
    }
  }
  return 0;
}
