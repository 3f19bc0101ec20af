// Reading mesh files with this project's parsers (mesh_io_internal.h), and
// cleaning them.
//
// The parsers keep the polygon soup as the file has it, rather than building
// an OpenMesh mesh: OpenMesh's importer refuses faces that would make the
// mesh non-manifold (or silently re-adds them on duplicated vertices), which
// would hide exactly the problems validation has to name. Cleaning and
// validation then work on index lists.
#include "nmc/remesh/mesh_io.h"

#include "mesh_io_internal.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <numeric>
#include <tuple>

namespace nmc {

std::string detail::lower_extension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

namespace {

bool readable_extension(const std::string& ext) {
  return ext == "obj" || ext == "off" || ext == "ply" || ext == "stl";
}

// Format of a stream from its first bytes: "off", "ply", "stl", "obj" or "".
std::string sniff_format(const std::string& bytes) {
  const std::string head = bytes.substr(0, std::min<size_t>(bytes.size(), 512));
  size_t i = head.find_first_not_of(" \t\r\n");
  const std::string start = i == std::string::npos ? "" : head.substr(i);
  auto starts = [&](const char* s) { return start.compare(0, std::strlen(s), s) == 0; };
  if (starts("ply")) return "ply";
  if (starts("OFF") || starts("COFF") || starts("NOFF") || starts("CNOFF") || starts("STOFF")) return "off";
  uint32_t triangles = 0;
  if (detail::is_binary_stl(bytes, &triangles)) return "stl";
  if (starts("solid")) return "stl";
  if (starts("v ") || starts("#") || starts("o ") || starts("g ") || starts("mtllib")) return "obj";
  return "";
}

// Surface-preserving cleaning of a polygon soup into a triangle mesh; see
// MeshCleanReport. Indices were checked to be in range.
TriMesh clean(const detail::PolygonSoup& raw, MeshCleanReport& report) {
  const size_t n = raw.points.size();
  // Merge exactly coincident positions into the lowest index among them.
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  auto key = [&](uint32_t i) { return std::make_tuple(raw.points[i].x, raw.points[i].y, raw.points[i].z); };
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key(a) < key(b); });
  std::vector<uint32_t> rep(n);
  size_t merged_here = 0;
  for (size_t i = 0; i < n; ++i) {
    if (i > 0 && raw.points[order[i]] == raw.points[order[i - 1]]) {
      rep[order[i]] = rep[order[i - 1]];
      ++merged_here;
    } else {
      rep[order[i]] = order[i];
    }
  }
  report.merged_vertices += merged_here;

  // Triangulate (fan), drop faces with fewer than three distinct corners.
  std::vector<Face> tris;
  tris.reserve(raw.polygon_count());
  for (size_t p = 0; p < raw.polygon_count(); ++p) {
    const size_t b = raw.polygon_begin[p], e = raw.polygon_begin[p + 1];
    if (e - b > 3) ++report.triangulated_polygons;
    if (e - b < 3) {
      ++report.dropped_degenerate_faces;
      continue;
    }
    for (size_t k = b + 1; k + 1 < e; ++k) {
      const Face f = {rep[raw.corners[b]], rep[raw.corners[k]], rep[raw.corners[k + 1]]};
      if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) {
        ++report.dropped_degenerate_faces;
        continue;
      }
      tris.push_back(f);
    }
  }

  // Drop repeated faces (same three vertices, either orientation), keeping the first.
  std::vector<size_t> by_set(tris.size());
  std::iota(by_set.begin(), by_set.end(), size_t{0});
  auto sorted = [&](size_t i) {
    Face f = tris[i];
    std::sort(f.begin(), f.end());
    return f;
  };
  std::stable_sort(by_set.begin(), by_set.end(), [&](size_t a, size_t b) { return sorted(a) < sorted(b); });
  std::vector<bool> keep(tris.size(), true);
  for (size_t i = 1; i < by_set.size(); ++i) {
    if (sorted(by_set[i]) == sorted(by_set[i - 1])) {
      keep[by_set[i]] = false;
      ++report.dropped_duplicate_faces;
    }
  }

  // Keep only referenced vertices, in their original order.
  std::vector<uint32_t> new_index(n, UINT32_MAX);
  for (size_t i = 0; i < tris.size(); ++i)
    if (keep[i])
      for (uint32_t v : tris[i]) new_index[v] = 0;
  TriMesh mesh;
  for (size_t v = 0; v < n; ++v) {
    if (new_index[v] == UINT32_MAX) continue;
    new_index[v] = static_cast<uint32_t>(mesh.points.size());
    mesh.points.push_back(raw.points[v]);
  }
  // Vertices merged into another were not lost; only truly unused ones count.
  report.unreferenced_vertices_removed = n - merged_here - mesh.points.size();
  for (size_t i = 0; i < tris.size(); ++i)
    if (keep[i]) mesh.faces.push_back({new_index[tris[i][0]], new_index[tris[i][1]], new_index[tris[i][2]]});
  return mesh;
}

