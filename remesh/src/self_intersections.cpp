// Self-intersection count through CGAL (nmc/remesh/self_intersections.h).
// CGAL stays in this file and metro.cpp.
#include "nmc/remesh/self_intersections.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <numeric>
#include <unordered_map>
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
  std::vector<VertexIndex> v(mesh.points.size(), SurfaceMesh::null_vertex());
  auto vertex = [&](uint32_t i) {
    if (v[i] == SurfaceMesh::null_vertex()) {
      const Vec3& p = mesh.points[i];
      v[i] = sm.add_vertex(K::Point_3(p.x, p.y, p.z));
    }
    return v[i];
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

FacePairs self_intersecting_face_pairs(const TriMesh& mesh) {
  size_t refused = 0;
  return pairs_among(mesh, all_faces(mesh), refused);
}

size_t count_self_intersections(const TriMesh& mesh) { return self_intersecting_face_pairs(mesh).size(); }

FacePairs self_intersecting_face_pairs_among(const TriMesh& mesh, const std::vector<uint32_t>& subset) {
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

namespace {

BoundingBox box_of(const TriMesh& m, const Face& F) {
  BoundingBox b{m.points[F[0]], m.points[F[0]]};
  for (int k = 1; k < 3; ++k)
    for (int i = 0; i < 3; ++i) {
      b.min[i] = std::min(b.min[i], m.points[F[k]][i]);
      b.max[i] = std::max(b.max[i], m.points[F[k]][i]);
    }
  return b;
}

bool boxes_meet(const BoundingBox& a, const BoundingBox& b) {  // closed boxes
  for (int i = 0; i < 3; ++i)
    if (a.max[i] < b.min[i] || b.max[i] < a.min[i]) return false;
  return true;
}

// Which of `faces` meet one of `boxes`: a hash grid of the boxes, cells as
// wide as the widest box, so each box lies in at most 8 cells and a face
// small beside the cells looks in a few. (The moved faces are few and small:
// CGAL's box_intersection_d sorting every face's box cost more than the rest
// of the guard.)
class BoxGrid {
 public:
  explicit BoxGrid(std::vector<BoundingBox> boxes) : boxes_(std::move(boxes)) {
    for (const BoundingBox& b : boxes_)
      for (int i = 0; i < 3; ++i) h_ = std::max(h_, b.max[i] - b.min[i]);
    if (!(h_ > 0)) h_ = 1;
    for (uint32_t k = 0; k < boxes_.size(); ++k) visit(boxes_[k], [&](uint64_t c) { cells_[c].push_back(k); });
  }

  bool meets(const BoundingBox& b) const {
    bool found = false;
    const bool few_cells = visit(b, [&](uint64_t c) {
      if (found) return;
      const auto it = cells_.find(c);
      if (it == cells_.end()) return;
      for (uint32_t k : it->second)
        if (boxes_meet(b, boxes_[k])) {
          found = true;
          return;
        }
    });
    if (few_cells) return found;
    for (const BoundingBox& x : boxes_)  // a box wider than many cells
      if (boxes_meet(b, x)) return true;
    return false;
  }

 private:
  // Calls f on every cell b lies in, unless they are more than 64: false then.
  template <typename F>
  bool visit(const BoundingBox& b, F f) const {
    double span = 1;
    int64_t lo[3], hi[3];
    for (int i = 0; i < 3; ++i) {
      const double l = std::floor(b.min[i] / h_), u = std::floor(b.max[i] / h_);
      span *= u - l + 1;
      if (!(span <= 64)) return false;
      lo[i] = int64_t(l);
      hi[i] = int64_t(u);
    }
    for (int64_t x = lo[0]; x <= hi[0]; ++x)
      for (int64_t y = lo[1]; y <= hi[1]; ++y)
        for (int64_t z = lo[2]; z <= hi[2]; ++z)
          f((uint64_t(x) * 73856093u) ^ (uint64_t(y) * 19349663u) ^ (uint64_t(z) * 83492791u));
    return true;
  }

  std::vector<BoundingBox> boxes_;
  double h_ = 0;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells_;
};

}  // namespace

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

FacePairs NewIntersections::fresh(const TriMesh& now) const {
  // Pairs among near_ with no face around a moved vertex are the same before
  // and now, and drop out here.
  const FacePairs pairs = self_intersecting_face_pairs_among(now, near_);
  FacePairs out;
  std::set_difference(pairs.begin(), pairs.end(), had_.begin(), had_.end(), std::back_inserter(out));
  return out;
}

}  // namespace nmc
