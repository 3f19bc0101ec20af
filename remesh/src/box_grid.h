// A hash grid of face boxes: which faces of a mesh may meet a few others
// (self_intersections.cpp's NewIntersections and PairsNear, the finest fit's
// FitNewIntersections). Internal to nmc_remesh.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc::detail {

inline BoundingBox box_of(const TriMesh& m, const Face& F) {
  BoundingBox b{m.points[F[0]], m.points[F[0]]};
  for (int k = 1; k < 3; ++k)
    for (int i = 0; i < 3; ++i) {
      b.min[i] = std::min(b.min[i], m.points[F[k]][i]);
      b.max[i] = std::max(b.max[i], m.points[F[k]][i]);
    }
  return b;
}

inline bool boxes_meet(const BoundingBox& a, const BoundingBox& b) {  // closed boxes
  for (int i = 0; i < 3; ++i)
    if (a.max[i] < b.min[i] || b.max[i] < a.min[i]) return false;
  return true;
}

// The integer coordinates of the cells (`h` wide) b lies in, grown by
// `margin` cells on every side; false if they are more than `max_cells`.
inline bool cell_range(const BoundingBox& b, double h, int64_t margin, double max_cells, int64_t lo[3], int64_t hi[3]) {
  double span = 1;
  for (int i = 0; i < 3; ++i) {
    const double l = std::floor(b.min[i] / h) - double(margin), u = std::floor(b.max[i] / h) + double(margin);
    span *= u - l + 1;
    if (!(span <= max_cells)) return false;
    lo[i] = int64_t(l);
    hi[i] = int64_t(u);
  }
  return true;
}

inline uint64_t cell_key(int64_t x, int64_t y, int64_t z) {
  return (uint64_t(x) * 73856093u) ^ (uint64_t(y) * 19349663u) ^ (uint64_t(z) * 83492791u);
}

// Calls f on every cell (`h` wide, by a hash of its integer coordinates) b
// lies in, grown by `margin`, unless they are more than 64 (or max_cells): false then.
template <typename F>
bool visit_cells(const BoundingBox& b, double h, F f, int64_t margin = 0, double max_cells = 64) {
  int64_t lo[3], hi[3];
  if (!cell_range(b, h, margin, max_cells, lo, hi)) return false;
  for (int64_t x = lo[0]; x <= hi[0]; ++x)
    for (int64_t y = lo[1]; y <= hi[1]; ++y)
      for (int64_t z = lo[2]; z <= hi[2]; ++z) f(cell_key(x, y, z));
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
  template <typename F>
  bool visit(const BoundingBox& b, F f) const {
    return visit_cells(b, h_, f);
  }

  std::vector<BoundingBox> boxes_;
  double h_ = 0;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells_;
};

}  // namespace nmc::detail
