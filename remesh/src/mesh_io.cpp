// Reading mesh files through OpenMesh's readers, and cleaning them.
//
// Reading goes through a raw importer rather than an OpenMesh mesh: OpenMesh's
// own importer refuses faces that would make the mesh non-manifold (or
// silently re-adds them on duplicated vertices), which would hide exactly the
// problems validation has to name. The raw importer keeps the polygon soup as
// the file has it; cleaning and validation then work on index lists.
// Text OFF is parsed here, not by OpenMesh (see read_text_off), and every
// other format is checked structurally before OpenMesh sees it: its readers
// loop, assert or allocate without bound on hostile files (mesh_reader_fuzzer).
#include "nmc/remesh/mesh_io.h"

#include "mesh_io_internal.h"

// OpenMesh's VectorT leaves its elements uninitialised by design, which GCC
// flags when properties are default-constructed; not our code to fix.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/System/omstream.hh>
#pragma GCC diagnostic pop
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <numeric>
#include <tuple>

namespace nmc {
namespace {

using OpenMesh::FaceHandle;
using OpenMesh::HalfedgeHandle;
using OpenMesh::VertexHandle;
using OpenMesh::IO::BaseImporter;

// Collects vertices and polygons exactly as the reader delivers them; every
// attribute setter is a no-op. Handles are plain indices into the lists.
class RawImporter : public BaseImporter {
 public:
  std::vector<Vec3> points;
  std::vector<int64_t> corners;        // vertex index per polygon corner (may be invalid)
  std::vector<size_t> polygon_begin{0};  // polygon i is corners[begin[i], begin[i+1])

  size_t polygon_count() const { return polygon_begin.size() - 1; }

