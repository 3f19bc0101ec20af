// Mesh files through OpenMesh: round trips, STL vertex merging, cleaning
// counts, and topology (components, genus) of the generated shapes.
#include <catch2/catch.hpp>

#include "temp_dir.h"
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <string>

#include "nmc/remesh.h"
#include "shapes.h"

using namespace nmc;
using nmc::test::TempDir;
using nmc::test::slurp;

namespace {


void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

float as_float(double x) { return static_cast<float>(x); }

void write_ascii_stl(const std::string& path, const TriMesh& m) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f, "solid test\n");
  for (const Face& t : m.faces) {
    std::fprintf(f, " facet normal 0 0 0\n  outer loop\n");
    for (uint32_t v : t)
      std::fprintf(f, "   vertex %.9g %.9g %.9g\n", as_float(m.points[v].x), as_float(m.points[v].y),
                   as_float(m.points[v].z));
    std::fprintf(f, "  endloop\n endfacet\n");
  }
  std::fprintf(f, "endsolid test\n");
  std::fclose(f);
}

void write_binary_stl(const std::string& path, const TriMesh& m) {
  std::ofstream f(path, std::ios::binary);
  char header[80] = "binary stl written by test_mesh_io";
  f.write(header, 80);
  const uint32_t n = static_cast<uint32_t>(m.faces.size());
  f.write(reinterpret_cast<const char*>(&n), 4);
  for (const Face& t : m.faces) {
    float data[12] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) data[3 + 3 * k + c] = as_float(m.points[t[k]][c]);
    f.write(reinterpret_cast<const char*>(data), sizeof data);
    const uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

// Same faces in the same order whose corners sit at the same positions, up to
// `tolerance` (absolute). Works whatever the vertex numbering.
void require_same_surface(const TriMesh& a, const TriMesh& b, double tolerance) {
  REQUIRE(a.faces.size() == b.faces.size());
  double worst = 0;
  for (size_t f = 0; f < a.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Vec3 d = a.points[a.faces[f][k]] - b.points[b.faces[f][k]];
      worst = std::max({worst, std::abs(d.x), std::abs(d.y), std::abs(d.z)});
    }
  CHECK(worst <= tolerance);
}

struct NamedShape {
  const char* name;
  TriMesh mesh;
};

std::vector<NamedShape> shapes() {
  return {{"icosphere", test::icosphere(2)},
          {"torus", test::torus(24, 12)},
          {"genus_slab(3)", test::genus_slab(3, 1, 4)},
          {"bumpy_sphere", test::bumpy_sphere(2)},
          {"two_components", test::two_components(1)}};
}

}  // namespace

TEST_CASE("OBJ, OFF and PLY round trips keep positions exactly and connectivity") {
  TempDir dir("nmc-test-mesh-io");
  for (const NamedShape& s : shapes()) {
    for (const char* ext : {"obj", "off", "ply"}) {
      INFO(s.name << " as ." << ext);
      const std::string path = dir.file(std::string("m.") + ext);
      REQUIRE(write_mesh(path, s.mesh).is_ok());
      MeshCleanReport report;
      StatusOr<TriMesh> back = read_mesh(path, &report);
      REQUIRE(back.is_ok());
      // Our writers store full doubles (17 digits or binary doubles): nothing is lost.
      REQUIRE(back->points.size() == s.mesh.points.size());
      double worst = 0;
      for (size_t v = 0; v < s.mesh.points.size(); ++v)
        worst = std::max(worst, norm(back->points[v] - s.mesh.points[v]));
      CHECK(worst == 0.0);
      CHECK(back->faces == s.mesh.faces);
      CHECK(report.merged_vertices == 0);
      CHECK(report.dropped_duplicate_faces == 0);
      CHECK(report.dropped_degenerate_faces == 0);
      CHECK(report.triangulated_polygons == 0);
      CHECK(report.unreferenced_vertices_removed == 0);
    }
  }
}

