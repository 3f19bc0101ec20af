// Table-driven malformed mesh input (issue 2 item 4, issue 8's mesh-side
// cases): every file is fed to the real `nmc` executable and to the library.
// Rejected input must give exit code 1, a one-line message with the expected
// words, and no output file (a pre-existing one stays byte-identical).
// Input that cleaning repairs without changing the surface is accepted, and
// the repair is reported.
#include <catch2/catch.hpp>

#include "temp_dir.h"
#include <dirent.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "nmc/remesh.h"

#ifndef NMC_EXE
#error "test_malformed_input needs NMC_EXE (the nmc executable)"
#endif

using namespace nmc;
using nmc::test::TempDir;
using nmc::test::slurp;
using nmc::test::spit;
using nmc::test::exists;
using nmc::test::list_dir;

namespace {



using nmc::test::RunResult;
RunResult run_nmc(const TempDir& dir, const std::string& args) { return nmc::test::run_program(dir, NMC_EXE, args); }
size_t line_count(const std::string& s) {
  size_t n = 0;
  for (char c : s) n += c == '\n';
  return n + (!s.empty() && s.back() != '\n');
}

// --- input builders -------------------------------------------------------
const char* kTetPoints = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
const char* kTetFaces = "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";  // closed, outward

std::string off(int nv, int nf, const std::string& points, const std::string& faces) {
  return "OFF\n" + std::to_string(nv) + " " + std::to_string(nf) + " 0\n" + points + faces;
}

std::string binary_ply_tet() {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n";
  const float p[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  s.append(reinterpret_cast<const char*>(p), sizeof p);
  const int32_t f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  for (const auto& t : f) {
    s.push_back(3);
    s.append(reinterpret_cast<const char*>(t), sizeof t);
  }
  return s;
}

std::string ascii_stl_tet() {
  const char* v[4] = {"0 0 0", "1 0 0", "0 1 0", "0 0 1"};
  const int f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::string s = "solid tet\n";
  for (const auto& t : f) {
    s += "facet normal 0 0 0\nouter loop\n";
    for (int k : t) s += std::string("vertex ") + v[k] + "\n";
    s += "endloop\nendfacet\n";
  }
  return s + "endsolid tet\n";
}

// Two tetrahedra sharing only vertex 0 (the second mirrored through it).
std::string two_cones() {
  return off(7, 8, std::string(kTetPoints) + "-1 0 0\n0 -1 0\n0 0 -1\n",
             std::string(kTetFaces) + "3 0 5 4\n3 0 4 6\n3 0 6 5\n3 4 5 6\n");
}

// Unit cube of quads (outward).
std::string cube_quads() {
  return off(8, 6, "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n",
             "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n");
}

struct Case {
  const char* kind;
  const char* file_name;  // extension chooses the format
  std::string bytes;
  bool create = true;     // false: the file does not exist
  bool accepted = false;  // true: cleaning repairs it and it is valid
  const char* expect;     // words the one-line message (or the check table) must contain
};

std::vector<Case> cases() {
  const std::string stl = ascii_stl_tet();
  const std::string tet_obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
  const std::string ply = binary_ply_tet();
  return {
      {"empty file", "empty.off", "", true, false, "mesh is empty"},
      {"zero faces", "nofaces.off", off(4, 0, kTetPoints, ""), true, false, "mesh is empty"},
      {"only degenerate faces", "degenerate.off", off(3, 2, "0 0 0\n1 0 0\n0 1 0\n", "3 0 0 1\n3 1 2 2\n"), true,
       false, "mesh is empty"},
      {"garbage text", "garbage.off", "this is not a mesh\n\x01\x02\x03", true, false, "unsupported OFF variant"},
      // Found by mesh_reader_fuzzer: OpenMesh would reserve 4e9 vertices for this 26-byte file.
      // Found by mesh_reader_fuzzer: OpenMesh's PLY scanner never returns on a property without a name.
      {"PLY property without a name", "noname.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty vertex_indices\nend_header\n", true, false,
       "malformed PLY header"},
      {"PLY format line with a garbage version", "version.ply",
       "ply\nformat binary_little_endian 1ertex_indices\nend_header\n", true, false, "malformed PLY header"},
      // Found by mesh_reader_fuzzer: OpenMesh's OFF reader never returns on this.
      {"OFF with zero counts on the keyword line", "zero.off", "OFF 00 0\n", true, false, "mesh is empty"},
      {"OFF with the counts on the keyword line, intact", "sameline.off",
       "OFF 4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n", true, true, "sameline.off"},
      // Found by mesh_reader_fuzzer: OpenMesh's ASCII PLY reader appends without bound past a short body.
      {"ASCII PLY truncated in the faces", "short.ply",
       "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
       "3 0 2 1\n3 0 1 3\n3 0 3\n",
       true, false, "malformed ASCII PLY: missing or non-numeric list item at face 2"},
      {"ASCII PLY, intact", "tet_ascii.ply",
       "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
       "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
       true, true, "tet_ascii.ply"},
      // Found by mesh_reader_fuzzer: OpenMesh's OBJ reader asserts on a face with no readable corner.
      {"OBJ face corners that are not indices", "corners.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf $ x 3Y\n", true,
       false, "malformed OBJ: face 0 has a corner '$'"},
      {"OBJ face with two corners", "two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", true, false,
       "malformed OBJ: face 0 has 2 corners"},
      {"OBJ with v/t/n corners, intact", "vtn.obj",
       "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvn 0 0 1\nf 1/1/1 3/1/1 2/1/1\nf 1//1 2//1 4//1\n"
       "f 1/1 4/1 3/1\nf -3 -2 -1 # relative\n",
       true, true, "vtn.obj"},
      // Found by mesh_reader_fuzzer: OpenMesh's OFF reader never returns on faces of no corners.
      {"OFF face with no corners", "nocorners.off", off(4, 4, kTetPoints, "0\n0\n0\n0\n"), true, false,
       "malformed OFF: face 0 has 0 corners"},
      {"unknown OFF keyword with huge counts", "huge.off", "OFFlist\n4000000000 400 0\n", true, false,
       "unsupported OFF variant 'OFFlist'"},
      {"garbage PLY", "garbage.ply", "ply\nthis is not a header\n", true, false, "malformed PLY header"},
      // Found by mesh_reader_fuzzer: OpenMesh's PLY scanner allocates without bound on this header.
      {"control bytes in a PLY header", "control.ply",
       std::string("ply\nformat ascii 1.0\nelement ver\x0c\0x 4\nproperty float x\nend_header\n", 66), true,
       false, "malformed PLY header"},
      {"unknown extension", "mesh.xyz", off(4, 4, kTetPoints, kTetFaces), true, false, "unknown mesh file extension"},
      {"missing file", "missing.off", "", false, false, "cannot open"},
      {"NaN coordinate", "nan.off", off(4, 4, "0 0 0\n1 0 0\n0 nan 0\n0 0 1\n", kTetFaces), true, false,
       "vertex 2 has a non-finite coordinate"},
      {"Inf coordinate", "inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 inf\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
       true, false, "vertex 3 has a non-finite coordinate"},
      {"face index out of range", "range.off", off(4, 4, kTetPoints, "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 9\n"), true,
       false, "face 3 references vertex 9 but the mesh has 4 vertices"},
      {"negative face index", "negative.off", off(4, 4, kTetPoints, "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 -1\n"), true,
       false, "face 3 references vertex -1"},
      {"OFF cut inside the vertex list", "short.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n", true, false,
       "ends after 2 of 4 vertices"},
      {"OFF cut inside the face list", "shortfaces.off", off(4, 4, kTetPoints, "3 0 2 1\n3 0 1"), true, false,
       "face 1 has fewer than the 3 vertex indices"},
      {"non-manifold edge (3 faces)", "nm_edge.off",
       off(5, 5, std::string(kTetPoints) + "0.5 -1 0\n", std::string(kTetFaces) + "3 0 1 4\n"), true, false,
       "non-manifold edge between vertices 0 and 1"},
      {"non-manifold vertex (two cones)", "nm_vertex.off", two_cones(), true, false, "non-manifold vertex 0"},
      {"boundary edge (open mesh)", "open.obj", tet_obj + "f 1 3 2\nf 1 2 4\nf 1 4 3\n", true, false,
       "boundary edge between vertices 1 and 2 (open surfaces are not supported yet)"},
      {"inconsistent orientation", "flipped.off", off(4, 4, kTetPoints, "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 3 2\n"),
       true, false, "inconsistent orientation at edge between vertices 1 and 2"},
      {"binary PLY truncated in the vertices", "cut_vertices.ply", ply.substr(0, ply.find("end_header\n") + 11 + 20),
       true, false, "truncated binary PLY: file ends inside the vertex list"},
      {"binary PLY truncated in the faces", "cut_faces.ply", ply.substr(0, ply.size() - 20), true, false,
       "truncated binary PLY: file ends inside the face list"},
      {"binary STL truncated", "cut.stl", std::string(80, ' ') + std::string("\x04\0\0\0", 4) + std::string(60, '\0'),
       true, false, "truncated binary STL: the header announces 4 triangles (284 bytes) but the file has 144 bytes"},
      {"ASCII STL cut inside a facet", "cut_ascii.stl", stl.substr(0, stl.find("endfacet", stl.find("endfacet") + 1)),
       true, false, "malformed ASCII STL: facet 1 does not end with 'endfacet'"},
      {"binary STL with a NaN corner", "nan.stl",
       std::string(80, ' ') + std::string("\x01\0\0\0", 4) + std::string(16, '\0') + std::string("\0\0\xc0\x7f", 4) +
           std::string(30, '\0'),
       true, false, "vertex 0 has a non-finite coordinate"},
      {"PLY header lines that are not PLY keywords", "words.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 4\nprerty double z\nend_header\n", true, false,
       "malformed PLY header: unknown header line 'prerty'"},
      {"PLY face indices of a float type", "floatidx.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar float vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
       true, false, "vertex indices are not of an integer type"},
      {"PLY element count larger than the file", "hugecount.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
       "property float z\nend_header\n",
       true, false, "truncated binary PLY: file ends inside the vertex list"},
      {"ASCII PLY list length beyond any integer", "hugelist.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3e107 0 1 2\n",
       true, false, "malformed ASCII PLY: bad list length at face 0"},
      {"OBJ vertex with two coordinates", "short_v.obj", "v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", true, false,
       "malformed OBJ: vertex 0 does not have three coordinates"},
      // Repaired by cleaning, then valid:
      {"polygon soup (quads)", "cube.off", cube_quads(), true, true, "6 polygons triangulated"},
      {"duplicate faces", "dup.off", off(4, 5, kTetPoints, std::string(kTetFaces) + "3 1 2 3\n"), true, true,
       "1 duplicate faces dropped"},
      {"STL with duplicated vertices", "tet.stl", ascii_stl_tet(), true, true, "8 coincident vertices merged"},
      {"binary PLY, intact", "tet.ply", ply, true, true, "tet.ply"},
      {"OFF with # comments (as CGAL writes)", "comments.off",
       "# written by a CGAL tool\nOFF\n4 4 0\n# vertices\n" + std::string(kTetPoints) + "# facets\n" + kTetFaces +
           "# End of OFF #\n",
       true, true, "comments.off"},
  };
}

// Commands that read a mesh and write a file, run as "nmc CMD IN OUT". A
// command whose issue is still open (it prints "not yet built" or rejects the
// arguments as a usage error) is skipped with a warning.
struct WritingCommand {
  const char* name;
  const char* out_name;
};
const WritingCommand kWritingCommands[] = {{"remesh", "out.obj"}, {"encode", "out.nmc"}};

}  // namespace

TEST_CASE("malformed mesh input: nmc check, writing commands and the library agree") {
  const std::vector<Case> all = cases();
  REQUIRE(all.size() >= 20);
  for (const Case& c : all) {
    DYNAMIC_SECTION(c.kind) {
      TempDir dir("nmc-test-malformed");
      const std::string in = dir.file(c.file_name);
      if (c.create) spit(in, c.bytes);

      const RunResult check = run_nmc(dir, "check '" + in + "'");
      INFO("stdout: " << check.out << "\nstderr: " << check.err);
      if (c.accepted) {
        CHECK(check.exit_code == 0);
        CHECK(check.err.empty());
        CHECK(check.out.find("yes") != std::string::npos);
        CHECK(check.out.find(c.expect) != std::string::npos);
        MeshCleanReport report;
        StatusOr<TriMesh> mesh = read_mesh(in, &report);
        REQUIRE(mesh.is_ok());
        CHECK(validate_closed_manifold(*mesh).is_ok());
        continue;
      }
      CHECK(check.exit_code == 1);
      CHECK(line_count(check.err) == 1);
      CHECK(check.err.rfind("nmc check: ", 0) == 0);
      CHECK(check.err.find(c.expect) != std::string::npos);
      CHECK(check.out.find("no: ") != std::string::npos);

      // Library: read_mesh or validate_closed_manifold fails with the same words.
      StatusOr<TriMesh> mesh = read_mesh(in);
      const Status status = mesh.is_ok() ? validate_closed_manifold(*mesh) : mesh.status();
      CHECK_FALSE(status.is_ok());
      CHECK(status.message().find(c.expect) != std::string::npos);
      CHECK(status.message().find('\n') == std::string::npos);

      for (const WritingCommand& w : kWritingCommands) {
        // No output appears...
        const std::string out = dir.file(w.out_name);
        const RunResult r = run_nmc(dir, std::string(w.name) + " '" + in + "' '" + out + "'");
        // Exit 2 (usage) to "CMD IN OUT": the stub does not take arguments yet.
        if (r.err.find("not yet built") != std::string::npos || r.exit_code == 2) {
          WARN("nmc " << w.name << " is not yet built (or takes no IN OUT yet); skipped");
          continue;
        }
        INFO("nmc " << w.name << " stderr: " << r.err);
        CHECK(r.exit_code == 1);
        CHECK(line_count(r.err) == 1);
        CHECK(r.err.find(c.expect) != std::string::npos);
        CHECK_FALSE(exists(out));
        // ...and an existing output file is left byte-identical.
        const std::string before = "precious bytes\n";
        spit(out, before);
        const RunResult again = run_nmc(dir, std::string(w.name) + " '" + in + "' '" + out + "'");
        CHECK(again.exit_code == 1);
        CHECK(slurp(out) == before);
        std::remove(out.c_str());
      }
      // Nothing else was left behind (temporary files included).
      std::vector<std::string> expected = {"stderr.txt", "stdout.txt"};
      if (c.create) expected.push_back(c.file_name);
      std::sort(expected.begin(), expected.end());
      CHECK(list_dir(dir.path) == expected);
    }
  }
}

TEST_CASE("nmc check: several files, one table, exit 1 if any is invalid; --json") {
  TempDir dir("nmc-test-malformed");
  spit(dir.file("good.off"), off(4, 4, kTetPoints, kTetFaces));
  spit(dir.file("open.off"), off(4, 3, kTetPoints, "3 0 2 1\n3 0 1 3\n3 0 3 2\n"));
  RunResult r = run_nmc(dir, "check '" + dir.file("good.off") + "' '" + dir.file("open.off") + "'");
  CHECK(r.exit_code == 1);
  CHECK(line_count(r.out) == 3);  // header + two rows
  CHECK(line_count(r.err) == 1);
  CHECK(r.err.find("open.off: boundary edge") != std::string::npos);

  r = run_nmc(dir, "check --json '" + dir.file("good.off") + "'");
  CHECK(r.exit_code == 0);
  CHECK(r.out.rfind("[", 0) == 0);
  CHECK(r.out.find("\"closed_manifold\": true") != std::string::npos);
  CHECK(r.out.find("\"vertices\": 4") != std::string::npos);
  CHECK(r.out.find("\"faces\": 4") != std::string::npos);
  CHECK(r.out.find("\"genus\": 0") != std::string::npos);
  CHECK(r.out.find("\"components\": 1") != std::string::npos);

  r = run_nmc(dir, "check");
  CHECK(r.exit_code == 2);  // usage
}
