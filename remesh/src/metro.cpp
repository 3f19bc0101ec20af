// Metro-style surface distance (Cignoni, Rocchini, Scopigno, "Metro:
// measuring error on simplified surfaces", CGF 17(2), 1998) on top of CGAL's
// AABB_tree.
#include "nmc/remesh/metro.h"

#include "box_distance.h"

#include <CGAL/AABB_segment_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <future>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

namespace nmc {
namespace {

// Simple_cartesian<double>: the closest-point construction is plain double
// arithmetic either way; filtered predicates (Epick) would only slow it down.
using K = CGAL::Simple_cartesian<double>;
using Triangles = std::vector<K::Triangle_3>;
using Segments = std::vector<K::Segment_3>;
using TriangleTree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>>>;
using SegmentTree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_segment_primitive<K, Segments::const_iterator>>>;

K::Point_3 to_cgal(const Vec3& p) { return {p.x, p.y, p.z}; }
Vec3 from_cgal(const K::Point_3& p) { return {p.x(), p.y(), p.z()}; }

// Samples per chunk of the distance loop. Fixed, so the order in which partial
// sums are combined never depends on the number of threads.
constexpr size_t kChunk = 4096;

// Uniform double in [0, 1) from the top 53 bits: the same on every platform,
// unlike std::uniform_real_distribution.
double unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// CGAL's closest-point search (Projection_traits) walked nearer box first:
// CGAL's own closest_point visits the left child before the right one
// whatever their distances, and projects onto many more triangles before its
// bound is tight. The answer is the same: every triangle not pruned is
// projected, a projection no farther than the best so far replaces it (as in
// Projection_traits), and a box is pruned only when it is farther than the
// best (as the sphere-box test there). No kd-tree hint is needed: the first
// descent, nearest box first, reaches a near triangle at once. A bound known
// to hold the answer (a little beyond a point of the surface) prunes from the
// start; the answer is still the least projection. The triangles' boxes are
// computed once (`boxes`, indexed as the triangles) rather than per visit.
class NearestFirst {
 public:
  NearestFirst(const Triangles& triangles, const std::vector<CGAL::Bbox_3>& boxes,
               double bound_d2 = std::numeric_limits<double>::infinity())
      : triangles_(&triangles), boxes_(&boxes), best_d2_(bound_d2) {}

  using Traits = TriangleTree::AABB_traits;
  using Node = CGAL::AABB_node<Traits>;
  using Primitive = Traits::Primitive;
  using Priority = double;  // higher first: minus the box's squared distance

  bool go_further() const { return true; }

  void intersection(const K::Point_3& q, const Primitive& pr) {
    // A leaf's two triangles come without a box test: a triangle wholly
    // farther than the best cannot replace it.
    const size_t i = static_cast<size_t>(pr.id() - triangles_->cbegin());
    if (detail::box_squared_distance(q, (*boxes_)[i]) > best_d2_) return;
    const K::Point_3 c = K::Construct_projected_point_3()(pr.datum(), q);
    const double d2 = CGAL::squared_distance(q, c);
    if (d2 > best_d2_ || (found_ && c == best_)) return;
    found_ = true;
    best_ = c;
    best_d2_ = d2;
    best_triangle_ = i;
  }

  bool do_intersect(const K::Point_3& q, const Node& node) const { return detail::box_squared_distance(q, node.bbox()) <= best_d2_; }

  std::pair<bool, Priority> do_intersect_with_priority(const K::Point_3& q, const Node& node) const {
    const double d2 = detail::box_squared_distance(q, node.bbox());
    return {d2 <= best_d2_, -d2};
  }

  bool found() const { return found_; }
  const K::Point_3& closest() const { return best_; }
  size_t closest_triangle() const { return best_triangle_; }

 private:

  const Triangles* triangles_;
  const std::vector<CGAL::Bbox_3>* boxes_;
  bool found_ = false;
  K::Point_3 best_{0, 0, 0};
  double best_d2_;
  size_t best_triangle_ = 0;
};

}  // namespace

struct SurfaceDistance::Impl {
  Triangles triangles;
  std::vector<CGAL::Bbox_3> boxes;  // triangles[i].bbox()
  Segments segments;  // exactly degenerate triangles, as their longest edge
  TriangleTree triangle_tree;
  SegmentTree segment_tree;

