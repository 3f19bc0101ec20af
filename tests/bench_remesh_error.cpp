// Where the normal remesh's distance to its input comes from (Guskov et al.,
// "Normal Meshes", SIGGRAPH 2000, §3 stages 3–7; issue 4). Not a test: a report
// tool. For each mesh it remeshes with the CLI's defaults, samples both
// surfaces area-uniformly and splits the squared distance (the metro code's
// SurfaceDistance) by the output face each sample belongs to:
//   out->in: the output face sampled;  in->out: the output face closest to it.
// Categories (a face may be in several):
//   NN     touches a non-normal (parametric-midpoint) vertex
//   FLIP   faces against the input at its centroid's closest point (count_flipped_faces)
//   FLIP1  shares a vertex with a FLIP face (FLIP included)
//   SI     in a self-intersecting pair of output faces (CGAL PMP)
//   BASE   has a base vertex as corner
//   LONG   longest edge > 2x the median longest edge
//   CREASE the sample's closest input face has an edge with dihedral > 40 deg
//   REST   none of NN, FLIP1, SI, LONG
// then the worst 5 % of base patches (by summed d²) against their share of the
// input surface and of the output faces (undersampled patches), and the worst
// 1 % of samples.
//
//   bench_remesh_error [--levels L] [--kappa k0,k1,..] [--closest-midpoint] [--no-base-flips] [--base-relocate] [--patches f0,f1,..] mesh.off ...
// The base is the remesher's (improve_base in nmc/remesh/normal_remesh.h):
// after the edge flips (--no-base-flips: without) and, with --base-relocate,
// the base-vertex relocation.
// --patches also lists the 8 worst patches and describes the named ones
// (flipped, self-intersecting, non-normal and wild faces, edge lengths).
// WILD: a corner more than 0.75 |a - c| from the midpoint of the edge it was made on.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../remesh/src/input_tree.h"
#include "nmc/remesh.h"

using namespace nmc;

namespace {

std::vector<uint8_t> self_intersecting_faces(const TriMesh& mesh) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using SM = CGAL::Surface_mesh<K::Point_3>;
  SM sm;
  std::vector<SM::Vertex_index> v;
  for (const Vec3& p : mesh.points) v.push_back(sm.add_vertex(K::Point_3(p.x, p.y, p.z)));
  for (const Face& f : mesh.faces) sm.add_face(v[f[0]], v[f[1]], v[f[2]]);
  std::vector<std::pair<SM::Face_index, SM::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(sm, std::back_inserter(pairs));
  std::vector<uint8_t> si(mesh.faces.size(), 0);
  for (auto& p : pairs) si[size_t(p.first)] = si[size_t(p.second)] = 1;
  return si;
}

double tri_area(const TriMesh& m, const Face& f) {
  return 0.5 * norm(cross(m.points[f[1]] - m.points[f[0]], m.points[f[2]] - m.points[f[0]]));
}

// Area-uniform samples, about `n` in all, each with its face (systematic over the cumulative area).
void sample_faces(const TriMesh& m, size_t n, std::vector<Vec3>& pts, std::vector<uint32_t>& face) {
  double total = 0;
  for (const Face& f : m.faces) total += tri_area(m, f);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(0, 1);
  double acc = U(rng);
  for (uint32_t i = 0; i < m.faces.size(); ++i) {
    acc += tri_area(m, m.faces[i]) / total * double(n);
    for (; acc >= 1; acc -= 1) {
      double r1 = U(rng), r2 = U(rng);
      if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
      const Face& f = m.faces[i];
      pts.push_back(m.points[f[0]] + (m.points[f[1]] - m.points[f[0]]) * r1 + (m.points[f[2]] - m.points[f[0]]) * r2);
      face.push_back(i);
    }
  }
}

