// Where a normal mesh's self-intersecting face pairs come from, and what the
// whole-mesh test costs (issue 4; nmc/remesh/self_intersections.h). Not a
// test: a report tool.
//   bench_self_intersections [--input IN] [--repeats N] [--manifold-only] MESH...
// For every MESH: the pairs by the manifold path on 1 thread, CGAL's
// Surface_mesh path and the manifold path on 2 threads (equal, and their CPU
// and wall seconds, best of N; --manifold-only: the first alone). With
// --input (MESH is then `nmc remesh IN MESH`'s output, a base quadrisected L
// times in the hierarchy's face order, child faces 4f..4f+3 of face f), each
// pair is classed by
//   - where its faces are on the finest level: sharing an edge, a corner, or
//     the corners' ring distance (1, 2, 3–4, more: "distant", two sheets);
//   - flips: a face of the pair faces against the input (count_flipped_faces'
//     test), else shares a corner with such a face, else none near;
//   - the coarsest level whose ancestors of the two faces intersect already
//     (the parents on level L−1, and so on; "same" where they are one face or
//     share a corner, "none" where no ancestors intersect).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <string>
#include <vector>

#include "../remesh/src/finest_untangle.h"
#include "../remesh/src/input_tree.h"
#include "../remesh/src/manifold_self_intersections.h"
#include "nmc/remesh/mesh_io.h"
#include "nmc/remesh/self_intersections.h"

using namespace nmc;
using Pairs = std::vector<std::pair<uint32_t, uint32_t>>;

namespace {

double cpu_now() { return double(std::clock()) / CLOCKS_PER_SEC; }
double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <typename F>
Pairs timed(const char* what, int repeats, F f) {
  Pairs out;
  double best_cpu = 1e30, best_wall = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const double c0 = cpu_now(), w0 = wall_now();
    out = f();
    best_cpu = std::min(best_cpu, cpu_now() - c0);
    best_wall = std::min(best_wall, wall_now() - w0);
  }
  std::printf("  %-22s %8zu pairs  %.3f s CPU  %.3f s wall\n", what, out.size(), best_cpu, best_wall);
  return out;
}

// The levels of a quadrisected mesh, finest last: level j−1's face k has the
// first corners of level j's faces 4k, 4k+1, 4k+2.
std::vector<TriMesh> levels_of(const TriMesh& finest) {
  std::vector<TriMesh> levels{finest};
  while (levels.back().faces.size() % 4 == 0 && levels.back().faces.size() >= 16) {
    const TriMesh& m = levels.back();
    TriMesh p;
    p.points = m.points;
    for (size_t k = 0; k < m.faces.size() / 4; ++k)
      p.faces.push_back({m.faces[4 * k][0], m.faces[4 * k + 1][0], m.faces[4 * k + 2][0]});
    // The centre face of a quadrisection has the three edge vertices, all made
    // on the parent level: none of them may be a parent corner.
    uint32_t vmax = 0;
    for (const Face& F : p.faces) vmax = std::max({vmax, F[0], F[1], F[2]});
    bool ok = true;
    for (size_t k = 0; k < m.faces.size() / 4 && ok; ++k)
      for (uint32_t v : m.faces[4 * k + 3]) ok = ok && v > vmax;
    if (!ok) break;
    p.points.resize(vmax + 1);
    levels.push_back(std::move(p));
  }
  std::reverse(levels.begin(), levels.end());
  return levels;
}

// Vertex neighbours.
std::vector<std::vector<uint32_t>> neighbours(const TriMesh& m) {
  std::vector<std::vector<uint32_t>> n(m.points.size());
  for (const Face& F : m.faces)
    for (int i = 0; i < 3; ++i) n[F[i]].push_back(F[(i + 1) % 3]), n[F[(i + 1) % 3]].push_back(F[i]);
  for (auto& x : n) std::sort(x.begin(), x.end()), x.erase(std::unique(x.begin(), x.end()), x.end());
  return n;
}

// Ring distance between the corner sets of faces f and g, up to `cap` (cap + 1 past it).
int ring_distance(const TriMesh& m, const std::vector<std::vector<uint32_t>>& nb, uint32_t f, uint32_t g, int cap) {
  std::vector<uint32_t> frontier(m.faces[f].begin(), m.faces[f].end()), seen = frontier;
  auto is_target = [&](uint32_t v) { return v == m.faces[g][0] || v == m.faces[g][1] || v == m.faces[g][2]; };
  for (int d = 0; d <= cap; ++d) {
    for (uint32_t v : frontier)
      if (is_target(v)) return d;
    std::vector<uint32_t> next;
    for (uint32_t v : frontier)
      for (uint32_t u : nb[v])
        if (std::find(seen.begin(), seen.end(), u) == seen.end()) seen.push_back(u), next.push_back(u);
    frontier.swap(next);
  }
  return cap + 1;
}

bool share_corner(const Face& F, const Face& G) {
  for (uint32_t u : F)
    for (uint32_t v : G)
      if (u == v) return true;
  return false;
}

