// The whole-mesh self-intersection test on a closed oriented 2-manifold
// (manifold_self_intersections.h): CGAL's decisions without its Surface_mesh.
// CGAL stays in this file, self_intersections.cpp and metro.cpp.
#include "manifold_self_intersections.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "nmc/remesh/mesh_io.h"
#include "parallel_for.h"

namespace nmc::detail {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using FacePairs = std::vector<std::pair<uint32_t, uint32_t>>;

// The same side of a plane, strictly.
bool same_side(CGAL::Orientation a, CGAL::Orientation b) { return a == b && a != CGAL::COPLANAR; }

// CGAL's do_faces_intersect (Polygon_mesh_processing/self_intersections.h) on
// two non-degenerate faces, with exact filters ahead of the costly tests
// when `filter` (the answer is the same: those tests are exact too).
class PairTest {
 public:
  explicit PairTest(const TriMesh& mesh) : m_(mesh) {}

  Point point(uint32_t v) const {
    const Vec3& q = m_.points[v];
    return Point(q.x, q.y, q.z);
  }

  bool degenerate(uint32_t f) const {
    const Face& F = m_.faces[f];
    return CGAL::collinear(point(F[0]), point(F[1]), point(F[2]));
  }

  CGAL::Bbox_3 box(uint32_t f) const {
    const Face& F = m_.faces[f];
    return point(F[0]).bbox() + point(F[1]).bbox() + point(F[2]).bbox();
  }

  bool operator()(uint32_t f, uint32_t g, bool filter) const {
    const Face &F = m_.faces[f], &G = m_.faces[g];
    int shared = 0, fi = 0, gj = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (F[i] == G[j]) {
          if (shared == 0) fi = i, gj = j;
          ++shared;
        }
    if (shared >= 2) {  // an edge (two corners share one: the manifold's edge)
      // The edge p -> q of F, r the third corner of F, s a corner of G off the edge.
      int e = 0;
      while (!(contains(G, F[e]) && contains(G, F[(e + 1) % 3]))) ++e;
      const Point p = point(F[e]), q = point(F[(e + 1) % 3]), r = point(F[(e + 2) % 3]);
      uint32_t s = G[0];
      for (uint32_t u : G)
        if (u != F[e] && u != F[(e + 1) % 3]) s = u;
      const Point ps = point(s);
      return CGAL::coplanar(p, q, r, ps) && CGAL::coplanar_orientation(p, q, r, ps) == CGAL::POSITIVE;
    }
    if (shared == 1) {  // a corner v: F = (v, a, b), G = (v, c, d)
      const Point v = point(F[fi]), a = point(F[(fi + 1) % 3]), b = point(F[(fi + 2) % 3]);
      const Point c = point(G[(gj + 1) % 3]), d = point(G[(gj + 2) % 3]);
      return side_meets(v, a, b, c, d, filter) || side_meets(v, c, d, a, b, filter);
    }
    const Point a = point(F[0]), b = point(F[1]), c = point(F[2]);
    const Point d = point(G[0]), e = point(G[1]), h = point(G[2]);
    if (filter) {
      const CGAL::Orientation od = CGAL::orientation(a, b, c, d);
      if (same_side(od, CGAL::orientation(a, b, c, e)) && same_side(od, CGAL::orientation(a, b, c, h))) return false;
      const CGAL::Orientation oa = CGAL::orientation(d, e, h, a);
      if (same_side(oa, CGAL::orientation(d, e, h, b)) && same_side(oa, CGAL::orientation(d, e, h, c))) return false;
    }
    return CGAL::do_intersect(K::Triangle_3(a, b, c), K::Triangle_3(d, e, h));
  }

 private:
  static bool contains(const Face& F, uint32_t v) { return F[0] == v || F[1] == v || F[2] == v; }

  // Whether the closed triangle (v, a, b) meets the closed segment (c, d).
  static bool side_meets(const Point& v, const Point& a, const Point& b, const Point& c, const Point& d, bool filter) {
    if (filter && same_side(CGAL::orientation(v, a, b, c), CGAL::orientation(v, a, b, d))) return false;
    return CGAL::do_intersect(K::Triangle_3(v, a, b), K::Segment_3(c, d));
  }

  const TriMesh& m_;
};

using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, uint32_t, CGAL::Box_intersection_d::ID_EXPLICIT>;

// CGAL's choice for self_intersections.
constexpr std::ptrdiff_t kCutoff = 2000;

}  // namespace

// The checks nmc check makes on input (closed, edge- and vertex-manifold,
// consistently oriented; also finite coordinates and at least one face).
bool closed_oriented_manifold(const TriMesh& mesh) { return validate_closed_manifold(mesh).is_ok(); }

