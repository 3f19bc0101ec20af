// Renumbering a base mesh (and the normal mesh built on it) into the order of
// the base-mesh traversal (spec/02-base-mesh.md §7), so that method 2 can code
// it without storing a permutation. The hierarchy's canonical numbering
// (spec/03 §2.1) follows the base's vertex and face order, so every finer
// vertex is mapped through the edge it was created on.
#include <unordered_map>

#include "base_connectivity.h"
#include "nmc/codec/base_mesh.h"
#include "nmc/codec/hierarchy.h"

namespace nmc {

namespace {

uint64_t edge_key(uint32_t a, uint32_t b) { return a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a; }

}  // namespace

Status reorder_base_for_coding(TriMesh* base, std::vector<Vec3>* finest_points, int levels) {
  const uint32_t V = static_cast<uint32_t>(base->points.size());
  if (V > base_traversal::kMaxTraversalVertices) return Status::ok();
  std::vector<base_traversal::Step> steps;
  std::vector<uint32_t> new_to_old;
  std::vector<Face> faces;
  if (!base_traversal::traverse(base->faces, V, &steps, &new_to_old, &faces)) return Status::ok();

  if (finest_points != nullptr && levels > 0) {
    NMC_ASSIGN_OR_RETURN(Hierarchy before, build_hierarchy(base->faces, V, levels));
    NMC_ASSIGN_OR_RETURN(Hierarchy after, build_hierarchy(faces, V, levels));
    if (finest_points->size() != before.finest().vertex_count)
      return NMC_FAILURE(kInvalidArgument, "%zu finest points but %d levels over this base need %u",
                         finest_points->size(), levels, before.finest().vertex_count);
    // map[old index] = new index, one level at a time.
    std::vector<uint32_t> map(V);
    for (uint32_t i = 0; i < V; ++i) map[new_to_old[i]] = i;
    for (int j = 0; j < levels; ++j) {
      const Level &lo = before.levels[j], &ln = after.levels[j];
      std::unordered_map<uint64_t, uint32_t> edge_of;
      edge_of.reserve(ln.edge_count());
      for (uint32_t e = 0; e < ln.edge_count(); ++e) edge_of.emplace(edge_key(ln.edges[e].a, ln.edges[e].c), e);
      map.resize(before.levels[j + 1].vertex_count);
      for (uint32_t e = 0; e < lo.edge_count(); ++e) {
        const auto it = edge_of.find(edge_key(map[lo.edges[e].a], map[lo.edges[e].c]));
        if (it == edge_of.end()) return NMC_FAILURE(kInvalidArgument, "base reorder: level %d edge %u has no image", j, e);
        map[lo.vertex_count + e] = ln.vertex_count + it->second;
      }
    }
    std::vector<Vec3> moved(finest_points->size());
    for (size_t i = 0; i < moved.size(); ++i) moved[map[i]] = (*finest_points)[i];
    *finest_points = std::move(moved);
  }
  std::vector<Vec3> points(V);
  for (uint32_t i = 0; i < V; ++i) points[i] = base->points[new_to_old[i]];
  base->points = std::move(points);
  base->faces = std::move(faces);
  return Status::ok();
}

}  // namespace nmc
