// The distance meter every nmc result is judged by, in the style of Metro
// (Cignoni, Rocchini, Scopigno, "Metro: measuring error on simplified
// surfaces", Computer Graphics Forum 17(2), 1998): sample one surface
// area-uniformly (plus its vertices), measure the exact distance from every
// sample to the closest point of the other surface, both ways.
//
// Conventions (see also docs/benchmark.md and design/prior-art.md §1):
//  - One-way mean and RMS weigh every sample equally, area samples and vertex
//    samples alike, as Metro does; max is the largest sample distance.
//  - Symmetric figures take the worse direction: mean = max(mean_ab, mean_ba),
//    rms = max(rms_ab, rms_ba), hausdorff = max(max_ab, max_ba).
//  - psnr = 20·log10(diag(A) / rms) with diag(A) the bounding-box diagonal of
//    A alone (not Metro's inflated union box); +inf when rms == 0.
//  - Results are bit-identical for a given input and options, whatever the
//    number of threads: samples come from a fixed-seed std::mt19937_64 with our
//    own mapping to [0,1), and sums are accumulated per fixed-size chunk and
//    combined in chunk order.
// Closest points come from CGAL's AABB_tree, hidden behind a pimpl so that no
// other translation unit includes CGAL.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc {

struct MetroOptions {
  int samples_per_face = 10;    // area samples: at least this many times the face count...
  size_t min_samples = 200000;  // ...and at least this many in total
  uint64_t seed = 1;            // seed of the std::mt19937_64 sample generator
  bool include_vertices = true; // also sample every vertex (as Metro does)
  int threads = 0;              // query threads; 0 = std::thread::hardware_concurrency()
};

struct OneWayDistance {
  double mean = 0, rms = 0, max = 0;  // over all samples, equal weights
  size_t samples = 0;
};

struct MetroResult {
  OneWayDistance a_to_b, b_to_a;
  double mean = 0;        // max(a_to_b.mean, b_to_a.mean)
  double rms = 0;         // max(a_to_b.rms, b_to_a.rms)
  double hausdorff = 0;   // max(a_to_b.max, b_to_a.max)
  double diagonal_a = 0;  // bounding-box diagonal of A
  double psnr = 0;        // 20·log10(diagonal_a / rms); +inf when rms == 0
};

// Exact point-to-surface distance queries against one triangle mesh: an AABB
// tree built once in the constructor and queried many times (the benchmark
// measures many decoded meshes against one original). Queries are const and
// safe to run concurrently. Exactly degenerate (collinear) triangles are
// measured as the segment they are. Throws std::invalid_argument for a mesh
// without faces or with a face index out of range.
class SurfaceDistance {
 public:
  explicit SurfaceDistance(const TriMesh& mesh);
  ~SurfaceDistance();
  SurfaceDistance(SurfaceDistance&&) noexcept;
  SurfaceDistance& operator=(SurfaceDistance&&) noexcept;

  double distance(const Vec3& p) const;          // to the closest point of the surface
  double squared_distance(const Vec3& p) const;
  Vec3 closest_point(const Vec3& p) const;
  // distance() of samples[0..n) into out[0..n): the same values, faster for
  // samples that follow one another over the surface (each query is bounded
  // by the previous one's closest point).
  void distances(const Vec3* samples, size_t n, double* out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Area-uniform samples of the surface: max(samples_per_face·F, min_samples)
// points (zero-area faces get none), then all vertices if include_vertices.
// Per-face counts are drawn by systematic sampling over the cumulative area
// (each face gets floor or ceil of its expected share, unbiased), positions
// uniformly inside each face. Deterministic for a given mesh and options.
std::vector<Vec3> sample_surface(const TriMesh& mesh, const MetroOptions& options = {});

// Distances from every sample to the target surface. Only options.threads is used.
OneWayDistance one_way_distance(const std::vector<Vec3>& samples, const SurfaceDistance& target,
                                const MetroOptions& options = {});

// Both directions between A and B.
MetroResult metro(const TriMesh& a, const TriMesh& b, const MetroOptions& options = {});

// The same, reusing A's tree and samples (from sample_surface(a, options)):
// for measuring many meshes B against one A.
MetroResult metro(const TriMesh& a, const SurfaceDistance& a_tree, const std::vector<Vec3>& a_samples,
                  const TriMesh& b, const MetroOptions& options = {});

}  // namespace nmc
