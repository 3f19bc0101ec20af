// Validation of closed, consistently oriented 2-manifold triangle meshes and
// their topology (components, Euler characteristic, genus), on the index
// lists directly so that any input — including what a half-edge structure
// would refuse to build — gets a precise one-line diagnosis.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "nmc/remesh/mesh_io.h"

namespace nmc {
namespace {

struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// One directed use of an undirected edge {lo, hi} by a face.
struct EdgeUse {
  uint32_t lo, hi, face;
  uint8_t corner;    // the face's corner the half-edge starts at
  bool forward;      // true if the face traverses lo → hi
  bool operator<(const EdgeUse& o) const {
    return lo != o.lo ? lo < o.lo : hi != o.hi ? hi < o.hi : face < o.face;
  }
};

}  // namespace

Status validate_closed_manifold(const TriMesh& mesh, SurfaceTopology* topology) {
  SurfaceTopology local;
  SurfaceTopology& topo = topology ? *topology : local;
  topo = SurfaceTopology();
  const size_t nv = mesh.points.size(), nf = mesh.faces.size();
  topo.vertices = nv;
  topo.faces = nf;
  if (nf == 0) return NMC_FAILURE(kCorrupt, "mesh is empty");
  for (size_t v = 0; v < nv; ++v) {
    const Vec3& p = mesh.points[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return NMC_FAILURE(kCorrupt, "vertex %zu has a non-finite coordinate", v);
  }
  for (size_t f = 0; f < nf; ++f)
    for (uint32_t v : mesh.faces[f])
      if (v >= nv) return NMC_FAILURE(kCorrupt, "face %zu references vertex %u but the mesh has %zu vertices", f, v, nv);

  // Edge uses sorted by undirected edge: all uses of one edge are adjacent.
  std::vector<EdgeUse> uses;
  uses.reserve(3 * nf);
  for (size_t f = 0; f < nf; ++f) {
    const Face& t = mesh.faces[f];
    for (uint8_t k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      uses.push_back({std::min(a, b), std::max(a, b), static_cast<uint32_t>(f), k, a < b});
    }
  }
  std::sort(uses.begin(), uses.end());

  // Topology first (valid for any index lists), so it is reported on failure too.
  UnionFind components(nv);
  std::vector<bool> used(nv, false);
  for (const Face& t : mesh.faces) {
    for (uint32_t v : t) used[v] = true;
    components.unite(t[0], t[1]);
    components.unite(t[1], t[2]);
  }
  std::vector<int64_t> v_count(nv, 0), e_count(nv, 0), f_count(nv, 0);
  std::vector<uint32_t> first_face(nv, UINT32_MAX);
  for (size_t v = 0; v < nv; ++v)
    if (used[v]) ++v_count[components.find(static_cast<uint32_t>(v))];
  for (size_t f = 0; f < nf; ++f) {
    const uint32_t root = components.find(mesh.faces[f][0]);
    ++f_count[root];
    if (first_face[root] == UINT32_MAX) first_face[root] = static_cast<uint32_t>(f);
  }
  for (size_t i = 0; i < uses.size(); ++i) {
    if (i > 0 && uses[i].lo == uses[i - 1].lo && uses[i].hi == uses[i - 1].hi) continue;
    ++topo.edges;
    ++e_count[components.find(uses[i].lo)];
  }
  std::vector<uint32_t> roots;
  for (size_t v = 0; v < nv; ++v)
    if (first_face[v] != UINT32_MAX) roots.push_back(static_cast<uint32_t>(v));
  std::sort(roots.begin(), roots.end(), [&](uint32_t a, uint32_t b) { return first_face[a] < first_face[b]; });
  topo.components = roots.size();
  for (uint32_t r : roots) {
    const int64_t chi = v_count[r] - e_count[r] + f_count[r];
    // χ = 2 − 2g for a closed orientable surface.
    const int genus = static_cast<int>((2 - chi) / 2);
    topo.genus_per_component.push_back(genus);
    topo.genus += genus;
  }

  for (size_t f = 0; f < nf; ++f) {
    const Face& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] == t[(k + 1) % 3]) return NMC_FAILURE(kCorrupt, "face %zu repeats vertex %u", f, t[k]);
  }

  // Edges: exactly two uses, in opposite directions. Non-manifold edges are
  // reported before boundaries, boundaries before orientation.
  const EdgeUse* boundary = nullptr;
  const EdgeUse* misoriented = nullptr;
  for (size_t i = 0; i < uses.size();) {
    size_t j = i + 1;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
    if (j - i > 2)
      return NMC_FAILURE(kCorrupt, "non-manifold edge between vertices %u and %u", uses[i].lo, uses[i].hi);
    if (j - i == 1 && !boundary) boundary = &uses[i];
    if (j - i == 2 && uses[i].forward == uses[i + 1].forward && !misoriented) misoriented = &uses[i];
    i = j;
  }
  if (boundary)
    return NMC_FAILURE(kCorrupt, "boundary edge between vertices %u and %u (open surfaces are not supported yet)",
                       boundary->lo, boundary->hi);
  if (misoriented)
    return NMC_FAILURE(kCorrupt, "inconsistent orientation at edge between vertices %u and %u", misoriented->lo,
                       misoriented->hi);

  // Vertices: the faces around each must form one fan. Corners (face, k) at a
  // vertex are joined across every edge they share; more than one group at a
  // vertex means several fans meet there.
  UnionFind fans(3 * nf);
  for (size_t i = 0; i + 1 < uses.size(); i += 2) {
    const EdgeUse& a = uses[i];
    const EdgeUse& b = uses[i + 1];
    // Half-edge of a starts at corner a.corner and ends at corner a.corner+1;
    // b runs the other way, so a's start meets b's end and vice versa.
    const uint32_t a_start = 3 * a.face + a.corner, a_end = 3 * a.face + (a.corner + 1) % 3;
    const uint32_t b_start = 3 * b.face + b.corner, b_end = 3 * b.face + (b.corner + 1) % 3;
    fans.unite(a_start, b_end);
    fans.unite(a_end, b_start);
  }
  std::vector<uint32_t> fan_of_vertex(nv, UINT32_MAX);
  uint32_t non_manifold_vertex = UINT32_MAX;
  for (size_t c = 0; c < 3 * nf; ++c) {
    const uint32_t v = mesh.faces[c / 3][c % 3];
    const uint32_t fan = fans.find(static_cast<uint32_t>(c));
    if (fan_of_vertex[v] == UINT32_MAX) fan_of_vertex[v] = fan;
    else if (fan_of_vertex[v] != fan) non_manifold_vertex = std::min(non_manifold_vertex, v);
  }
  if (non_manifold_vertex != UINT32_MAX) return NMC_FAILURE(kCorrupt, "non-manifold vertex %u", non_manifold_vertex);
  for (size_t v = 0; v < nv; ++v)
    if (!used[v]) return NMC_FAILURE(kCorrupt, "vertex %zu is not used by any face", v);

  topo.closed_manifold = true;
  return Status::ok();
}

SurfaceTopology surface_topology(const TriMesh& mesh) {
  SurfaceTopology topo;
  (void)validate_closed_manifold(mesh, &topo);
  return topo;
}

}  // namespace nmc