// Reads all of a file; the parsers work on its bytes.
Status read_file_bytes(const std::string& path, std::string* bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NMC_FAILURE(kIoError, "cannot open %s: %s", path.c_str(), std::strerror(errno));
  bytes->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (in.bad()) return NMC_FAILURE(kIoError, "cannot read %s", path.c_str());
  return Status::ok();
}

size_t first_non_finite(const std::vector<Vec3>& points) {
  for (size_t v = 0; v < points.size(); ++v)
    if (!std::isfinite(points[v].x) || !std::isfinite(points[v].y) || !std::isfinite(points[v].z)) return v;
  return points.size();
}

}  // namespace

StatusOr<TriMesh> read_mesh(const std::string& path, MeshCleanReport* report) {
  std::string bytes, ext;
  const char* name = path == "-" ? "standard input" : path.c_str();
  if (path == "-") {
    bytes.assign(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
    if (bytes.empty()) return NMC_FAILURE(kCorrupt, "standard input: mesh is empty");
    ext = sniff_format(bytes);
    if (ext.empty())
      return NMC_FAILURE(kInvalidArgument, "standard input: unrecognised mesh format (expected OBJ, OFF, PLY or STL)");
  } else {
    ext = detail::lower_extension(path);
    if (!readable_extension(ext))
      return NMC_FAILURE(kInvalidArgument, "%s: unknown mesh file extension '%s' (expected .obj, .off, .ply or .stl)",
                         path.c_str(), ext.c_str());
    NMC_RETURN_IF_ERROR(read_file_bytes(path, &bytes));
    if (bytes.empty()) return NMC_FAILURE(kCorrupt, "%s: mesh is empty (the file has no bytes)", name);
  }

  detail::PolygonSoup raw;
  const std::string why = ext == "off"   ? detail::read_off(bytes, &raw)
                          : ext == "ply" ? detail::read_ply(bytes, &raw)
                          : ext == "obj" ? detail::read_obj(bytes, &raw)
                                         : detail::read_stl(bytes, &raw);
  if (!why.empty()) return NMC_FAILURE(kCorrupt, "%s: %s", name, why.c_str());
  if (raw.polygon_count() == 0)
    return NMC_FAILURE(kCorrupt, "%s: mesh is empty (%zu vertices, no faces)", name, raw.points.size());
  if (first_non_finite(raw.points) < raw.points.size())
    return NMC_FAILURE(kCorrupt, "%s: vertex %zu has a non-finite coordinate", name, first_non_finite(raw.points));
  for (size_t f = 0; f < raw.polygon_count(); ++f)
    for (size_t k = raw.polygon_begin[f]; k < raw.polygon_begin[f + 1]; ++k)
      if (raw.corners[k] < 0 || raw.corners[k] >= static_cast<int64_t>(raw.points.size()))
        return NMC_FAILURE(kCorrupt, "%s: face %zu references vertex %lld but the mesh has %zu vertices", name, f,
                           static_cast<long long>(raw.corners[k]), raw.points.size());

  MeshCleanReport local;
  TriMesh mesh = clean(raw, local);
  if (report) *report = local;
  if (mesh.faces.empty()) return NMC_FAILURE(kCorrupt, "%s: mesh is empty (every face is degenerate)", name);
  return mesh;
}

}  // namespace nmc
