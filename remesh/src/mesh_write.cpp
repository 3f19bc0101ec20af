// Writing OBJ, OFF and binary PLY at full double precision. OpenMesh 9's
// writers go through float positions (BaseExporter::point), which would lose
// half the bits of every coordinate, so these three simple formats are
// written here: %.17g for text (every double prints and reads back exactly),
// IEEE doubles for binary PLY. Faces are written as given, manifold or not.
// Text lines are formatted with std::to_chars (precision 17, general: the
// same characters as printf's %.17g by the standard's definition, at a
// fraction of glibc's cost, 2.7 % of a 5-level remesh) into a buffer written
// in blocks.
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "mesh_io_internal.h"
#include "nmc/remesh/mesh_io.h"

namespace nmc {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};

bool write_ply_body(std::FILE* f, const TriMesh& mesh) {
  static_assert(sizeof(double) == 8 && sizeof(int32_t) == 4, "PLY types");
  // Hosts are little-endian (x86-64, aarch64), as the header says.
  for (const Vec3& p : mesh.points) {
    const double xyz[3] = {p.x, p.y, p.z};
    if (std::fwrite(xyz, sizeof xyz, 1, f) != 1) return false;
  }
  for (const Face& t : mesh.faces) {
    unsigned char rec[13];
    rec[0] = 3;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = static_cast<int32_t>(t[k]);
      std::memcpy(rec + 1 + 4 * k, &v, 4);
    }
    if (std::fwrite(rec, sizeof rec, 1, f) != 1) return false;
  }
  return true;
}

// Text lines, buffered: put() formats into the buffer, which goes to the
// file in blocks of about 1 MiB.
class TextWriter {
 public:
  explicit TextWriter(std::FILE* f) : f_(f) { buf_.reserve(kBlock + 256); }
  bool ok() const { return ok_; }
  void text(const char* s) { buf_.append(s); }
  void number(uint64_t v) {
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    buf_.append(tmp, r.ptr);
  }
  // %.17g; printf itself for a value that is not finite (its spelling).
  void number(double v) {
    char tmp[40];
    if (std::isfinite(v)) {
      const auto r = std::to_chars(tmp, tmp + sizeof tmp, v, std::chars_format::general, 17);
      buf_.append(tmp, r.ptr);
    } else {
      std::snprintf(tmp, sizeof tmp, "%.17g", v);
      buf_.append(tmp);
    }
  }
  // A line: prefix, then three numbers separated by spaces.
  template <class T>
  void line(const char* prefix, T a, T b, T c) {
    text(prefix);
    number(a), text(" "), number(b), text(" "), number(c), text("\n");
    if (buf_.size() >= kBlock) flush();
  }
  bool flush() {
    if (ok_ && !buf_.empty()) ok_ = std::fwrite(buf_.data(), 1, buf_.size(), f_) == buf_.size();
    buf_.clear();
    return ok_;
  }

 private:
  static constexpr size_t kBlock = size_t(1) << 20;
  std::FILE* f_;
  std::string buf_;
  bool ok_ = true;
};

}  // namespace

Status check_mesh_output_path(const std::string& path) {
  const std::string ext = detail::lower_extension(path);
  if (ext != "obj" && ext != "off" && ext != "ply")
    return NMC_FAILURE(kInvalidArgument, "%s: cannot write meshes with extension '%s' (expected .obj, .off or .ply)",
                       path.c_str(), ext.c_str());
  return Status::ok();
}

Status write_mesh(const std::string& path, const TriMesh& mesh) {
  NMC_RETURN_IF_ERROR(check_mesh_output_path(path));
  const std::string ext = detail::lower_extension(path);
  for (size_t f = 0; f < mesh.faces.size(); ++f)
    for (uint32_t v : mesh.faces[f])
      if (v >= mesh.points.size())
        return NMC_FAILURE(kInvalidArgument, "face %zu references vertex %u but the mesh has %zu vertices", f, v,
                           mesh.points.size());
  if (ext == "ply" && mesh.points.size() > static_cast<size_t>(INT32_MAX))
    return NMC_FAILURE(kInvalidArgument, "%s: too many vertices for PLY int indices", path.c_str());

  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), ext == "ply" ? "wb" : "w"));
  if (!f) return NMC_FAILURE(kIoError, "cannot write %s: %s", path.c_str(), std::strerror(errno));
  bool ok = true;
  if (ext == "off") {
    ok = std::fprintf(f.get(), "OFF\n%zu %zu 0\n", mesh.points.size(), mesh.faces.size()) > 0;
    TextWriter w(f.get());
    for (size_t i = 0; w.ok() && i < mesh.points.size(); ++i) w.line("", mesh.points[i].x, mesh.points[i].y, mesh.points[i].z);
    for (size_t i = 0; w.ok() && i < mesh.faces.size(); ++i)
      w.line<uint64_t>("3 ", mesh.faces[i][0], mesh.faces[i][1], mesh.faces[i][2]);
    ok = ok && w.flush();
  } else if (ext == "obj") {
    ok = std::fprintf(f.get(), "# %zu vertices, %zu faces\n", mesh.points.size(), mesh.faces.size()) > 0;
    TextWriter w(f.get());
    for (size_t i = 0; w.ok() && i < mesh.points.size(); ++i)
      w.line("v ", mesh.points[i].x, mesh.points[i].y, mesh.points[i].z);
    for (size_t i = 0; w.ok() && i < mesh.faces.size(); ++i)
      w.line<uint64_t>("f ", uint64_t(mesh.faces[i][0]) + 1, uint64_t(mesh.faces[i][1]) + 1, uint64_t(mesh.faces[i][2]) + 1);
    ok = ok && w.flush();
  } else {
    ok = std::fprintf(f.get(),
                      "ply\nformat binary_little_endian 1.0\ncomment written by nmc\n"
                      "element vertex %zu\nproperty double x\nproperty double y\nproperty double z\n"
                      "element face %zu\nproperty list uchar int vertex_indices\nend_header\n",
                      mesh.points.size(), mesh.faces.size()) > 0 &&
         write_ply_body(f.get(), mesh);
  }
  ok = ok && std::fflush(f.get()) == 0 && !std::ferror(f.get());
  const int close_result = std::fclose(f.release());
  if (!ok || close_result != 0) return NMC_FAILURE(kIoError, "cannot write %s: %s", path.c_str(), std::strerror(errno));
  return Status::ok();
}

}  // namespace nmc
