#include "shapes.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <utility>

namespace nmc::test {

TriMesh tetrahedron() {
  TriMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

TriMesh icosahedron() {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  TriMesh m;
  const double raw[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                             {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& r : raw) {
    Vec3 p(r[0], r[1], r[2]);
    m.points.push_back(p / norm(p));
  }
  m.faces = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  return m;
}

TriMesh subdivide_midpoint(const TriMesh& mesh) {
  TriMesh out;
  out.points = mesh.points;
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
  auto midpoint = [&](uint32_t a, uint32_t b) {
    auto key = std::minmax(a, b);
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    const uint32_t id = static_cast<uint32_t>(out.points.size());
    out.points.push_back((mesh.points[a] + mesh.points[b]) * 0.5);
    mid.emplace(key, id);
    return id;
  };
  for (const Face& f : mesh.faces) {
    const uint32_t a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
    out.faces.push_back({f[0], a, c});
    out.faces.push_back({f[1], b, a});
    out.faces.push_back({f[2], c, b});
    out.faces.push_back({a, b, c});
  }
  return out;
}

TriMesh icosphere(int subdivisions, double radius) {
  TriMesh m = icosahedron();
  for (int i = 0; i < subdivisions; ++i) m = subdivide_midpoint(m);
  for (Vec3& p : m.points) p = p * (radius / norm(p));
  return m;
}

TriMesh torus(int n, int k, double R, double r) {
  TriMesh m;
  const double two_pi = 2.0 * M_PI;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j) {
      const double u = two_pi * i / n, v = two_pi * j / k;
      m.points.emplace_back((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  auto id = [&](int i, int j) { return static_cast<uint32_t>(((i + n) % n) * k + (j + k) % k); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

TriMesh voxel_surface(const std::vector<std::array<int, 3>>& cells) {
  std::set<std::array<int, 3>> filled(cells.begin(), cells.end());
  TriMesh m;
  std::map<std::array<int, 3>, uint32_t> ids;
  auto vid = [&](int x, int y, int z) {
    std::array<int, 3> key{x, y, z};
    auto it = ids.find(key);
    if (it != ids.end()) return it->second;
    const uint32_t id = static_cast<uint32_t>(m.points.size());
    m.points.emplace_back(x, y, z);
    ids.emplace(key, id);
    return id;
  };
  // For each axis and direction, the quad of the cell face, listed so that its
  // normal points out of the cell (counter-clockwise seen from outside).
  for (const auto& c : filled) {
    for (int axis = 0; axis < 3; ++axis)
      for (int dir = 0; dir < 2; ++dir) {
        std::array<int, 3> nb = c;
        nb[axis] += dir ? 1 : -1;
        if (filled.count(nb)) continue;
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        std::array<int, 3> corner[4];
        for (int q = 0; q < 4; ++q) {
          corner[q] = c;
          corner[q][axis] += dir;
        }
        corner[1][u] += 1;
        corner[2][u] += 1;
        corner[2][v] += 1;
        corner[3][v] += 1;
        uint32_t q[4];
        for (int i = 0; i < 4; ++i) q[i] = vid(corner[i][0], corner[i][1], corner[i][2]);
        if (dir) {
          m.faces.push_back({q[0], q[1], q[2]});
          m.faces.push_back({q[0], q[2], q[3]});
        } else {
          m.faces.push_back({q[0], q[2], q[1]});
          m.faces.push_back({q[0], q[3], q[2]});
        }
      }
  }
  return m;
}

void laplacian_smooth(TriMesh& mesh, int iterations, double lambda) {
  std::vector<std::set<uint32_t>> nbrs(mesh.points.size());
  for (const Face& f : mesh.faces)
    for (int i = 0; i < 3; ++i) {
      nbrs[f[i]].insert(f[(i + 1) % 3]);
      nbrs[f[i]].insert(f[(i + 2) % 3]);
    }
  for (int it = 0; it < iterations; ++it) {
    std::vector<Vec3> next = mesh.points;
    for (size_t v = 0; v < mesh.points.size(); ++v) {
      if (nbrs[v].empty()) continue;
      Vec3 avg;
      for (uint32_t n : nbrs[v]) avg += mesh.points[n];
      avg = avg / static_cast<double>(nbrs[v].size());
      next[v] = mesh.points[v] + (avg - mesh.points[v]) * lambda;
    }
    mesh.points = std::move(next);
  }
}

TriMesh genus_slab(int holes, int subdivisions, int smoothing_iterations) {
  std::vector<std::array<int, 3>> cells;
  const int width = 2 * holes + 1;
  for (int x = 0; x < width; ++x)
    for (int y = 0; y < 3; ++y) {
      const bool hole = y == 1 && x % 2 == 1;
      if (!hole) cells.push_back({x, y, 0});
    }
  TriMesh m = voxel_surface(cells);
  for (int i = 0; i < subdivisions; ++i) {
    m = subdivide_midpoint(m);
    laplacian_smooth(m, smoothing_iterations);
  }
  return m;
}

TriMesh bumpy_sphere(int subdivisions, double amplitude, double frequency) {
  TriMesh m = icosphere(subdivisions);
  for (Vec3& p : m.points) {
    const double r = 1.0 + amplitude * std::sin(frequency * p.x) * std::sin(frequency * p.y) * std::sin(frequency * p.z);
    p = p * r;
  }
  return m;
}

TriMesh translated(TriMesh mesh, const Vec3& offset) {
  for (Vec3& p : mesh.points) p += offset;
  return mesh;
}

TriMesh merged(const TriMesh& a, const TriMesh& b) {
  TriMesh m = a;
  const uint32_t off = static_cast<uint32_t>(a.points.size());
  m.points.insert(m.points.end(), b.points.begin(), b.points.end());
  for (const Face& f : b.faces) m.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
  return m;
}

TriMesh two_components(int subdivisions) {
  const int segs = 8 << subdivisions;
  return merged(icosphere(subdivisions), translated(torus(segs, segs / 2), Vec3(3.0, 0, 0)));
}

}  // namespace nmc::test
