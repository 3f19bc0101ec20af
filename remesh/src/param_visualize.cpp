// Pictures of the MAPS base domain (Guskov et al., "Normal Meshes", SIGGRAPH
// 2000, Figure 5, top row): the input coloured by patch, the net of curves,
// and the base mesh, as plain PLY/OBJ files any viewer opens.
#include <cmath>
#include <cstdio>
#include <memory>

#include "nmc/remesh/base_domain.h"

namespace nmc {
namespace {

struct FileCloser {
  void operator()(FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<FILE, FileCloser>;

Status open(const std::string& path, File& f) {
  f.reset(std::fopen(path.c_str(), "w"));
  if (!f) return NMC_FAILURE(kIoError, "cannot write %s", path.c_str());
  return Status::ok();
}

Status finish(const std::string& path, File& f) {
  const bool bad = std::ferror(f.get()) != 0;
  const bool closed = std::fclose(f.release()) == 0;
  if (bad || !closed) return NMC_FAILURE(kIoError, "error writing %s", path.c_str());
  return Status::ok();
}

// A well-spread colour per patch (golden-ratio hue steps).
void patch_colour(uint32_t face, int rgb[3]) {
  const double h = std::fmod(face * 0.6180339887498949, 1.0) * 6.0;
  const double s = 0.55 + 0.35 * ((face * 7919u) % 3) / 2.0, v = 0.95;
  const int i = int(h) % 6;
  const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (i) {
    case 1: r = q, g = v, b = p; break;
    case 2: r = p, g = v, b = t; break;
    case 3: r = p, g = q, b = v; break;
    case 4: r = t, g = p, b = v; break;
    case 5: r = v, g = p, b = q; break;
    default: break;
  }
  rgb[0] = int(r * 255 + 0.5), rgb[1] = int(g * 255 + 0.5), rgb[2] = int(b * 255 + 0.5);
}

}  // namespace

Status write_parameterization_visualization(const TriMesh& input, const BaseDomain& d, const std::string& prefix) {
  {
    const std::string path = prefix + "_patches.ply";
    File f;
    NMC_RETURN_IF_ERROR(open(path, f));
    std::fprintf(f.get(),
                 "ply\nformat ascii 1.0\ncomment input coloured by base face (MAPS patch)\n"
                 "element vertex %zu\nproperty double x\nproperty double y\nproperty double z\n"
                 "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                 "element face %zu\nproperty list uchar int vertex_indices\nend_header\n",
                 input.points.size(), input.faces.size());
    for (size_t v = 0; v < input.points.size(); ++v) {
      int rgb[3] = {128, 128, 128};
      if (v < d.input_param.size()) patch_colour(d.input_param[v].face, rgb);
      if (v < d.input_to_base.size() && d.input_to_base[v] != BaseDomain::kNotBase) rgb[0] = rgb[1] = rgb[2] = 0;
      const Vec3& p = input.points[v];
      std::fprintf(f.get(), "%.9g %.9g %.9g %d %d %d\n", p.x, p.y, p.z, rgb[0], rgb[1], rgb[2]);
    }
    for (const Face& t : input.faces) std::fprintf(f.get(), "3 %u %u %u\n", t[0], t[1], t[2]);
    NMC_RETURN_IF_ERROR(finish(path, f));
  }
  {
    const std::string path = prefix + "_curves.obj";
    File f;
    NMC_RETURN_IF_ERROR(open(path, f));
    std::fprintf(f.get(), "# net of curves: one polyline per base edge\n");
    for (const BaseDomain::Curve& c : d.curves)
      for (const Vec3& p : c.points) std::fprintf(f.get(), "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
    size_t next = 1;
    for (const BaseDomain::Curve& c : d.curves) {
      std::fprintf(f.get(), "l");
      for (size_t i = 0; i < c.points.size(); ++i) std::fprintf(f.get(), " %zu", next + i);
      std::fprintf(f.get(), "\n");
      next += c.points.size();
    }
    NMC_RETURN_IF_ERROR(finish(path, f));
  }
  {
    const std::string path = prefix + "_base.obj";
    File f;
    NMC_RETURN_IF_ERROR(open(path, f));
    std::fprintf(f.get(), "# base domain: %zu vertices, %zu faces\n", d.base.points.size(), d.base.faces.size());
    for (const Vec3& p : d.base.points) std::fprintf(f.get(), "v %.17g %.17g %.17g\n", p.x, p.y, p.z);
    for (const Face& t : d.base.faces) std::fprintf(f.get(), "f %u %u %u\n", t[0] + 1, t[1] + 1, t[2] + 1);
    NMC_RETURN_IF_ERROR(finish(path, f));
  }
  return Status::ok();
}

}  // namespace nmc
