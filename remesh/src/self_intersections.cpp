// Self-intersection count through CGAL (nmc/remesh/self_intersections.h).
// CGAL stays in this file, manifold_self_intersections.cpp and metro.cpp.
#include "nmc/remesh/self_intersections.h"

#include "box_grid.h"
#include "manifold_self_intersections.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <numeric>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

namespace nmc {

namespace {

using FacePairs = std::vector<std::pair<uint32_t, uint32_t>>;

// The intersecting pairs among mesh.faces[subset] (CGAL's
// Polygon_mesh_processing::self_intersections on a Surface_mesh of just those
// faces, which keeps their shared vertices and edges), sorted. Faces that
// would make that Surface_mesh non-manifold are left out and counted in
// `refused`.
FacePairs pairs_among(const TriMesh& mesh, const std::vector<uint32_t>& subset, size_t& refused) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using SurfaceMesh = CGAL::Surface_mesh<K::Point_3>;
  using VertexIndex = SurfaceMesh::Vertex_index;
  using FaceIndex = SurfaceMesh::Face_index;
  SurfaceMesh sm;
  // A few faces of a large mesh (PairsNear) look their vertices up in a hash
  // map rather than clear a table of every vertex.
  const bool few = subset.size() * 24 < mesh.points.size();
  std::vector<VertexIndex> v(few ? 0 : mesh.points.size(), SurfaceMesh::null_vertex());
  std::unordered_map<uint32_t, VertexIndex> v_few;
  auto vertex = [&](uint32_t i) {
    VertexIndex& x = few ? v_few.emplace(i, SurfaceMesh::null_vertex()).first->second : v[i];
    if (x == SurfaceMesh::null_vertex()) {
      const Vec3& p = mesh.points[i];
      x = sm.add_vertex(K::Point_3(p.x, p.y, p.z));
    }
    return x;
  };
  std::vector<uint32_t> face_of;  // Surface_mesh face index -> mesh.faces index
  refused = 0;
  for (uint32_t f : subset) {
    const Face& F = mesh.faces[f];
    const FaceIndex fi = sm.add_face(vertex(F[0]), vertex(F[1]), vertex(F[2]));  // refused if non-manifold
    if (fi == SurfaceMesh::null_face()) {
      ++refused;
      continue;
    }
    if (face_of.size() <= fi.idx()) face_of.resize(fi.idx() + 1);
    face_of[fi.idx()] = f;
  }
  std::vector<std::pair<FaceIndex, FaceIndex>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(sm, std::back_inserter(pairs));
  FacePairs out;
  out.reserve(pairs.size());
  for (const auto& [a, b] : pairs) out.emplace_back(std::minmax(face_of[a.idx()], face_of[b.idx()]));
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<uint32_t> all_faces(const TriMesh& mesh) {
  std::vector<uint32_t> all(mesh.faces.size());
  std::iota(all.begin(), all.end(), 0u);
  return all;
}

}  // namespace

namespace detail {

FacePairs surface_mesh_self_intersections(const TriMesh& mesh) {
  size_t refused = 0;
  return pairs_among(mesh, all_faces(mesh), refused);
}

}  // namespace detail

FacePairs self_intersecting_face_pairs(const TriMesh& mesh, int threads) {
  if (detail::closed_oriented_manifold(mesh)) return detail::manifold_self_intersections(mesh, threads);
  return detail::surface_mesh_self_intersections(mesh);
}

size_t count_self_intersections(const TriMesh& mesh, int threads) {
  return self_intersecting_face_pairs(mesh, threads).size();
}

FacePairs self_intersecting_face_pairs_among(const TriMesh& mesh, const std::vector<uint32_t>& subset) {
  // All of them (PairsNear reaching past its cells): the whole mesh's test.
  if (subset.size() == mesh.faces.size()) return self_intersecting_face_pairs(mesh);
  size_t refused = 0;
  FacePairs pairs = pairs_among(mesh, subset, refused);
  if (refused == 0) return pairs;
  // A subset of a manifold may need a patch relinking Surface_mesh refuses:
  // then the whole mesh decides.
  std::vector<uint8_t> in(mesh.faces.size(), 0);
  for (uint32_t f : subset) in[f] = 1;
  FacePairs out;
  for (const auto& p : pairs_among(mesh, all_faces(mesh), refused))
    if (in[p.first] && in[p.second]) out.push_back(p);
  return out;
}

using detail::box_of;
using detail::BoxGrid;
using detail::cell_key;
using detail::visit_cells;

NewIntersections::NewIntersections(const TriMesh& before, const TriMesh& after) {
  std::vector<uint8_t> moved(before.points.size(), 0);
  for (size_t v = 0; v < before.points.size(); ++v) {
    const Vec3 &p = before.points[v], &q = after.points[v];
    moved[v] = p.x != q.x || p.y != q.y || p.z != q.z;
  }
  // Faces around a moved vertex, boxed over both positions.
  std::vector<uint8_t> in(before.faces.size(), 0);
  std::vector<BoundingBox> around;
  for (uint32_t f = 0; f < before.faces.size(); ++f) {
    const Face& F = before.faces[f];
    if (!(moved[F[0]] || moved[F[1]] || moved[F[2]])) continue;
    in[f] = 1;
    BoundingBox b = box_of(before, F);
    const BoundingBox c = box_of(after, F);
    for (int i = 0; i < 3; ++i) b.min[i] = std::min(b.min[i], c.min[i]), b.max[i] = std::max(b.max[i], c.max[i]);
    around.push_back(b);
  }
  if (around.empty()) return;
  // Closed boxes: two triangles that intersect have intersecting boxes. (The
  // hash of a cell may collide with another's: that only costs box tests.)
  const BoxGrid grid(std::move(around));
  for (uint32_t f = 0; f < before.faces.size(); ++f) {
    if (!in[f] && grid.meets(box_of(before, before.faces[f]))) in[f] = 1;
    if (in[f]) near_.push_back(f);
  }
  had_ = self_intersecting_face_pairs_among(before, near_);
}

PairsNear::PairsNear(const TriMesh& mesh, double cell, const std::vector<uint32_t>& focus, int margin)
    : mesh_(mesh), h_(cell > 0 ? cell : 1), manifold_(detail::closed_oriented_manifold(mesh)) {
  // Cells within `margin` of a focus face are covered; a face is indexed if it
  // lies in one. A face narrower than a cell lies in the cells next to its
  // first corner's, so that cell's distance to the covered ones (at most
  // margin + 1) settles most faces with one look-up.
  std::unordered_set<uint64_t> near_covered;
  for (uint32_t f : focus) {
    const BoundingBox b = box_of(mesh, mesh.faces[f]);
    if (!visit_cells(b, h_, [&](uint64_t c) { covered_.insert(c); }, margin, 1e6) ||
        !visit_cells(b, h_, [&](uint64_t c) { near_covered.insert(c); }, margin + 1, 1e6))
      everywhere_ = true;
  }
  if (everywhere_) return;
  for (uint32_t f = 0; f < mesh.faces.size(); ++f) {
    const BoundingBox b = box_of(mesh, mesh.faces[f]);
    bool narrow = true;
    for (int i = 0; i < 3; ++i) narrow &= b.max[i] - b.min[i] < h_;
    if (narrow) {
      const Vec3& p = mesh.points[mesh.faces[f][0]];
      if (!near_covered.count(cell_key(int64_t(std::floor(p.x / h_)), int64_t(std::floor(p.y / h_)),
                                       int64_t(std::floor(p.z / h_)))))
        continue;
    }
    bool in = false;
    if (!visit_cells(b, h_, [&](uint64_t c) { in = in || covered_.count(c) > 0; })) in = true;
    if (!in) continue;
    if (!visit_cells(b, h_, [&](uint64_t c) { sorted_.emplace_back(c, f); })) wide_.push_back(f);
  }
  std::sort(sorted_.begin(), sorted_.end());
}

void PairsNear::moved(uint32_t f) {
  if (!visit_cells(box_of(mesh_, mesh_.faces[f]), h_, [&](uint64_t c) { added_[c].push_back(f); }))
    wide_.push_back(f);
}

// A face of a stretched region may span many cells: looking them up costs
// less than testing the whole mesh.
constexpr double kMaxQueryCells = 4096;

FacePairs PairsNear::pairs(const std::vector<uint32_t>& faces) const {
  // The faces in a cell one of `faces` lies in (a superset of those whose
  // box meets one of theirs), and `faces`.
  std::vector<uint32_t> near = wide_;
  bool few = true, inside = true;
  for (uint32_t g : faces) {
    near.push_back(g);
    few = few && visit_cells(box_of(mesh_, mesh_.faces[g]), h_, [&](uint64_t c) {
      for (auto it = std::lower_bound(sorted_.begin(), sorted_.end(), std::make_pair(c, uint32_t(0)));
           it != sorted_.end() && it->first == c; ++it)
        near.push_back(it->second);
      const auto it = added_.find(c);
      if (it != added_.end()) near.insert(near.end(), it->second.begin(), it->second.end());
      inside = inside && covered_.count(c) > 0;
    }, 0, kMaxQueryCells);
  }
  // A face wider than many cells, or one outside the covered cells: every face.
  if (!few || !inside || everywhere_) near = all_faces(mesh_);
  std::sort(near.begin(), near.end());
  near.erase(std::unique(near.begin(), near.end()), near.end());
  // On a closed oriented manifold each of `faces` is tested against the
  // others (the same decisions as the test of all of `near`).
  if (manifold_) return detail::manifold_pairs_with(mesh_, faces, near);
  std::vector<uint32_t> mine(faces);
  std::sort(mine.begin(), mine.end());
  FacePairs out;
  for (const auto& p : self_intersecting_face_pairs_among(mesh_, near))
    if (std::binary_search(mine.begin(), mine.end(), p.first) || std::binary_search(mine.begin(), mine.end(), p.second))
      out.push_back(p);
  return out;
}

FacePairs NewIntersections::fresh(const TriMesh& now) const {
  // Pairs among near_ with no face around a moved vertex are the same before
  // and now, and drop out here.
  const FacePairs pairs = self_intersecting_face_pairs_among(now, near_);
  FacePairs out;
  std::set_difference(pairs.begin(), pairs.end(), had_.begin(), had_.end(), std::back_inserter(out));
  return out;
}

}  // namespace nmc
