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

bool relative_distance(const Vec3& p0, const Vec3& p1, const Vec3& p2, const double* b, const Vec3& x, double& r) {
  const double area = 0.5 * norm(cross(p1 - p0, p2 - p0));
  const double side = std::sqrt(4 * area / std::sqrt(3.0));
  if (!(side > 0)) return false;
  r = norm(p0 * b[0] + p1 * b[1] + p2 * b[2] - x) / side;
  return true;
}

double base_deviation(const TriMesh& input, const BaseDomain& domain) {
  const TriMesh& base = domain.base;
  if (domain.input_param.size() != input.points.size()) return 0.0;
  const std::vector<double> mass = vertex_masses(input);
  double sum = 0, weight = 0;
  for (size_t v = 0; v < input.points.size(); ++v) {
    const BaryPoint& p = domain.input_param[v];
    if (p.face >= base.faces.size()) continue;
    const Face& F = base.faces[p.face];
    double r = 0;
    if (!relative_distance(base.points[F[0]], base.points[F[1]], base.points[F[2]], p.b, input.points[v], r))
      continue;  // a degenerate base face: no scale
    sum += mass[v] * r * r;
    weight += mass[v];
  }
  return weight > 0 ? std::sqrt(sum / weight) : 0.0;
}

}  // namespace nmc