// Per input face: 1 if one of its edges has a dihedral angle above `deg`.
std::vector<uint8_t> crease_faces(const TriMesh& m, double deg) {
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> first;
  std::vector<uint8_t> c(m.faces.size(), 0);
  auto normal = [&](uint32_t t) {
    const Face& f = m.faces[t];
    Vec3 n = cross(m.points[f[1]] - m.points[f[0]], m.points[f[2]] - m.points[f[0]]);
    return n / std::max(norm(n), 1e-300);
  };
  const double cmax = std::cos(deg * M_PI / 180);
  for (uint32_t t = 0; t < m.faces.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = m.faces[t][k], b = m.faces[t][(k + 1) % 3];
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = first.find(key);
      if (it == first.end()) {
        first.emplace(key, t);
      } else if (dot(normal(t), normal(it->second)) < cmax) {
        c[t] = c[it->second] = 1;
      }
    }
  return c;
}

const char* g_patches = nullptr;  // --patches: comma-separated base faces to describe

enum { NN, FLIP, FLIP1, SI, BASE, LONG, CREASE, WILD, WILDNN, REST, NCAT };
const char* kNames[NCAT] = {"NN", "FLIP", "FLIP1", "SI", "BASE", "LONG", "CREASE", "WILD", "WILDNN", "REST"};

struct Split {
  double d2[NCAT] = {}, n[NCAT] = {};
  double total_d2 = 0, total_n = 0;
  std::vector<double> per_patch;
  std::vector<double> all;
  std::vector<double> face_d2, face_n;  // per output face
};

void add(Split& s, uint32_t cats, double d2, uint32_t patch, uint32_t face) {
  s.face_d2[face] += d2;
  s.face_n[face] += 1;
  for (int c = 0; c < NCAT; ++c)
    if (cats >> c & 1) s.d2[c] += d2, s.n[c] += 1;
  s.total_d2 += d2;
  s.total_n += 1;
  s.per_patch[patch] += d2;
  s.all.push_back(d2);
}

void print_split(const char* dir, const Split& s, double diag, const std::vector<double>& patch_in_area,
                 const std::vector<double>& patch_out_faces) {
  std::printf("  %-7s rms_rel %.3e |", dir, std::sqrt(s.total_d2 / s.total_n) / diag);
  for (int c = 0; c < NCAT; ++c)
    std::printf(" %s %.1f%%/%.1f%%", kNames[c], 100 * s.n[c] / s.total_n, 100 * s.d2[c] / s.total_d2);
  // Worst 5 % of patches.
  const size_t F = s.per_patch.size();
  std::vector<uint32_t> order(F);
  for (uint32_t f = 0; f < F; ++f) order[f] = f;
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return s.per_patch[a] > s.per_patch[b]; });
  double in_total = 0, out_total = 0;
  for (uint32_t f = 0; f < F; ++f) in_total += patch_in_area[f], out_total += patch_out_faces[f];
  const size_t top = std::max<size_t>(1, F / 20);
  double d = 0, ai = 0;
  for (size_t i = 0; i < top; ++i) d += s.per_patch[order[i]], ai += patch_in_area[order[i]];
  std::printf(" | worst 5%% patches: %.1f%% d2, %.1f%% input area", 100 * d / s.total_d2, 100 * ai / in_total);
  {
    std::vector<double> ar = patch_in_area;
    std::nth_element(ar.begin(), ar.begin() + F / 2, ar.end());
    const double med = ar[F / 2];
    double bd = 0, ba = 0;
    size_t bn = 0;
    for (uint32_t f = 0; f < F; ++f)
      if (patch_in_area[f] > 3 * med) bd += s.per_patch[f], ba += patch_in_area[f], ++bn;
    std::printf(" | %zu patches > 3x median area: %.1f%% d2, %.1f%% input area", bn, 100 * bd / s.total_d2,
                100 * ba / in_total);
  }
  if (g_patches) {
    std::printf("\n    top patches (d2 %%, input area %%):");
    for (size_t i = 0; i < std::min<size_t>(8, F); ++i)
      std::printf(" #%u %.1f/%.1f", order[i], 100 * s.per_patch[order[i]] / s.total_d2,
                  100 * patch_in_area[order[i]] / in_total);
    std::vector<double> ar = patch_in_area;
    std::sort(ar.begin(), ar.end());
    std::printf(" | area max/median %.1f\n   ", ar.back() / ar[F / 2]);
  }
  std::vector<double> all = s.all;
  std::sort(all.begin(), all.end(), std::greater<double>());
  double t = 0;
  for (size_t i = 0; i < std::max<size_t>(1, all.size() / 100); ++i) t += all[i];
  std::printf(" | worst 1%% samples: %.1f%% d2\n", 100 * t / s.total_d2);
}

