// Writing OBJ, OFF and binary PLY at full double precision. OpenMesh 9's
// writers go through float positions (BaseExporter::point), which would lose
// half the bits of every coordinate, so these three simple formats are
// written here: %.17g for text (every double prints and reads back exactly),
// IEEE doubles for binary PLY. Faces are written as given, manifold or not.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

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

}  // namespace

Status write_mesh(const std::string& path, const TriMesh& mesh) {
  const std::string ext = detail::lower_extension(path);
  if (ext != "obj" && ext != "off" && ext != "ply")
    return NMC_FAILURE(kInvalidArgument, "%s: cannot write meshes with extension '%s' (expected .obj, .off or .ply)",
                       path.c_str(), ext.c_str());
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
    for (size_t i = 0; ok && i < mesh.points.size(); ++i)
      ok = std::fprintf(f.get(), "%.17g %.17g %.17g\n", mesh.points[i].x, mesh.points[i].y, mesh.points[i].z) > 0;
    for (size_t i = 0; ok && i < mesh.faces.size(); ++i)
      ok = std::fprintf(f.get(), "3 %u %u %u\n", mesh.faces[i][0], mesh.faces[i][1], mesh.faces[i][2]) > 0;
  } else if (ext == "obj") {
    ok = std::fprintf(f.get(), "# %zu vertices, %zu faces\n", mesh.points.size(), mesh.faces.size()) > 0;
    for (size_t i = 0; ok && i < mesh.points.size(); ++i)
      ok = std::fprintf(f.get(), "v %.17g %.17g %.17g\n", mesh.points[i].x, mesh.points[i].y, mesh.points[i].z) > 0;
    for (size_t i = 0; ok && i < mesh.faces.size(); ++i)
      ok = std::fprintf(f.get(), "f %u %u %u\n", mesh.faces[i][0] + 1, mesh.faces[i][1] + 1, mesh.faces[i][2] + 1) > 0;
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
