// Fuzz target: the mesh readers (remesh/mesh_io.h). Byte 0 picks the format
// (.off, .obj, .ply, .stl); the rest is written to a temporary file of that
// extension, which read_mesh parses (remesh/src/mesh_read_*.cpp) and cleans.
// Properties: never crash; a read that succeeds gives a non-empty mesh with
// finite points and in-range indices, as read_mesh documents;
// validate_closed_manifold and surface_topology never crash and agree.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_support.h"
#include "nmc/remesh/mesh_io.h"

using namespace nmc;

namespace {

std::string temp_base() {
  const char* t = std::getenv("TMPDIR");
  return std::string(t && *t ? t : "/tmp") + "/nmc-mesh-fuzz-" + std::to_string(::getpid());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const char* const kExt[] = {".off", ".obj", ".ply", ".stl"};
  const std::string path = temp_base() + kExt[data[0] % 4];
  {
    FILE* f = std::fopen(path.c_str(), "wb");
    FUZZ_CHECK(f != nullptr);
    if (size > 1) FUZZ_CHECK(std::fwrite(data + 1, 1, size - 1, f) == size - 1);
    std::fclose(f);
  }
  StatusOr<TriMesh> m = read_mesh(path);
  std::remove(path.c_str());
  if (!m.is_ok()) {
    FUZZ_CHECK(!m.status().message().empty());
    return 0;
  }
  FUZZ_CHECK(!m->faces.empty());
  for (const Vec3& p : m->points) FUZZ_CHECK(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  for (const Face& f : m->faces)
    for (uint32_t v : f) FUZZ_CHECK(v < m->points.size());
  SurfaceTopology topo;
  const Status valid = validate_closed_manifold(*m, &topo);
  const SurfaceTopology again = surface_topology(*m);
  FUZZ_CHECK(again.closed_manifold == valid.is_ok());
  if (valid.is_ok()) FUZZ_CHECK(fuzz::is_closed_oriented_finite(*m));
  return 0;
}