// d2 by the face's RMS distance over its own longest edge (chord error of a
// sound face is small against its size; a face spanning the wrong way is not)
// and by its longest edge over the median.
void print_bins(const Split& s, const std::vector<double>& longest, double med_long) {
  const double rb[4] = {0.01, 0.03, 0.1, 1e300};
  const double lb[4] = {1, 2, 4, 1e300};
  double rd[4] = {}, rn[4] = {}, ld[4] = {}, ln[4] = {};
  for (size_t f = 0; f < longest.size(); ++f) {
    if (s.face_n[f] == 0) continue;
    const double rel = std::sqrt(s.face_d2[f] / s.face_n[f]) / std::max(longest[f], 1e-300);
    const double len = longest[f] / med_long;
    int i = 0, k = 0;
    while (rel > rb[i]) ++i;
    while (len > lb[k]) ++k;
    rd[i] += s.face_d2[f], rn[i] += s.face_n[f];
    ld[k] += s.face_d2[f], ln[k] += s.face_n[f];
  }
  std::printf("          rel<.01 %.1f%%/%.1f%% <.03 %.1f%%/%.1f%% <.1 %.1f%%/%.1f%% >.1 %.1f%%/%.1f%%", 100 * rn[0] / s.total_n,
              100 * rd[0] / s.total_d2, 100 * rn[1] / s.total_n, 100 * rd[1] / s.total_d2, 100 * rn[2] / s.total_n,
              100 * rd[2] / s.total_d2, 100 * rn[3] / s.total_n, 100 * rd[3] / s.total_d2);
  std::printf(" | len/med <1 %.1f%%/%.1f%% <2 %.1f%%/%.1f%% <4 %.1f%%/%.1f%% >4 %.1f%%/%.1f%%\n", 100 * ln[0] / s.total_n,
              100 * ld[0] / s.total_d2, 100 * ln[1] / s.total_n, 100 * ld[1] / s.total_d2, 100 * ln[2] / s.total_n,
              100 * ld[2] / s.total_d2, 100 * ln[3] / s.total_n, 100 * ld[3] / s.total_d2);
}

}  // namespace