FacePairs manifold_self_intersections(const TriMesh& mesh, int threads) {
  const PairTest test(mesh);
  FacePairs out;
  // A degenerate face is a pair with itself and has no box (as in CGAL).
  std::vector<Box> boxes;
  boxes.reserve(mesh.faces.size());
  for (uint32_t f = 0; f < mesh.faces.size(); ++f) {
    if (test.degenerate(f))
      out.emplace_back(f, f);
    else
      boxes.emplace_back(test.box(f), f);
  }
  auto callback = [&test](FacePairs& found) {
    return [&test, &found](const Box& x, const Box& y) {
      if (test(x.info(), y.info(), true)) found.emplace_back(std::minmax(x.info(), y.info()));
    };
  };
  // Two halves along the widest axis at the median box centre: the boxes
  // below it (L), above it (R) and across it (S); L and R cannot meet.
  CGAL::Bbox_3 all;
  for (const Box& b : boxes) all += b.bbox();
  int axis = 0;
  for (int i = 1; i < 3; ++i)
    if (all.max(i) - all.min(i) > all.max(axis) - all.min(axis)) axis = i;
  std::vector<double> centre;
  centre.reserve(boxes.size());
  for (const Box& b : boxes) centre.push_back(0.5 * (b.min_coord(axis) + b.max_coord(axis)));
  double m = 0;
  if (!centre.empty()) {
    std::nth_element(centre.begin(), centre.begin() + centre.size() / 2, centre.end());
    m = centre[centre.size() / 2];
  }
  std::vector<Box> L, R, S;
  for (const Box& b : boxes) (b.max_coord(axis) < m ? L : b.min_coord(axis) > m ? R : S).push_back(b);
  // box_intersection_d reorders both its ranges: each half has its own S.
  std::vector<Box> S_left = S;
  FacePairs found_l, found_r;
  auto left = [&] {
    CGAL::box_self_intersection_d(L.begin(), L.end(), callback(found_l), kCutoff);
    CGAL::box_intersection_d(L.begin(), L.end(), S_left.begin(), S_left.end(), callback(found_l), kCutoff);
  };
  auto right = [&] {
    CGAL::box_self_intersection_d(R.begin(), R.end(), callback(found_r), kCutoff);
    CGAL::box_intersection_d(R.begin(), R.end(), S.begin(), S.end(), callback(found_r), kCutoff);
    CGAL::box_self_intersection_d(S.begin(), S.end(), callback(found_r), kCutoff);
  };
  // The remesher's OpenMP loop (one half an item; it rethrows a half's
  // exception after both have ended).
  parallel_for(2, threads, [&](size_t half) { half == 0 ? left() : right(); }, 1);
  out.insert(out.end(), found_l.begin(), found_l.end());
  out.insert(out.end(), found_r.begin(), found_r.end());
  std::sort(out.begin(), out.end());
  return out;
}

FacePairs manifold_pairs_with(const TriMesh& mesh, const std::vector<uint32_t>& faces,
                              const std::vector<uint32_t>& candidates) {
  const PairTest test(mesh);
  std::vector<uint32_t> mine(faces);
  std::sort(mine.begin(), mine.end());
  mine.erase(std::unique(mine.begin(), mine.end()), mine.end());
  std::vector<CGAL::Bbox_3> boxes;
  boxes.reserve(candidates.size());
  for (uint32_t h : candidates) boxes.push_back(test.box(h));
  FacePairs out;
  auto try_pair = [&](uint32_t g, const CGAL::Bbox_3& b, uint32_t h, const CGAL::Bbox_3& c) {
    if (CGAL::do_overlap(b, c) && !test.degenerate(h) && test(g, h, true)) out.emplace_back(std::minmax(g, h));
  };
  std::vector<CGAL::Bbox_3> mine_boxes;
  for (uint32_t g : mine) mine_boxes.push_back(test.box(g));
  for (size_t i = 0; i < mine.size(); ++i) {
    const uint32_t g = mine[i];
    if (test.degenerate(g)) {
      out.emplace_back(g, g);
      continue;
    }
    for (size_t j = i + 1; j < mine.size(); ++j) try_pair(g, mine_boxes[i], mine[j], mine_boxes[j]);
    for (size_t k = 0; k < candidates.size(); ++k)
      if (CGAL::do_overlap(mine_boxes[i], boxes[k]) && !std::binary_search(mine.begin(), mine.end(), candidates[k]))
        try_pair(g, mine_boxes[i], candidates[k], boxes[k]);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

FacePairs all_pairs_self_intersections(const TriMesh& mesh) {
  const PairTest test(mesh);
  std::vector<uint8_t> degenerate(mesh.faces.size());
  FacePairs out;
  for (uint32_t f = 0; f < mesh.faces.size(); ++f) {
    degenerate[f] = test.degenerate(f);
    if (degenerate[f]) out.emplace_back(f, f);
  }
  for (uint32_t f = 0; f < mesh.faces.size(); ++f)
    for (uint32_t g = f + 1; g < mesh.faces.size(); ++g)
      if (!degenerate[f] && !degenerate[g] && test(f, g, false)) out.emplace_back(f, g);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace nmc::detail