  VertexHandle add_vertex(const OpenMesh::Vec3f& p) override { return push({p[0], p[1], p[2]}); }
  VertexHandle add_vertex(const OpenMesh::Vec3d& p) override { return push({p[0], p[1], p[2]}); }
  VertexHandle add_vertex() override { return push({0, 0, 0}); }
  HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
  FaceHandle add_face(const VHandles& indices) override {
    for (const VertexHandle& v : indices) corners.push_back(v.idx());
    polygon_begin.push_back(corners.size());
    return FaceHandle(static_cast<int>(polygon_count() - 1));
  }
  FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<OpenMesh::Vec3f>&) override {}
  void set_face_texindex(FaceHandle, int) override {}
  void set_point(VertexHandle v, const OpenMesh::Vec3f& p) override {
    if (v.is_valid() && static_cast<size_t>(v.idx()) < points.size()) points[v.idx()] = {p[0], p[1], p[2]};
  }
  void set_halfedge(VertexHandle, HalfedgeHandle) override {}
  void set_normal(VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(VertexHandle, const OpenMesh::Vec3d&) override {}
  void set_color(VertexHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(VertexHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_color(VertexHandle, const OpenMesh::Vec4f&) override {}
  void set_texcoord(VertexHandle, const OpenMesh::Vec2f&) override {}
  void set_status(VertexHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_next(HalfedgeHandle, HalfedgeHandle) override {}
  void set_face(HalfedgeHandle, FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HalfedgeHandle, const OpenMesh::Vec2f&) override {}
  void set_texcoord(VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_texcoord(HalfedgeHandle, const OpenMesh::Vec3f&) override {}
  void set_status(HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4f&) override {}
  void set_status(OpenMesh::EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_normal(FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(FaceHandle, const OpenMesh::Vec3d&) override {}
  void set_color(FaceHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(FaceHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_color(FaceHandle, const OpenMesh::Vec4f&) override {}
  void set_status(FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}
  size_t n_vertices() const override { return points.size(); }
  size_t n_faces() const override { return polygon_count(); }
  size_t n_edges() const override { return 0; }

 private:
  VertexHandle push(const Vec3& p) {
    points.push_back(p);
    return VertexHandle(static_cast<int>(points.size() - 1));
  }
};

// OpenMesh reports problems on omerr/omlog; we report them ourselves in one
// line, so its streams are muted while a reader or writer runs.
class MuteOpenMesh {
 public:
  MuteOpenMesh() : err_(omerr().is_enabled()), log_(omlog().is_enabled()), out_(omout().is_enabled()) {
    omerr().disable();
    omlog().disable();
    omout().disable();
  }
  ~MuteOpenMesh() {
    if (err_) omerr().enable();
    if (log_) omlog().enable();
    if (out_) omout().enable();
  }

 private:
  bool err_, log_, out_;
};

}  // namespace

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
  if (bytes.size() >= 84) {  // binary STL: 80-byte header, count, 50 bytes per triangle
    uint32_t n;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (bytes.size() == 84 + 50 * static_cast<uint64_t>(n)) return "stl";
  }
  if (starts("solid")) return "stl";
  if (starts("v ") || starts("#") || starts("o ") || starts("g ") || starts("mtllib")) return "obj";
  return "";
}

// Writes bytes to a new temporary file with the given extension (OpenMesh
// chooses its reader by file name).
StatusOr<std::string> write_temp_file(const std::string& bytes, const std::string& ext) {
  const char* tmpdir = std::getenv("TMPDIR");
  std::string templ = std::string(tmpdir && *tmpdir ? tmpdir : "/tmp") + "/nmc-mesh-XXXXXX." + ext;
  std::vector<char> name(templ.begin(), templ.end());
  name.push_back('\0');
  const int fd = ::mkstemps(name.data(), static_cast<int>(ext.size() + 1));
  if (fd < 0) return NMC_FAILURE(kIoError, "cannot create a temporary file: %s", std::strerror(errno));
  const bool ok = ::write(fd, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size());
  ::close(fd);
  if (!ok) {
    std::remove(name.data());
    return NMC_FAILURE(kIoError, "cannot write a temporary file");
  }
  return std::string(name.data());
}

// Reads stdin into a temporary file with the sniffed extension.
StatusOr<std::string> stdin_to_temp_file(std::string* temp_path) {
  std::string bytes((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
  if (bytes.empty()) return NMC_FAILURE(kCorrupt, "standard input: mesh is empty");
  const std::string ext = sniff_format(bytes);
  if (ext.empty()) return NMC_FAILURE(kInvalidArgument, "standard input: unrecognised mesh format (expected OBJ, OFF, PLY or STL)");
  NMC_ASSIGN_OR_RETURN(*temp_path, write_temp_file(bytes, ext));
  return ext;
}

// True if `exact` holds the same vertices as OpenMesh's float positions:
// each coordinate rounds to the same float, give or take one ulp (a decimal
// rounded to float directly can differ from one rounded via double).
bool agrees_to_float_precision(const std::vector<Vec3>& exact, const std::vector<Vec3>& floats) {
  if (exact.size() != floats.size()) return false;
  for (size_t v = 0; v < exact.size(); ++v)
    for (int k = 0; k < 3; ++k) {
      const float a = static_cast<float>(exact[v][k]), b = static_cast<float>(floats[v][k]);
      if (a != b && std::nextafter(a, b) != b) return false;
    }
  return true;
}

// Surface-preserving cleaning of a polygon soup into a triangle mesh; see
// MeshCleanReport. Indices were checked to be in range.
TriMesh clean(const RawImporter& raw, bool corners_pre_merged, MeshCleanReport& report) {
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
  if (corners_pre_merged) {
    // OpenMesh's STL reader already merged the three corners it reads per
    // triangle into shared vertices; count those merges too.
    const size_t stored_corners = 3 * raw.polygon_count();
    if (stored_corners > n) report.merged_vertices += stored_corners - n;
  }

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

}  // namespace

StatusOr<TriMesh> read_mesh(const std::string& path, MeshCleanReport* report) {
  std::string file = path, temp, ext;
  if (path == "-") {
    NMC_ASSIGN_OR_RETURN(ext, stdin_to_temp_file(&temp));
    file = temp;
  } else {
    ext = detail::lower_extension(path);
    if (!readable_extension(ext))
      return NMC_FAILURE(kInvalidArgument, "%s: unknown mesh file extension '%s' (expected .obj, .off, .ply or .stl)",
                         path.c_str(), ext.c_str());
    std::ifstream probe(path, std::ios::binary);
    if (!probe) return NMC_FAILURE(kIoError, "cannot open %s: %s", path.c_str(), std::strerror(errno));
    probe.seekg(0, std::ios::end);
    if (probe.tellg() <= 0) return NMC_FAILURE(kCorrupt, "%s: mesh is empty (the file has no bytes)", path.c_str());
  }
  struct RemoveTemp {
    std::string p;
    ~RemoveTemp() {
      if (!p.empty()) std::remove(p.c_str());
    }
  } remove_temp{temp};
  const char* name = path == "-" ? "standard input" : path.c_str();

  if (ext == "ply") {
    // OpenMesh reads zeros past the end of a short binary PLY; catch that first.
    // Only a header this parser understands goes on to OpenMesh (see read_ply_layout).
    detail::PlyLayout layout;
    if (!detail::read_ply_layout(file, &layout))
      return NMC_FAILURE(kCorrupt, "%s: malformed PLY header (expected 'ply', 'format', 'element' and "
                         "'property' lines of plain text up to 'end_header')", name);
    const std::string why = detail::binary_ply_truncation(layout);
    if (!why.empty()) return NMC_FAILURE(kCorrupt, "%s: truncated binary PLY: %s", name, why.c_str());
    const std::string ascii_why = detail::ascii_ply_structure_problem(file, layout);
    if (!ascii_why.empty()) return NMC_FAILURE(kCorrupt, "%s: malformed ASCII PLY: %s", name, ascii_why.c_str());
  }
  if (ext == "obj") {
    const std::string why = detail::obj_structure_problem(file);
    if (!why.empty()) return NMC_FAILURE(kCorrupt, "%s: malformed OBJ: %s", name, why.c_str());
  }
  RawImporter raw;
  bool ok = true;
  if (ext == "off") {
    const std::string why = detail::read_text_off(file, &raw.points, &raw.corners, &raw.polygon_begin);
    if (!why.empty()) return NMC_FAILURE(kCorrupt, "%s: malformed OFF: %s", name, why.c_str());
  } else {
    MuteOpenMesh mute;
    OpenMesh::IO::Options options;  // positions and faces only
    ok = OpenMesh::IO::IOManager().read(file, raw, options);
  }
  // Full-precision coordinates where the file has them (OpenMesh 9 reads floats;
  // read_text_off already gave OFF's at double precision).
  std::vector<Vec3> exact;
  const bool have_exact = ext != "off" && detail::read_double_coordinates(file, ext, &exact);
  auto first_non_finite = [](const std::vector<Vec3>& points) -> size_t {
    for (size_t v = 0; v < points.size(); ++v)
      if (!std::isfinite(points[v].x) || !std::isfinite(points[v].y) || !std::isfinite(points[v].z)) return v;
    return points.size();
  };
  // Checked before OpenMesh's verdict: its text readers may fail on "nan".
  if (have_exact && first_non_finite(exact) < exact.size())
    return NMC_FAILURE(kCorrupt, "%s: vertex %zu has a non-finite coordinate", name, first_non_finite(exact));
  std::string upper = ext;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (!ok) return NMC_FAILURE(kCorrupt, "%s: cannot parse the file as %s", name, upper.c_str());
  if (raw.polygon_count() == 0)
    return NMC_FAILURE(kCorrupt, "%s: mesh is empty (%zu vertices, no faces)", name, raw.points.size());
  if (have_exact && agrees_to_float_precision(exact, raw.points)) raw.points.swap(exact);
  if (first_non_finite(raw.points) < raw.points.size())
    return NMC_FAILURE(kCorrupt, "%s: vertex %zu has a non-finite coordinate", name, first_non_finite(raw.points));
  for (size_t f = 0; f < raw.polygon_count(); ++f)
    for (size_t k = raw.polygon_begin[f]; k < raw.polygon_begin[f + 1]; ++k)
      if (raw.corners[k] < 0 || raw.corners[k] >= static_cast<int64_t>(raw.points.size()))
        return NMC_FAILURE(kCorrupt, "%s: face %zu references vertex %lld but the mesh has %zu vertices", name, f,
                           static_cast<long long>(raw.corners[k]), raw.points.size());

  MeshCleanReport local;
  TriMesh mesh = clean(raw, ext == "stl", local);
  if (report) *report = local;
  if (mesh.faces.empty()) return NMC_FAILURE(kCorrupt, "%s: mesh is empty (every face is degenerate)", name);
  return mesh;
}

}  // namespace nmc
