// Relative deviation of a base from the input (nmc/remesh/base_domain.h,
// base_deviation): what the automatic base size bounds.
#include "base_deviation.h"

#include <cmath>

namespace nmc {

std::vector<double> vertex_masses(const TriMesh& input) {
  std::vector<double> mass(input.points.size(), 0.0);
  for (const Face& F : input.faces) {
    const double a = 0.5 * norm(cross(input.points[F[1]] - input.points[F[0]], input.points[F[2]] - input.points[F[0]]));
    for (uint32_t v : F) mass[v] += a / 3;
  }
  return mass;
}

double relative_deviation(const TriMesh& input, const std::vector<double>& mass, const std::vector<uint32_t>& verts,
                          const std::vector<BaryPoint>& param, const std::vector<Vec3>& base_points,
                          const std::vector<Face>& base_faces) {
  // Side of the equilateral triangle of a face's area: sqrt(4·area/√3).
  std::vector<double> side(base_faces.size());
  for (size_t f = 0; f < base_faces.size(); ++f) {
    const Face& F = base_faces[f];
    const double area = 0.5 * norm(cross(base_points[F[1]] - base_points[F[0]], base_points[F[2]] - base_points[F[0]]));
    side[f] = std::sqrt(4 * area / std::sqrt(3.0));
  }
  double sum = 0, weight = 0;
  for (size_t i = 0; i < verts.size(); ++i) {
    const BaryPoint& p = param[i];
    if (p.face >= base_faces.size() || !(side[p.face] > 0)) continue;  // a degenerate base face: no scale
    const Face& F = base_faces[p.face];
    const Vec3 q = base_points[F[0]] * p.b[0] + base_points[F[1]] * p.b[1] + base_points[F[2]] * p.b[2];
    const double r = norm(q - input.points[verts[i]]) / side[p.face];
    sum += mass[verts[i]] * r * r;
    weight += mass[verts[i]];
  }
  return weight > 0 ? std::sqrt(sum / weight) : 0.0;
}

double base_deviation(const TriMesh& input, const BaseDomain& domain) {
  std::vector<uint32_t> verts(input.points.size());
  for (uint32_t v = 0; v < verts.size(); ++v) verts[v] = v;
  if (domain.input_param.size() != verts.size()) return 0.0;
  return relative_deviation(input, vertex_masses(input), verts, domain.input_param, domain.base.points,
                            domain.base.faces);
}

}  // namespace nmc
