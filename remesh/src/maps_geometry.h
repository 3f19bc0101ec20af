// Internal helpers of the MAPS base domain (Lee et al., "MAPS", SIGGRAPH
// 1998; used by Guskov et al., "Normal Meshes", SIGGRAPH 2000, §3): 2D
// vectors, triangle quality, a half-edge view of an indexed closed mesh, and
// the charts of the base domain used to trace curves and check flips.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "nmc/codec/mesh.h"
#include "nmc/remesh/base_domain.h"

namespace nmc::maps {

struct P2 {
  double x = 0, y = 0;
};
inline P2 operator+(P2 a, P2 b) { return {a.x + b.x, a.y + b.y}; }
inline P2 operator-(P2 a, P2 b) { return {a.x - b.x, a.y - b.y}; }
inline P2 operator*(double s, P2 a) { return {s * a.x, s * a.y}; }
inline double cross2(P2 a, P2 b) { return a.x * b.y - a.y * b.x; }
inline double dot2(P2 a, P2 b) { return a.x * b.x + a.y * b.y; }
// Twice the signed area of (a, b, c): > 0 when counter-clockwise.
inline double orient2(P2 a, P2 b, P2 c) { return cross2(b - a, c - a); }

// 4√3·area / Σ edge²: 1 for an equilateral triangle, 0 for a degenerate one.
inline double triangle_quality(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double s = squared_norm(b - a) + squared_norm(c - b) + squared_norm(a - c);
  if (!(s > 0)) return 0;
  return 2.0 * std::sqrt(3.0) * norm(cross(b - a, c - a)) / s;
}
inline Vec3 unit_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 n = cross(b - a, c - a);
  const double l = norm(n);
  return l > 0 ? n / l : Vec3(0, 0, 0);
}

// Half-edges of an indexed closed manifold: half-edge 3f+k runs from
// faces[f][k] to faces[f][(k+1)%3].
struct HalfEdges {
  static constexpr uint32_t kNone = 0xffffffffu;
  const TriMesh* mesh = nullptr;
  std::vector<uint32_t> opp;        // opposite half-edge (kNone on a boundary)
  std::vector<uint32_t> out;        // one outgoing half-edge per vertex
  explicit HalfEdges(const TriMesh& m);
  uint32_t from(uint32_t h) const { return mesh->faces[h / 3][h % 3]; }
  uint32_t to(uint32_t h) const { return mesh->faces[h / 3][(h % 3 + 1) % 3]; }
  static uint32_t face(uint32_t h) { return h / 3; }
  static uint32_t next(uint32_t h) { return 3 * (h / 3) + (h % 3 + 1) % 3; }
  static uint32_t prev(uint32_t h) { return 3 * (h / 3) + (h % 3 + 2) % 3; }
  // The next outgoing half-edge counter-clockwise around from(h).
  uint32_t ccw(uint32_t h) const { return opp[prev(h)]; }
  uint32_t find(uint32_t u, uint32_t v) const;  // half-edge u→v or kNone
};

// Charts of the base domain. Face chart: base face as the triangle
// (0,0),(1,0),(½,√3/2) in corner order. Edge chart of (a,c): faces
// F1 = (a,c,b) and F2 = (c,a,d) unfolded isometrically, a=(0,0), c=(1,0).
// Vertex chart of v: the base 1-ring of v flattened with the z^a map.
class BaseCharts {
 public:
  explicit BaseCharts(const TriMesh& base);
  const TriMesh& base() const { return base_; }
  const HalfEdges& halfedges() const { return he_; }
  static P2 face_chart(const BaryPoint& p);
  // Position in the vertex chart of v; false if p.face is not around v.
  bool vertex_chart(uint32_t v, const BaryPoint& p, P2& out);
  // Image of base vertex w (a neighbour of v) in v's chart.
  bool vertex_chart_corner(uint32_t v, uint32_t w, P2& out);
  // Ray chart of v towards neighbour w: v's star unfolded isometrically
  // from the edge (v, w) on the +x axis, counter-clockwise up to half the
  // total angle Θ at v and clockwise for the other half; where Θ > 2π the
  // angles beyond ±π/2 from the ray are compressed into (π/2, π] (the radii
  // are kept). Unlike the z^a chart it
  // places the two faces beside (v, w) as the isometric edge chart does and
  // the faces of a run around v as the flip check does (maps_orient.h), so
  // curves traced through it agree with those charts. False if p is not in
  // v's star.
  bool ray_chart(uint32_t v, uint32_t w, const BaryPoint& p, P2& out);
  // Edge chart; false if p.face is neither face beside edge (a, c).
  bool edge_chart(uint32_t a, uint32_t c, const BaryPoint& p, P2& out) const;
  // The same point written in base face `face`; false unless every corner
  // with a non-zero coordinate is a corner of `face` (points on an edge or at
  // a vertex belong to several faces).
  bool reexpress(const BaryPoint& p, uint32_t face, BaryPoint& out) const;
  // p written in a face around base vertex v, if it lies in v's star.
  bool in_star(uint32_t v, const BaryPoint& p, BaryPoint& out);
  bool face_has_vertex(uint32_t f, uint32_t v) const {
    const Face& F = base_.faces[f];
    return F[0] == v || F[1] == v || F[2] == v;
  }