int main(int argc, char** argv) {
  NormalRemeshOptions opt;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--levels" && i + 1 < argc) {
      opt.levels = std::atoi(argv[++i]);
    } else if (a == "--no-base-flips") {
      opt.base_flips.enabled = false;
    } else if (a == "--base-relocate") {
      opt.base_relocate.enabled = true;
    } else if (a == "--closest-midpoint") {
      opt.closest_midpoint = true;
    } else if (a == "--patches" && i + 1 < argc) {
      g_patches = argv[++i];
    } else if (a == "--kappa" && i + 1 < argc) {
      std::stringstream ss(argv[++i]);
      std::string item;
      while (std::getline(ss, item, ',')) opt.kappa.push_back(std::stod(item));
    } else {
      files.push_back(a);
    }
  }
  for (const std::string& path : files) {
    auto in = read_mesh(path);
    if (!in.is_ok()) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), in.status().message().c_str());
      return 1;
    }
    const TriMesh& input = *in;
    auto dom = build_base_domain(input, BaseDomainOptions());
    if (!dom.is_ok()) return 1;
    // The base the remesher uses: after the edge flips and the relocation (improve_base).
    if (!improve_base(input, *dom, opt).is_ok()) return 1;
    std::clock_t c0 = std::clock();
    auto rr = remesh_normal(input, *dom, opt);
    if (!rr.is_ok()) return 1;
    const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    const NormalRemeshResult& r = *rr;
    const TriMesh out = r.finest_mesh();
    const double diag = bounding_box(input.points).diagonal();
    const uint32_t V0 = uint32_t(r.mesh.base.points.size());
    const int L = opt.levels;
    const size_t nF = out.faces.size();

    detail::InputTree in_tree(input), out_tree(out);
    SurfaceDistance in_dist(input), out_dist(out);
    // Per output face categories.
    std::vector<uint8_t> flip(nF, 0), flip1(nF, 0);
    std::vector<uint8_t> vflip(out.points.size(), 0);
    for (size_t i = 0; i < nF; ++i) {
      const Face& f = out.faces[i];
      const Vec3 &a = out.points[f[0]], &b = out.points[f[1]], &c = out.points[f[2]];
      const Face& g = input.faces[in_tree.closest_face((a + b + c) / 3.0)];
      Vec3 ni = cross(input.points[g[1]] - input.points[g[0]], input.points[g[2]] - input.points[g[0]]);
      flip[i] = dot(ni, cross(b - a, c - a)) < 0;
      if (flip[i])
        for (uint32_t v : f) vflip[v] = 1;
    }
    for (size_t i = 0; i < nF; ++i)
      for (uint32_t v : out.faces[i]) flip1[i] |= vflip[v];
    const std::vector<uint8_t> si = self_intersecting_faces(out);
    const std::vector<uint8_t> crease = crease_faces(input, 40);
    std::vector<double> longest(nF);
    for (size_t i = 0; i < nF; ++i) {
      const Face& f = out.faces[i];
      longest[i] = std::max({norm(out.points[f[0]] - out.points[f[1]]), norm(out.points[f[1]] - out.points[f[2]]),
                             norm(out.points[f[2]] - out.points[f[0]])});
    }
    std::vector<double> sorted_long = longest;
    std::nth_element(sorted_long.begin(), sorted_long.begin() + nF / 2, sorted_long.end());
    const double med_long = sorted_long[nF / 2];
    // A vertex is wild if it lies farther than 0.75 |a - c| from its edge's midpoint.
    std::vector<uint8_t> wild(out.points.size(), 0);
    {
      auto hh = build_hierarchy(r.mesh.base.faces, V0, L);
      if (!hh.is_ok()) return 1;
      size_t wn[2] = {0, 0}, cnt[2] = {0, 0};
      for (int j = 0; j < L; ++j) {
        const Level& lev = hh->levels[j];
        for (uint32_t e = 0; e < lev.edge_count(); ++e) {
          const uint32_t v = lev.vertex_count + e;
          const Vec3 a = out.points[lev.edges[e].a], c = out.points[lev.edges[e].c];
          const double ratio = norm(out.points[v] - (a + c) * 0.5) / std::max(norm(a - c), 1e-300);
          wild[v] = ratio > 0.75;
          cnt[r.non_normal[v]]++;
          wn[r.non_normal[v]] += wild[v];
        }
      }
      std::printf("  wild vertices (> 0.75 |a-c| from the edge midpoint): normal %zu of %zu, non-normal %zu of %zu\n",
                  wn[0], cnt[0], wn[1], cnt[1]);
    }
    std::vector<uint32_t> cats(nF, 0);
    size_t nflip = 0, nsi = 0;
    for (size_t i = 0; i < nF; ++i) {
      uint32_t m = 0;
      for (uint32_t v : out.faces[i]) {
        if (r.non_normal[v]) m |= 1u << NN;
        if (v < V0) m |= 1u << BASE;
        if (wild[v]) m |= 1u << WILD;
        if (wild[v] && r.non_normal[v]) m |= 1u << WILDNN;
      }
      if (flip[i]) m |= 1u << FLIP, ++nflip;
      if (flip1[i]) m |= 1u << FLIP1;
      if (si[i]) m |= 1u << SI, ++nsi;
      if (longest[i] > 2 * med_long) m |= 1u << LONG;
      if (!(m & ((1u << NN) | (1u << FLIP1) | (1u << SI) | (1u << LONG)))) m |= 1u << REST;
      cats[i] = m;
    }
    // Patches: output faces descend from base face i >> 2L.
    const size_t nB = r.mesh.base.faces.size();
    std::vector<double> patch_in_area = base_face_surface_areas(input, *dom);
    patch_in_area.resize(nB, 0);
    std::vector<double> patch_out_faces(nB, 0);
    for (size_t i = 0; i < nF; ++i) patch_out_faces[i >> (2 * L)] += 1;

    if (g_patches) {
      std::stringstream ss(g_patches);
      std::string item;
      while (std::getline(ss, item, ',')) {
        const uint32_t pf = uint32_t(std::atoi(item.c_str()));
        if (pf >= nB) continue;
        size_t fl = 0, sif = 0, nn = 0, wl = 0;
        double lmax = 0, lsum = 0;
        for (size_t i = size_t(pf) << (2 * L); i < size_t(pf + 1) << (2 * L); ++i) {
          fl += flip[i], sif += si[i], nn += (cats[i] >> NN) & 1, wl += (cats[i] >> WILD) & 1;
          lmax = std::max(lmax, longest[i]), lsum += longest[i];
        }
        std::printf("    patch %u: flipped %zu, self-int %zu, NN faces %zu, WILD faces %zu, longest edge max %.3g mean %.3g (/diag)\n",
                    pf, fl, sif, nn, wl, lmax / diag, lsum / double(size_t(1) << (2 * L)) / diag);
      }
    }
    const size_t N = std::max<size_t>(200000, 10 * std::max(nF, input.faces.size()));
    Split oi, io;
    oi.per_patch.assign(nB, 0);
    io.per_patch.assign(nB, 0);
    for (Split* x : {&oi, &io}) x->face_d2.assign(nF, 0), x->face_n.assign(nF, 0);
    {
      std::vector<Vec3> pts;
      std::vector<uint32_t> fc;
      sample_faces(out, N, pts, fc);
      for (size_t k = 0; k < pts.size(); ++k) {
        uint32_t m = cats[fc[k]];
        if (crease[in_tree.closest_face(pts[k])]) m |= 1u << CREASE;
        add(oi, m, in_dist.squared_distance(pts[k]), fc[k] >> (2 * L), fc[k]);
      }
    }
    {
      std::vector<Vec3> pts;
      std::vector<uint32_t> fc;
      sample_faces(input, N, pts, fc);
      for (size_t k = 0; k < pts.size(); ++k) {
        const uint32_t of = out_tree.closest_face(pts[k]);
        uint32_t m = cats[of];
        if (crease[fc[k]]) m |= 1u << CREASE;
        add(io, m, out_dist.squared_distance(pts[k]), of >> (2 * L), of);
      }
    }
    std::printf("%s: V %zu base %u, L %d, non-normal %.2f%%, flipped %zu, self-int faces %zu, remesh cpu %.2f s\n",
                path.c_str(), input.points.size(), V0, L,
                100.0 * double(r.non_normal_count) / double(out.points.size() - V0), nflip, nsi, cpu);
    std::printf("  per level non-normal:");
    for (size_t j = 0; j < r.non_normal_per_level.size(); ++j) std::printf(" %zu", r.non_normal_per_level[j]);
    std::printf("  (no_hit %zu, aperture %zu, fold %zu)\n", r.no_hit, r.rejected_aperture, r.rejected_fold);
    std::printf("  columns: category sample-share/d2-share\n");
    print_split("out->in", oi, diag, patch_in_area, patch_out_faces);
    print_bins(oi, longest, med_long);
    print_split("in->out", io, diag, patch_in_area, patch_out_faces);
    print_bins(io, longest, med_long);
  }
  return 0;
}