TEST_CASE("OBJ and OFF text is exactly printf's %.17g, whatever the values") {
  // write_mesh formats with std::to_chars; the files must keep the bytes the
  // printf writer gave (outputs are compared byte for byte across versions).
  TempDir dir("nmc-test-mesh-text");
  TriMesh m;
  const double tricky[] = {0.0, -0.0, 1.0, -1.0, 0.1, 1.0 / 3.0, 2.0 / 3.0, 1e-300, -4.9406564584124654e-324,
                           2.2250738585072014e-308, 1.7976931348623157e308, 123456789012345678.0, 1e16, 1e17,
                           9.9999999999999995e-5, 1e-4, 0.5e-5, 100.0, 12345.678901234567, -3.0e21};
  for (double a : tricky) m.points.push_back(Vec3(a, -a * 7.25, a / 3));
  uint32_t state = 12345;  // plus pseudo-random doubles over many exponents
  for (int i = 0; i < 20000; ++i) {  // over 1 MiB of text: several blocks
    double v[3];
    for (double& x : v) {
      state = state * 1664525u + 1013904223u;
      const double mant = double(state) / 4294967296.0 - 0.5;
      state = state * 1664525u + 1013904223u;
      x = std::ldexp(mant, int(state >> 24) % 120 - 60);
    }
    m.points.push_back(Vec3(v[0], v[1], v[2]));
  }
  for (uint32_t i = 0; i + 2 < m.points.size(); i += 3) m.faces.push_back({i, i + 1, i + 2});
  std::string obj = "# " + std::to_string(m.points.size()) + " vertices, " + std::to_string(m.faces.size()) + " faces\n";
  std::string off = "OFF\n" + std::to_string(m.points.size()) + " " + std::to_string(m.faces.size()) + " 0\n";
  char line[128];
  for (const Vec3& p : m.points) {
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g\n", p.x, p.y, p.z);
    obj += std::string("v ") + line;
    off += line;
  }
  for (const Face& f : m.faces) {
    std::snprintf(line, sizeof line, "f %u %u %u\n", f[0] + 1, f[1] + 1, f[2] + 1);
    obj += line;
    std::snprintf(line, sizeof line, "3 %u %u %u\n", f[0], f[1], f[2]);
    off += line;
  }
  REQUIRE(write_mesh(dir.file("m.obj"), m).is_ok());
  REQUIRE(write_mesh(dir.file("m.off"), m).is_ok());
  CHECK(slurp(dir.file("m.obj")) == obj);
  CHECK(slurp(dir.file("m.off")) == off);
}

TEST_CASE("STL in (ASCII and binary): corners are merged back into shared vertices") {
  TempDir dir("nmc-test-mesh-io");
  for (const NamedShape& s : shapes()) {
    for (bool binary : {false, true}) {
      INFO(s.name << (binary ? " binary" : " ascii") << " STL");
      const std::string path = dir.file("m.stl");
      if (binary) write_binary_stl(path, s.mesh);
      else write_ascii_stl(path, s.mesh);
      MeshCleanReport report;
      StatusOr<TriMesh> back = read_mesh(path, &report);
      REQUIRE(back.is_ok());
      CHECK(back->points.size() == s.mesh.points.size());
      CHECK(report.merged_vertices == 3 * s.mesh.faces.size() - s.mesh.points.size());
      // STL stores floats.
      require_same_surface(*back, s.mesh, 1e-6);
      SurfaceTopology before, after;
      REQUIRE(validate_closed_manifold(s.mesh, &before).is_ok());
      REQUIRE(validate_closed_manifold(*back, &after).is_ok());
      CHECK(after.genus_per_component == before.genus_per_component);
      CHECK(after.edges == before.edges);
    }
  }
}

