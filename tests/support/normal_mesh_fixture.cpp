#include "normal_mesh_fixture.h"

#include "nmc/codec/base_mesh.h"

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

ExactEncodeInput make_exact_encode_input(const TriMesh& raw, int levels, int position_bits, double pad_fraction,
                                         const std::function<double(const Vec3&)>& offset) {
  BoundingBox box = bounding_box(raw.points);
  const Vec3 pad = (box.max - box.min) * pad_fraction;
  box.min -= pad;
  box.max += pad;
  TriMesh base = raw;
  quantize_mesh_positions(base, make_position_grid(box, position_bits));
  ExactEncodeInput out;
  out.exact = make_exact_normal_mesh(base, levels, offset);
  EncodeInput& in = out.input;
  in.base = std::move(base);
  in.finest_points = out.exact.finest_points;
  in.levels = levels;
  in.input_vertices = out.exact.finest_points.size();
  in.input_faces = out.exact.hierarchy.finest().faces.size();
  in.input_box = box;
  in.position_bits = position_bits;
  return out;
}

}  // namespace nmc::test
