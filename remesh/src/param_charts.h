// Charts of the parameter domain of a normal mesh: the base mesh with every
// face an equilateral reference triangle (Guskov et al., "Normal Meshes",
// SIGGRAPH 2000, §3: the net of curves maps the surface onto the base domain).
// A parameter point is a base face plus barycentrics (BaryPoint). The chart of
// base face F holds F and its three edge neighbours unfolded flat around it
// (the "flaps"); the semi-regular faces descended from F are straight triangles
// in F's chart. Internal to nmc_remesh.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "nmc/codec/mesh.h"
#include "nmc/remesh/normal_remesh.h"

namespace nmc::detail {

struct Vec2 {
  double x = 0, y = 0;
  Vec2() = default;
  Vec2(double x_, double y_) : x(x_), y(y_) {}
  Vec2 operator+(const Vec2& o) const { return {x + o.x, y + o.y}; }
  Vec2 operator-(const Vec2& o) const { return {x - o.x, y - o.y}; }
  Vec2 operator*(double s) const { return {x * s, y * s}; }
};
inline double cross2(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }
inline double dot2(const Vec2& a, const Vec2& b) { return a.x * b.x + a.y * b.y; }
inline double norm2(const Vec2& a) { return std::sqrt(dot2(a, a)); }
inline double signed_area2(const Vec2& a, const Vec2& b, const Vec2& c) { return 0.5 * cross2(b - a, c - a); }

// Barycentrics of p in triangle (a, b, c); false if degenerate.
inline bool barycentric2(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c, double out[3]) {
  double d = cross2(b - a, c - a);
  if (d == 0 || !std::isfinite(d)) {
    out[0] = 1;
    out[1] = out[2] = 0;
    return false;
  }
  out[1] = cross2(p - a, c - a) / d;
  out[2] = cross2(b - a, p - a) / d;
  out[0] = 1.0 - out[1] - out[2];
  return true;
}

// The reference triangle every base face is mapped to, corner i for face vertex i.
inline const std::array<Vec2, 3>& reference_corners() {
  static const std::array<Vec2, 3> r = {Vec2(0, 0), Vec2(1, 0), Vec2(0.5, std::sqrt(3.0) / 2)};
  return r;
}

// Adjacency of the base mesh and the chart maps built on it.
class BaseCharts {
 public:
  explicit BaseCharts(const TriMesh& base);

  const TriMesh& base() const { return *base_; }
  size_t face_count() const { return base_->faces.size(); }
  // Face across edge (f[i], f[i+1]) of face f.
  uint32_t neighbor(uint32_t f, int i) const { return nbr_[f][i]; }
  // Faces around base vertex v (any order).
  const std::vector<uint32_t>& vertex_faces(uint32_t v) const { return vfaces_[v]; }
  // Base faces around v in counter-clockwise order and, for face k, the
  // neighbour vertex w_k such that face k = (v, w_k, w_{k+1}).
  void vertex_ring(uint32_t v, std::vector<uint32_t>* faces, std::vector<uint32_t>* ring) const;

  // Position in f's chart of base vertex v, which must belong to f or to one
  // of its neighbours; nullopt otherwise.
  std::optional<Vec2> vertex_in_chart(uint32_t f, uint32_t v) const;
  // Position of a parameter point in f's chart, if the point lies in f or in
  // a neighbour of f (points on edges or vertices are matched by support).
  std::optional<Vec2> to_chart(uint32_t f, const BaryPoint& p) const;
  // The parameter point at position uv of f's chart, if uv lies in f or one of
  // its flaps (within tolerance tol; barycentrics are clamped and renormalised).
  std::optional<BaryPoint> from_chart(uint32_t f, const Vec2& uv, double tol = 1e-9) const;
  // Re-expresses p in face g (p's support must lie in g).
  std::optional<BaryPoint> in_face(uint32_t g, const BaryPoint& p) const;
  // Corner of f at vertex v (0..2) or -1.
  int corner(uint32_t f, uint32_t v) const {
    const Face& F = base_->faces[f];
    return F[0] == v ? 0 : F[1] == v ? 1 : F[2] == v ? 2 : -1;
  }
  // The parameter point of base vertex v: the corner of its first face.
  BaryPoint vertex_param(uint32_t v) const {
    const uint32_t f = vfaces_[v].at(0);
    BaryPoint p{f, {0, 0, 0}};
    p.b[corner(f, v)] = 1;
    return p;
  }

 private:
  const TriMesh* base_;
  std::vector<std::array<uint32_t, 3>> nbr_;
  std::vector<std::vector<uint32_t>> vfaces_;
};

// Puts the parameter of every base vertex's input vertex (param[base_to_input[v]])
// at its corner (vertex_param): where stages 3-5 of the remesh start.
inline void put_base_at_corners(const BaseCharts& charts, const std::vector<uint32_t>& base_to_input,
                                std::vector<BaryPoint>& param) {
  for (uint32_t v = 0; v < base_to_input.size(); ++v) param.at(base_to_input[v]) = charts.vertex_param(v);
}

// Cleans barycentrics: clamps tiny negatives and renormalises.
BaryPoint normalized(BaryPoint p);

}  // namespace nmc::detail