TEST_CASE("ASCII PLY and float-valued files are read through OpenMesh") {
  TempDir dir("nmc-test-mesh-io");
  write_text(dir.file("t.ply"),
             "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
             "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
             "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  StatusOr<TriMesh> m = read_mesh(dir.file("t.ply"));
  REQUIRE(m.is_ok());
  CHECK(m->points.size() == 4);
  CHECK(m->faces.size() == 4);
  CHECK(m->points[1] == Vec3(1, 0, 0));
  CHECK(validate_closed_manifold(*m).is_ok());
}

TEST_CASE("genus and components of the generated shapes") {
  SurfaceTopology t;
  REQUIRE(validate_closed_manifold(test::icosphere(2), &t).is_ok());
  CHECK(t.components == 1);
  CHECK(t.genus == 0);
  CHECK(t.closed_manifold);
  CHECK(t.vertices == 162);
  CHECK(t.edges == 480);
  CHECK(t.faces == 320);

  REQUIRE(validate_closed_manifold(test::torus(24, 12), &t).is_ok());
  CHECK(t.genus == 1);

  REQUIRE(validate_closed_manifold(test::genus_slab(3), &t).is_ok());
  CHECK(t.components == 1);
  CHECK(t.genus == 3);

  REQUIRE(validate_closed_manifold(test::two_components(1), &t).is_ok());
  CHECK(t.components == 2);
  CHECK(t.genus_per_component == std::vector<int>{0, 1});  // sphere first, then the torus
  CHECK(t.genus == 1);

  const SurfaceTopology s = surface_topology(test::bumpy_sphere(3));
  CHECK(s.closed_manifold);
  CHECK(s.genus == 0);
}

TEST_CASE("cleaning: polygons, duplicates, degenerate faces and unused vertices are counted") {
  TempDir dir("nmc-test-mesh-io");
  // A unit cube of quads, one quad repeated (reversed), one triangle with a
  // repeated corner, vertex 8 unused and vertex 9 a copy of vertex 0.
  write_text(dir.file("cube.off"),
             "OFF\n10 9 0\n"
             "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n5 5 5\n0 0 0\n"
             "4 9 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n"
             "4 4 7 6 5\n3 0 0 1\n3 1 9 0\n");
  MeshCleanReport r;
  StatusOr<TriMesh> m = read_mesh(dir.file("cube.off"), &r);
  REQUIRE(m.is_ok());
  CHECK(r.triangulated_polygons == 7);
  CHECK(r.merged_vertices == 1);
  CHECK(r.dropped_degenerate_faces == 2);  // (0 0 1) and (1 9 0) once 9 is merged into 0
  CHECK(r.dropped_duplicate_faces == 2);   // the reversed top quad's two triangles
  CHECK(r.unreferenced_vertices_removed == 1);
  CHECK(m->points.size() == 8);
  CHECK(m->faces.size() == 12);
  SurfaceTopology t;
  CHECK(validate_closed_manifold(*m, &t).is_ok());
  CHECK(t.genus == 0);
}

TEST_CASE("validation names the problem and where") {
  const TriMesh tet = [] {
    TriMesh m;
    m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    return m;
  }();
  REQUIRE(validate_closed_manifold(tet).is_ok());
  auto message = [](const TriMesh& m) { return validate_closed_manifold(m).message(); };

  TriMesh m = tet;
  m.faces[3] = {1, 3, 2};
  CHECK(message(m) == "inconsistent orientation at edge between vertices 1 and 2");
  m = tet;
  m.faces.pop_back();
  CHECK(message(m) == "boundary edge between vertices 1 and 2 (open surfaces are not supported yet)");
  m = tet;
  m.faces[1][2] = 7;
  CHECK(message(m) == "face 1 references vertex 7 but the mesh has 4 vertices");
  m = tet;
  m.points[2].y = std::nan("");
  CHECK(message(m) == "vertex 2 has a non-finite coordinate");
  m = tet;
  m.points.push_back({2, 2, 2});
  CHECK(message(m) == "vertex 4 is not used by any face");
  CHECK(message(TriMesh()) == "mesh is empty");
  // Two tetrahedra sharing vertex 0 only: every edge is fine, vertex 0 is not.
  m = tet;
  m.points.insert(m.points.end(), {{-1, 0, 0}, {0, -1, 0}, {0, 0, -1}});
  for (Face f : tet.faces) {
    for (uint32_t& v : f)
      if (v != 0) v += 3;
    std::swap(f[1], f[2]);  // mirrored, so flip to stay outward
    m.faces.push_back(f);
  }
  CHECK(message(m) == "non-manifold vertex 0");
  // A third triangle on edge 0–1.
  m = tet;
  m.points.push_back({0.5, -1, 0});
  m.faces.push_back({0, 1, 4});
  CHECK(message(m) == "non-manifold edge between vertices 0 and 1");
}

TEST_CASE("read errors are one line naming the file and the problem") {
  TempDir dir("nmc-test-mesh-io");
  StatusOr<TriMesh> r = read_mesh(dir.file("missing.off"));
  REQUIRE_FALSE(r.is_ok());
  CHECK(r.status().code() == StatusCode::kIoError);
  CHECK(r.status().message().find("missing.off") != std::string::npos);

  write_text(dir.file("m.xyz"), "1 2 3\n");
  r = read_mesh(dir.file("m.xyz"));
  REQUIRE_FALSE(r.is_ok());
  CHECK(r.status().code() == StatusCode::kInvalidArgument);
  CHECK(r.status().message().find("unknown mesh file extension") != std::string::npos);

  CHECK(write_mesh(dir.file("out.stl"), test::icosphere(0)).code() == StatusCode::kInvalidArgument);
  CHECK(write_mesh(dir.path + "/no/such/dir/out.off", test::icosphere(0)).code() == StatusCode::kIoError);
}