  // Closest point to p. With `near` (a triangle, such as the one holding the
  // previous query's answer), the triangle search is bounded by a little
  // more than the distance to its projection onto that triangle (relative
  // slack far above rounding): the least projection, hence the distance, is
  // the same, but samples that follow one another over the surface start
  // from a bound close to their answer and project onto few triangles.
  // *near becomes this query's triangle.
  Vec3 closest(const Vec3& p, std::optional<size_t>* near = nullptr) const {
    const K::Point_3 q = to_cgal(p);
    std::optional<Vec3> best;
    double best_d2 = std::numeric_limits<double>::infinity();
    if (!triangles.empty()) {
      double bound = std::numeric_limits<double>::infinity();
      if (near && *near)
        bound = CGAL::squared_distance(q, K::Construct_projected_point_3()(triangles[**near], q)) * (1 + 1e-9);
      NearestFirst search(triangles, boxes, bound);
      triangle_tree.traversal_with_priority(q, search);
      if (!search.found()) {  // only if rounding beat the slack
        search = NearestFirst(triangles, boxes);
        triangle_tree.traversal_with_priority(q, search);
      }
      if (near) *near = search.closest_triangle();
      best = from_cgal(search.closest());
      best_d2 = squared_norm(*best - p);
    }
    if (!segments.empty()) {
      const Vec3 c = from_cgal(segment_tree.closest_point(q));
      const double d2 = squared_norm(c - p);
      if (!best || d2 < best_d2) best = c;
    }
    return *best;
  }
};

SurfaceDistance::SurfaceDistance(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.faces.empty()) throw std::invalid_argument("SurfaceDistance: mesh has no faces");
  const size_t n = mesh.points.size();
  impl_->triangles.reserve(mesh.faces.size());
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& face = mesh.faces[f];
    if (face[0] >= n || face[1] >= n || face[2] >= n)
      throw std::invalid_argument("SurfaceDistance: face " + std::to_string(f) + " references a missing vertex");
    const K::Triangle_3 t(to_cgal(mesh.points[face[0]]), to_cgal(mesh.points[face[1]]),
                          to_cgal(mesh.points[face[2]]));
    // CGAL projects onto the supporting plane; when that plane is degenerate
    // it falls back on a segment chosen by a signed (not absolute) extent,
    // which can be the wrong one. Measure such triangles as their longest
    // edge ourselves: it covers the whole collinear triangle.
    if (!t.supporting_plane().is_degenerate()) {
      impl_->triangles.push_back(t);
      continue;
    }
    const Vec3& a = mesh.points[face[0]];
    const Vec3& b = mesh.points[face[1]];
    const Vec3& c = mesh.points[face[2]];
    const double ab = squared_norm(b - a), bc = squared_norm(c - b), ca = squared_norm(a - c);
    if (ab >= bc && ab >= ca) impl_->segments.emplace_back(to_cgal(a), to_cgal(b));
    else if (bc >= ca) impl_->segments.emplace_back(to_cgal(b), to_cgal(c));
    else impl_->segments.emplace_back(to_cgal(c), to_cgal(a));
  }
  // Build both trees, and the segments' distance-query kd-tree, now: CGAL
  // builds them lazily on the first query otherwise, which concurrent queries
  // must not race. The triangles' search (NearestFirst) needs no kd-tree.
  impl_->boxes.reserve(impl_->triangles.size());
  for (const K::Triangle_3& t : impl_->triangles) impl_->boxes.push_back(t.bbox());
  if (!impl_->triangles.empty()) {
    impl_->triangle_tree.insert(impl_->triangles.begin(), impl_->triangles.end());
    impl_->triangle_tree.build();
  }
  if (!impl_->segments.empty()) {
    impl_->segment_tree.insert(impl_->segments.begin(), impl_->segments.end());
    impl_->segment_tree.build();
    impl_->segment_tree.accelerate_distance_queries();
  }
  (void)impl_->closest(mesh.points[mesh.faces[0][0]]);  // touch every lazy structure once
}

SurfaceDistance::~SurfaceDistance() = default;
SurfaceDistance::SurfaceDistance(SurfaceDistance&&) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&&) noexcept = default;

Vec3 SurfaceDistance::closest_point(const Vec3& p) const { return impl_->closest(p); }
double SurfaceDistance::squared_distance(const Vec3& p) const { return squared_norm(impl_->closest(p) - p); }
double SurfaceDistance::distance(const Vec3& p) const { return std::sqrt(squared_distance(p)); }

void SurfaceDistance::distances(const Vec3* samples, size_t n, double* out) const {
  std::optional<size_t> near;
  for (size_t i = 0; i < n; ++i) out[i] = std::sqrt(squared_norm(impl_->closest(samples[i], &near) - samples[i]));
}