 private:
  struct VertexChart {
    bool built = false, ok = false;
    std::vector<uint32_t> ring, faces;  // r_k and f_k = (v, r_k, r_{k+1})
    std::vector<P2> z;
    std::vector<double> radius, theta;  // |r_k − v|, angle of f_k at v (ray_chart)
    double total = 0;                   // Σ theta
  };
  VertexChart& chart(uint32_t v);
  const TriMesh& base_;
  HalfEdges he_;
  std::vector<VertexChart> charts_;
};

// Base faces unfolded isometrically into one plane by a breadth-first walk
// over shared edges from a root face (each face reflected across the edge to
// its parent): a chart for points spread over faces that share no vertex.
// Faces farther than max_depth steps from the root are not placed.
struct Unfolding {
  std::vector<std::pair<uint32_t, std::array<P2, 3>>> placed;  // face, corner positions
  // Places the root with its corner `first` at the origin and the next corner
  // on the +x axis, lengths scaled by `scale`; stops once every face in
  // `targets` is placed (or at max_depth).
  void build(const TriMesh& base, const HalfEdges& he, uint32_t root, int first, double scale,
             const std::vector<uint32_t>& targets, int max_depth);
  bool map(const BaryPoint& p, P2& out) const;
};

// z^a flattening of a ring given by positions (see flatten_one_ring); on
// success z gets the K images.
// radius_power scales the exponent of the radii: 1 is the MAPS map, 0 puts
// every neighbour on the unit circle (a convex polygon: any fan is valid),
// in between blends; the angles are the same for all.
bool flatten_ring(const Vec3& centre, const std::vector<Vec3>& ring, std::vector<P2>& z,
                  std::vector<double>* scaled_angles = nullptr, double radius_power = 1.0);
// flatten_ring in two steps: the spokes (radius[k] = |ring[k] − centre|,
// theta[k] the angle between spokes k and k+1), which are the same values
// from any ring start, and the map from them (flatten_spokes(theta, radius,
// ...) == flatten_ring(centre, ring, ...), bit for bit), so a caller
// can keep the spokes of a star for its rotations (maps_module.hh).
void ring_spokes(const Vec3& centre, const std::vector<Vec3>& ring, std::vector<double>& theta,
                 std::vector<double>& radius);
bool flatten_spokes(const std::vector<double>& theta, const std::vector<double>& radius, std::vector<P2>& z,
                    std::vector<double>* scaled_angles = nullptr, double radius_power = 1.0);

// The ring's angles at the centre scaled unevenly, θ_k·exp(λ·g_k) with λ
// such that they sum to 2π (g ≡ 1 gives the z^a angles), and the radii
// linear (|r_k − c| / max): a face with g_k small keeps nearly its 3D shape
// (it is congruent to it, scaled, where θ_k·exp(λ·g_k) = θ_k) and the faces
// with larger g_k absorb the cone angle 2π − Σθ. g_k > 0. False if a scaled
// angle is ≥ π or a ring edge is degenerate.
bool flatten_ring_weighted(const Vec3& centre, const std::vector<Vec3>& ring, const std::vector<double>& g,
                           std::vector<P2>& z);

}  // namespace nmc::maps
