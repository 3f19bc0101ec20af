// The face pairs the finest fit makes intersect (fit_new_intersections.h).
#include "fit_new_intersections.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <utility>
#include <vector>

#include "box_grid.h"
#include "manifold_self_intersections.h"
#include "nmc/remesh/self_intersections.h"

namespace nmc::detail {
namespace {

using FacePairs = std::vector<std::pair<uint32_t, uint32_t>>;

bool finite(const std::vector<Vec3>& points) {
  for (const Vec3& p : points)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  return true;
}

// The faces of `m` whose closed boxes meet one of `faces`' (`faces` among them).
std::vector<uint32_t> faces_near(const TriMesh& m, const std::vector<uint32_t>& faces) {
  std::vector<BoundingBox> boxes;
  boxes.reserve(faces.size());
  for (uint32_t f : faces) boxes.push_back(box_of(m, m.faces[f]));
  const BoxGrid grid(std::move(boxes));
  std::vector<uint32_t> out;
  for (uint32_t f = 0; f < m.faces.size(); ++f)
    if (grid.meets(box_of(m, m.faces[f]))) out.push_back(f);
  return out;
}

FacePairs minus(const FacePairs& a, const FacePairs& b) {
  FacePairs out;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

}  // namespace

FitNewIntersections::FitNewIntersections(const TriMesh& before, int threads)
    : before_(before), threads_(threads), manifold_(closed_oriented_manifold(before)) {}

FacePairs FitNewIntersections::fresh(const TriMesh& now) {
  // `now` has before_'s faces: closed_oriented_manifold(now) asks only for
  // finite coordinates more.
  if (!manifold_ || !finite(now.points)) {
    if (!have_had_) had_ = self_intersecting_face_pairs(before_, threads_);
    have_had_ = true;
    have_now_ = false;
    return minus(self_intersecting_face_pairs(now, threads_), had_);
  }
  const size_t nF = now.faces.size();
  if (!have_now_) {
    now_ = manifold_self_intersections(now, threads_);
  } else {
    // Only a pair with a face around a moved vertex can have changed.
    std::vector<uint8_t> moved_face(nF, 0);
    std::vector<uint32_t> moved;
    for (uint32_t f = 0; f < nF; ++f) {
      const Face& F = now.faces[f];
      bool m = false;
      for (uint32_t v : F) m = m || std::memcmp(&now.points[v], &last_[v], sizeof(Vec3)) != 0;
      if (!m) continue;
      moved_face[f] = 1;
      moved.push_back(f);
    }
    if (!moved.empty()) {
      FacePairs kept;
      for (const auto& p : now_)
        if (!moved_face[p.first] && !moved_face[p.second]) kept.push_back(p);
      const FacePairs near = manifold_pairs_with(now, moved, faces_near(now, moved));
      now_.clear();
      std::merge(kept.begin(), kept.end(), near.begin(), near.end(), std::back_inserter(now_));
      now_.erase(std::unique(now_.begin(), now_.end()), now_.end());
    }
  }
  have_now_ = true;
  last_ = now.points;
  // The pairs of now_ that intersect in before_, each decided alone.
  FacePairs had;
  for (size_t i = 0; i < now_.size();) {
    size_t k = i;
    std::vector<uint32_t> partners;
    for (; k < now_.size() && now_[k].first == now_[i].first; ++k) partners.push_back(now_[k].second);
    for (const auto& p : manifold_pairs_with(before_, {now_[i].first}, partners)) had.push_back(p);
    i = k;
  }
  std::sort(had.begin(), had.end());
  had.erase(std::unique(had.begin(), had.end()), had.end());
  return minus(now_, had);
}

}  // namespace nmc::detail