std::vector<Vec3> sample_surface(const TriMesh& mesh, const MetroOptions& options) {
  const size_t nf = mesh.faces.size();
  const size_t n = mesh.points.size();
  for (size_t f = 0; f < nf; ++f)
    for (uint32_t v : mesh.faces[f])
      if (v >= n) throw std::invalid_argument("sample_surface: face " + std::to_string(f) + " references a missing vertex");

  std::vector<double> cumulative(nf);
  double total = 0;
  for (size_t f = 0; f < nf; ++f) {
    const Face& face = mesh.faces[f];
    const Vec3& a = mesh.points[face[0]];
    total += 0.5 * norm(cross(mesh.points[face[1]] - a, mesh.points[face[2]] - a));
    cumulative[f] = total;
  }

  std::vector<Vec3> samples;
  std::mt19937_64 rng(options.seed);
  const size_t wanted = std::max(static_cast<size_t>(std::max(options.samples_per_face, 0)) * nf, options.min_samples);
  if (total > 0 && wanted > 0) {
    samples.reserve(wanted + (options.include_vertices ? n : 0));
    // Systematic sampling: face f gets floor(C_f + u) − floor(C_{f−1} + u)
    // samples, C_f its cumulative expected count; one random offset u makes
    // each face's expected count exactly its area share and the total exact.
    const double offset = unit(rng);
    const double scale = static_cast<double>(wanted) / total;
    double previous = std::floor(offset);
    for (size_t f = 0; f < nf; ++f) {
      const double expected = f + 1 == nf ? static_cast<double>(wanted) : cumulative[f] * scale;
      const double upto = std::floor(expected + offset);
      const long count = static_cast<long>(upto - previous);
      previous = upto;
      const Face& face = mesh.faces[f];
      const Vec3& a = mesh.points[face[0]];
      const Vec3& b = mesh.points[face[1]];
      const Vec3& c = mesh.points[face[2]];
      for (long i = 0; i < count; ++i) {
        // Uniform in the triangle: r = sqrt(u1) picks the distance from a.
        const double r = std::sqrt(unit(rng));
        const double s = unit(rng);
        samples.push_back(a * (1 - r) + b * (r * (1 - s)) + c * (r * s));
      }
    }
  }
  if (options.include_vertices) {
    std::vector<bool> used(n, false);
    for (const Face& face : mesh.faces)
      for (uint32_t v : face) used[v] = true;
    for (size_t v = 0; v < n; ++v)
      if (used[v]) samples.push_back(mesh.points[v]);
  }
  return samples;
}

OneWayDistance one_way_distance(const std::vector<Vec3>& samples, const SurfaceDistance& target,
                                const MetroOptions& options) {
  struct Partial {
    double sum = 0, sum2 = 0, max = 0;
  };
  const size_t chunks = (samples.size() + kChunk - 1) / kChunk;
  std::vector<Partial> partial(chunks);
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t k; (k = next.fetch_add(1)) < chunks;) {
      Partial p;
      const size_t begin = k * kChunk, end = std::min(samples.size(), (k + 1) * kChunk);
      std::vector<double> d_chunk(end - begin);
      target.distances(samples.data() + begin, end - begin, d_chunk.data());
      for (size_t i = begin; i < end; ++i) {
        const double d = d_chunk[i - begin];
        p.sum += d;
        p.sum2 += d * d;
        p.max = std::max(p.max, d);
      }
      partial[k] = p;
    }
  };
  size_t threads = options.threads > 0 ? static_cast<size_t>(options.threads) : std::thread::hardware_concurrency();
  threads = std::max<size_t>(1, std::min(threads, chunks));
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();

  Partial all;
  for (const Partial& p : partial) {  // chunk order: independent of the thread count
    all.sum += p.sum;
    all.sum2 += p.sum2;
    all.max = std::max(all.max, p.max);
  }
  OneWayDistance result;
  result.samples = samples.size();
  if (!samples.empty()) {
    const double count = static_cast<double>(samples.size());
    result.mean = all.sum / count;
    result.rms = std::sqrt(all.sum2 / count);
    result.max = all.max;
  }
  return result;
}

MetroResult metro(const TriMesh& a, const SurfaceDistance& a_tree, const std::vector<Vec3>& a_samples,
                  const TriMesh& b, const MetroOptions& options) {
  MetroResult r;
  // B's samples are drawn while its tree is built (both serial).
  const bool two = options.threads != 1 && std::thread::hardware_concurrency() != 1;
  std::future<std::vector<Vec3>> b_samples =
      std::async(two ? std::launch::async : std::launch::deferred, [&] { return sample_surface(b, options); });
  const SurfaceDistance b_tree(b);
  r.a_to_b = one_way_distance(a_samples, b_tree, options);
  r.b_to_a = one_way_distance(b_samples.get(), a_tree, options);
  r.mean = std::max(r.a_to_b.mean, r.b_to_a.mean);
  r.rms = std::max(r.a_to_b.rms, r.b_to_a.rms);
  r.hausdorff = std::max(r.a_to_b.max, r.b_to_a.max);
  r.diagonal_a = bounding_box(a.points).diagonal();
  r.psnr = r.rms > 0 ? 20 * std::log10(r.diagonal_a / r.rms) : std::numeric_limits<double>::infinity();
  return r;
}

MetroResult metro(const TriMesh& a, const TriMesh& b, const MetroOptions& options) {
  const SurfaceDistance a_tree(a);
  return metro(a, a_tree, sample_surface(a, options), b, options);
}

}  // namespace nmc
