// The face pairs the finest fit makes intersect (fit_new_intersections.h).
#include "fit_new_intersections.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <unordered_set>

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

uint64_t cell_key(int64_t x, int64_t y, int64_t z) {
  return (static_cast<uint64_t>(x) * 73856093u) ^ (static_cast<uint64_t>(y) * 19349663u) ^
         (static_cast<uint64_t>(z) * 83492791u);
}

// Calls visit(key) for the grid cells (`h` wide) the box [lo, hi] meets;
// false (and no calls) if they are more than `max_cells`.
template <typename F>
bool visit_cells(const Vec3& lo, const Vec3& hi, double h, size_t max_cells, F visit) {
  int64_t a[3], b[3];
  double count = 1;
  for (int i = 0; i < 3; ++i) {
    a[i] = static_cast<int64_t>(std::floor(lo[i] / h));
    b[i] = static_cast<int64_t>(std::floor(hi[i] / h));
    count *= static_cast<double>(b[i] - a[i] + 1);
  }
  if (count > static_cast<double>(max_cells)) return false;
  for (int64_t x = a[0]; x <= b[0]; ++x)
    for (int64_t y = a[1]; y <= b[1]; ++y)
      for (int64_t z = a[2]; z <= b[2]; ++z) visit(cell_key(x, y, z));
  return true;
}

void face_box(const TriMesh& m, const Face& F, Vec3& lo, Vec3& hi) {
  for (int i = 0; i < 3; ++i) {
    const double a = m.points[F[0]][i], b = m.points[F[1]][i], c = m.points[F[2]][i];
    lo[i] = std::min({a, b, c});
    hi[i] = std::max({a, b, c});
  }
}

// The faces of `m` whose boxes may meet one of `faces`' (a superset: those
// in a grid cell one of theirs is in, and every face too wide for the grid).
std::vector<uint32_t> faces_near(const TriMesh& m, const std::vector<uint32_t>& faces) {
  Vec3 lo, hi;
  double h = 0;
  for (uint32_t f : faces) {
    face_box(m, m.faces[f], lo, hi);
    for (int i = 0; i < 3; ++i) h = std::max(h, hi[i] - lo[i]);
  }
  if (!(h > 0)) h = 1;
  std::unordered_set<uint64_t> cells;
  for (uint32_t f : faces) {
    face_box(m, m.faces[f], lo, hi);
    visit_cells(lo, hi, h, SIZE_MAX, [&](uint64_t c) { cells.insert(c); });
  }
  std::vector<uint32_t> out;
  for (uint32_t f = 0; f < m.faces.size(); ++f) {
    face_box(m, m.faces[f], lo, hi);
    bool in = false;
    if (!visit_cells(lo, hi, h, 64, [&](uint64_t c) { in = in || cells.count(c) > 0; })) in = true;
    if (in) out.push_back(f);
  }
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
