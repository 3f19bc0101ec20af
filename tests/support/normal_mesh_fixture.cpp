#include "normal_mesh_fixture.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace nmc::test {

ExactNormalMesh make_exact_normal_mesh(const TriMesh& base, int levels, const std::function<double(const Vec3&)>& offset) {
  StatusOr<Hierarchy> h = build_hierarchy(base.faces, static_cast<uint32_t>(base.points.size()), levels);
  if (!h.is_ok()) throw std::runtime_error("make_exact_normal_mesh: " + h.status().to_string());
  ExactNormalMesh out;
  out.hierarchy = std::move(h).value();
  out.mesh.base = base;
  out.mesh.levels = levels;
  out.mesh.details.resize(levels);
  std::vector<Vec3> points = base.points;
  for (int j = 0; j < levels; ++j) {
    const Level& level = out.hierarchy.levels[j];
    std::vector<Vec3>& d = out.mesh.details[j];
    d.resize(level.edge_count());
    for (uint32_t e = 0; e < level.edge_count(); ++e) d[e] = Vec3(offset(butterfly_predict(level, points, e)), 0, 0);
    synthesize_level(out.hierarchy, j, d, points);
  }
  out.finest_points = std::move(points);
  return out;
}

std::function<double(const Vec3&)> smooth_offset(double amplitude, double frequency) {
  return [=](const Vec3& p) {
    return amplitude * std::sin(frequency * p.x) * std::cos(frequency * p.y) * std::cos(frequency * p.z);
  };
}

}  // namespace nmc::test
