// Plain triangle mesh and 3-vector used across nmc. No OpenMesh, no Eigen:
// the decoder-only library uses these types too.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace nmc {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  Vec3() = default;
  Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
  double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator-() const { return {-x, -y, -z}; }
  Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  Vec3 operator/(double s) const { return {x / s, y / s, z / s}; }
  Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  Vec3& operator*=(double s) { x *= s; y *= s; z *= s; return *this; }
  bool operator==(const Vec3& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator!=(const Vec3& o) const { return !(*this == o); }
};

inline Vec3 operator*(double s, const Vec3& v) { return v * s; }
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline double squared_norm(const Vec3& a) { return dot(a, a); }

using Face = std::array<uint32_t, 3>;

// An indexed triangle mesh. Faces are counter-clockwise seen from outside.
struct TriMesh {
  std::vector<Vec3> points;
  std::vector<Face> faces;

  bool empty() const { return faces.empty(); }
};

struct BoundingBox {
  Vec3 min, max;
  double diagonal() const { return norm(max - min); }
};

// Bounding box of the points (all zero for an empty mesh).
inline BoundingBox bounding_box(const std::vector<Vec3>& points) {
  BoundingBox box;
  if (points.empty()) return box;
  box.min = box.max = points[0];
  for (const Vec3& p : points) {
    for (int i = 0; i < 3; ++i) {
      if (p[i] < box.min[i]) box.min[i] = p[i];
      if (p[i] > box.max[i]) box.max[i] = p[i];
    }
  }
  return box;
}

}  // namespace nmc
