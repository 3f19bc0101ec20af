// Relative deviation of a base from the input it carries
// (nmc/remesh/base_domain.h, base_deviation): what the automatic base size
// bounds (BaseDomainOptions::automatic_max_deviation).
#include <cmath>

#include "base_deviation.h"

namespace nmc {

std::vector<double> vertex_masses(const TriMesh& input) {
  std::vector<double> mass(input.points.size(), 0.0);
  for (const Face& F : input.faces) {
    const double a = 0.5 * norm(cross(input.points[F[1]] - input.points[F[0]], input.points[F[2]] - input.points[F[0]]));
    for (uint32_t v : F) mass[v] += a / 3;
  }
  return mass;
}

double base_deviation(const TriMesh& input, const BaseDomain& domain) {
  const TriMesh& base = domain.base;
  if (domain.input_param.size() != input.points.size()) return 0.0;
  // Side of the equilateral triangle of a face's area: sqrt(4·area/√3).
  std::vector<double> side(base.faces.size());
  for (size_t f = 0; f < base.faces.size(); ++f) {
    const Face& F = base.faces[f];
    const double area = 0.5 * norm(cross(base.points[F[1]] - base.points[F[0]], base.points[F[2]] - base.points[F[0]]));
    side[f] = std::sqrt(4 * area / std::sqrt(3.0));
  }
  const std::vector<double> mass = vertex_masses(input);
  double sum = 0, weight = 0;
  for (size_t v = 0; v < input.points.size(); ++v) {
    const BaryPoint& p = domain.input_param[v];
    if (p.face >= base.faces.size() || !(side[p.face] > 0)) continue;  // a degenerate base face: no scale
    const Face& F = base.faces[p.face];
    const Vec3 q = base.points[F[0]] * p.b[0] + base.points[F[1]] * p.b[1] + base.points[F[2]] * p.b[2];
    const double r = norm(q - input.points[v]) / side[p.face];
    sum += mass[v] * r * r;
    weight += mass[v];
  }
  return weight > 0 ? std::sqrt(sum / weight) : 0.0;
}

}  // namespace nmc