void classify(const TriMesh& input, const TriMesh& mesh, const Pairs& pairs) {
  const std::vector<TriMesh> levels = levels_of(mesh);
  const int L = int(levels.size()) - 1;
  std::vector<Pairs> level_pairs(levels.size());
  for (int l = 0; l < L; ++l) level_pairs[l] = self_intersecting_face_pairs(levels[l], 2);
  std::printf("  levels 0..%d, pairs per level:", L);
  for (int l = 0; l < L; ++l) std::printf(" %zu", level_pairs[l].size());
  std::printf(" %zu\n", pairs.size());
  const detail::InputTree tree(input);
  std::vector<uint8_t> against(mesh.faces.size());
  for (uint32_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& F = mesh.faces[f];
    against[f] = detail::faces_against_input(input, tree, mesh.points[F[0]], mesh.points[F[1]], mesh.points[F[2]]);
  }
  std::vector<uint8_t> beside(mesh.points.size(), 0);  // a corner of a face facing against the input
  for (uint32_t f = 0; f < mesh.faces.size(); ++f)
    if (against[f])
      for (uint32_t v : mesh.faces[f]) beside[v] = 1;
  const auto nb = neighbours(mesh);
  std::map<std::string, std::map<std::string, int>> table;  // where -> flips/ancestry -> count
  std::map<std::string, int> by_where, by_flip, by_ancestor;
  for (const auto& [f, g] : pairs) {
    if (f == g) {
      ++by_where["degenerate"];
      continue;
    }
    const Face &F = mesh.faces[f], &G = mesh.faces[g];
    int shared = 0;
    for (uint32_t u : F)
      for (uint32_t v : G) shared += u == v;
    std::string where;
    if (shared >= 2)
      where = "edge";
    else if (shared == 1)
      where = "corner";
    else {
      const int d = ring_distance(mesh, nb, f, g, 4);
      where = d == 1 ? "ring1" : d == 2 ? "ring2" : d <= 4 ? "ring3-4" : "distant";
    }
    std::string flip;
    if (against[f] || against[g])
      flip = "flipped";
    else {
      bool near = false;
      for (uint32_t v : F) near = near || beside[v];
      for (uint32_t v : G) near = near || beside[v];
      flip = near ? "beside" : "none";
    }
    // The coarsest level l < L whose ancestors intersect, counting down while they do.
    std::string anc = "none";
    uint32_t a = f, b = g;
    for (int l = L - 1; l >= 0; --l) {
      a >>= 2, b >>= 2;
      if (a == b || share_corner(levels[l].faces[a], levels[l].faces[b])) {
        if (anc == "none") anc = "same@" + std::to_string(l);
        break;
      }
      const auto p = std::minmax(a, b);
      if (!std::binary_search(level_pairs[l].begin(), level_pairs[l].end(), std::make_pair(p.first, p.second)))
        break;
      anc = "L" + std::to_string(l);
    }
    ++by_where[where], ++by_flip[flip], ++by_ancestor[anc];
    ++table[where][flip];
    ++table[where]["anc:" + anc];
  }
  auto print = [](const char* title, const std::map<std::string, int>& m) {
    std::printf("  %s:", title);
    for (const auto& [k, n] : m) std::printf(" %s %d", k.c_str(), n);
    std::printf("\n");
  };
  print("where", by_where);
  print("flips", by_flip);
  print("ancestors intersect", by_ancestor);
  for (const auto& [w, m] : table) {
    std::printf("    %-8s", w.c_str());
    for (const auto& [k, n] : m) std::printf(" %s %d", k.c_str(), n);
    std::printf("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string input_path;
  int repeats = 1;
  bool manifold_only = false;
  std::vector<std::string> meshes;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--input" && i + 1 < argc)
      input_path = argv[++i];
    else if (a == "--manifold-only")
      manifold_only = true;
    else if (a == "--repeats" && i + 1 < argc)
      repeats = std::max(1, std::atoi(argv[++i]));
    else
      meshes.push_back(a);
  }
  if (meshes.empty()) {
    std::fprintf(stderr, "usage: bench_self_intersections [--input IN] [--repeats N] MESH...\n");
    return 2;
  }
  TriMesh input;
  if (!input_path.empty()) {
    auto in = read_mesh(input_path);
    if (!in.is_ok()) return std::fprintf(stderr, "%s: %s\n", input_path.c_str(), in.status().message().c_str()), 1;
    input = *std::move(in);
  }
  int failed = 0;
  for (const std::string& path : meshes) {
    auto read = read_mesh(path);
    if (!read.is_ok()) return std::fprintf(stderr, "%s: %s\n", path.c_str(), read.status().message().c_str()), 1;
    const TriMesh mesh = *std::move(read);
    std::printf("%s: %zu vertices, %zu faces, closed oriented manifold %s\n", path.c_str(), mesh.points.size(),
                mesh.faces.size(), detail::closed_oriented_manifold(mesh) ? "yes" : "no");
    const Pairs one = timed("manifold, 1 thread", repeats, [&] { return self_intersecting_face_pairs(mesh, 1); });
    if (manifold_only) continue;
    const Pairs cgal = timed("Surface_mesh (CGAL)", repeats, [&] { return detail::surface_mesh_self_intersections(mesh); });
    const Pairs two = timed("manifold, 2 threads", repeats, [&] { return self_intersecting_face_pairs(mesh, 2); });
    const bool same = cgal == one && one == two;
    std::printf("  equal: %s\n", same ? "yes" : "NO");
    failed += !same;
    if (!input_path.empty()) classify(input, mesh, one);
  }
  return failed ? 1 : 0;
}
