// `nmc remesh --report` end to end (issue 4 item 6): the report has every
// key the issue names, its counts agree with the mesh written beside it,
// and the stage switches reach the remesher.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <cmath>
#include <string>

#include "nmc/remesh.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

#ifndef NMC_EXE
#error "test_cli_remesh needs NMC_EXE (the nmc executable)"
#endif

using namespace nmc;
using nmc::test::TempDir;

namespace {

nlohmann::json remesh(const TempDir& dir, const std::string& in, const std::string& out, const std::string& flags) {
  const std::string report = out + ".json";
  const nmc::test::RunResult r =
      nmc::test::run_program(dir, NMC_EXE, "remesh '" + in + "' '" + out + "' --levels 2 --report '" + report + "' " + flags);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  return nlohmann::json::parse(nmc::test::slurp(report));
}

}  // namespace

TEST_CASE("remesh report: every key, consistent with the output mesh") {
  TempDir dir("nmc-cli-remesh");
  const std::string in = dir.file("torus.off");
  REQUIRE(write_mesh(in, nmc::test::torus(48, 16)).is_ok());
  const nlohmann::json j = remesh(dir, in, dir.file("out.obj"), "");

  for (const char* key : {"input_vertices", "input_faces", "genus", "components", "base_vertices", "base_faces",
                          "levels", "output_vertices", "output_faces", "non_normal_vertices", "non_normal_percent",
                          "flipped_faces", "seconds", "stage_seconds", "rms_rel", "hausdorff_rel",
                          "base_target_vertices", "base_deviation"}) {
    INFO(key);
    CHECK(j.contains(key));
  }
  StatusOr<TriMesh> out = read_mesh(dir.file("out.obj"));
  REQUIRE(out.is_ok());
  SurfaceTopology topo;
  REQUIRE(validate_closed_manifold(*out, &topo).is_ok());
  CHECK(j["genus"] == 1);
  CHECK(j["components"] == 1);
  CHECK(topo.genus == 1);
  CHECK(topo.components == 1);
  CHECK(j["input_vertices"] == 48 * 16);
  CHECK(j["output_vertices"] == out->points.size());
  CHECK(j["output_faces"] == out->faces.size());
  CHECK(j["output_faces"].get<size_t>() == j["base_faces"].get<size_t>() * 16);  // two quadrisections
  // Percent of the vertices piercing made (all but the base).
  const double pct = 100.0 * j["non_normal_vertices"].get<double>() /
                     (j["output_vertices"].get<double>() - j["base_vertices"].get<double>());
  CHECK(std::abs(j["non_normal_percent"].get<double>() - pct) < 1e-9);
  // The symmetric distance is measured, not left at zero: a 2-level remesh
  // of a torus sits near it but not on it.
  CHECK(j["rms_rel"].get<double>() > 0);
  CHECK(j["rms_rel"].get<double>() < 0.02);
  CHECK(j["hausdorff_rel"].get<double>() >= j["rms_rel"].get<double>());
  CHECK(j["stage_seconds"].is_object());
  // The automatic base's deviation is measured: within the default bound,
  // since a torus is smooth, and not zero, since the base cuts across it.
  CHECK(j["base_deviation"].get<double>() > 0);
  CHECK(j["base_deviation"].get<double>() <= BaseDomainOptions().automatic_max_deviation);
  CHECK(j["base_target_vertices"].get<size_t>() >= 40);
  CHECK(!j["stage_seconds"].empty());
}

TEST_CASE("remesh stage switches reach the remesher") {
  TempDir dir("nmc-cli-remesh");
  const std::string in = dir.file("bumpy.off");
  REQUIRE(write_mesh(in, nmc::test::bumpy_sphere(3)).is_ok());
  const nlohmann::json on = remesh(dir, in, dir.file("on.obj"), "");
  const nlohmann::json off = remesh(dir, in, dir.file("off.obj"), "--no-reposition --no-curve-smoothing --resolve-folded");
  CHECK(on["options"]["reposition"] == true);
  CHECK(on["options"]["smooth_curves"] == true);
  CHECK(on["options"]["resolve_folded"] == false);
  CHECK(off["options"]["reposition"] == false);
  CHECK(off["options"]["smooth_curves"] == false);
  CHECK(off["options"]["resolve_folded"] == true);
  // Same base connectivity, different base positions (stage 3 moves them).
  CHECK(on["base_vertices"] == off["base_vertices"]);
  CHECK(nmc::test::slurp(dir.file("on.obj")) != nmc::test::slurp(dir.file("off.obj")));
}

// --base-max-deviation reaches the automatic base size: two_components(4)'s
// formula base (43) lies farther than the default 0.16 from the input, so by
// default the base grows; 0 keeps the formula's size.
TEST_CASE("remesh --base-max-deviation reaches the automatic base size") {
  TempDir dir("nmc-cli-deviation");
  const std::string in = dir.file("two.off");
  REQUIRE(write_mesh(in, nmc::test::two_components(4)).is_ok());
  const nlohmann::json formula = remesh(dir, in, dir.file("formula.obj"), "--base-max-deviation 0");
  const nlohmann::json grown = remesh(dir, in, dir.file("grown.obj"), "");
  CHECK(formula["base_vertices"] == 43);
  CHECK(formula["base_target_vertices"] == 43);
  CHECK(formula["base_deviation"].get<double>() > BaseDomainOptions().automatic_max_deviation);
  CHECK(grown["base_vertices"].get<size_t>() > 43);
  CHECK(grown["base_target_vertices"] == grown["base_vertices"]);
  CHECK(grown["base_deviation"].get<double>() <= BaseDomainOptions().automatic_max_deviation);
  CHECK(grown["components"] == 2);
  CHECK(grown["genus"] == 1);  // the sphere's 0 and the torus' 1
  const nmc::test::RunResult bad = nmc::test::run_program(
      dir, NMC_EXE, "remesh '" + in + "' '" + dir.file("bad.obj") + "' --base-max-deviation -1");
  CHECK(bad.exit_code != 0);
  CHECK(!nmc::test::exists(dir.file("bad.obj")));
}

// An output name nmc cannot write is refused before any work: with an input
// that does not exist either, the message names the output, and nothing is
// left behind. The same for nmc decode.
TEST_CASE("remesh and decode refuse an unwritable output name before reading the input") {
  TempDir dir("nmc-cli-outname");
  for (const std::string& cmd : {std::string("remesh"), std::string("decode")}) {
    const std::string out = dir.file("out.nmm");
    const nmc::test::RunResult r =
        nmc::test::run_program(dir, NMC_EXE, cmd + " '" + dir.file("missing.off") + "' '" + out + "'");
    INFO(cmd << ": " << r.err);
    CHECK(r.exit_code != 0);
    CHECK(r.err.find("cannot write meshes with extension 'nmm'") != std::string::npos);
    CHECK(r.err.find("missing.off") == std::string::npos);
    CHECK(!nmc::test::exists(out));
  }
}

// --eager-heap reaches the base simplification: the report says so, and the
// base differs from the lazy heap's on a shape where the two runs part.
TEST_CASE("remesh --eager-heap reaches the base simplification") {
  TempDir dir("nmc-cli-eager");
  const std::string in = dir.file("two.off");
  REQUIRE(write_mesh(in, nmc::test::two_components(4)).is_ok());
  const nlohmann::json lazy = remesh(dir, in, dir.file("lazy.obj"), "--base-max-deviation 0");
  const nlohmann::json eager = remesh(dir, in, dir.file("eager.obj"), "--base-max-deviation 0 --eager-heap");
  CHECK(lazy["options"]["eager_heap"] == false);
  CHECK(eager["options"]["eager_heap"] == true);
  CHECK(lazy["base_vertices"] == eager["base_vertices"]);  // the request is met either way
  CHECK(nmc::test::slurp(dir.file("lazy.obj")) != nmc::test::slurp(dir.file("eager.obj")));
}

// --untangle-after-stall reaches the base simplification: a bumpy sphere that
// stalls above its request of 12 base vertices without it reaches 12 with it
// (the invariants of that base are checked in test_base_domain).
TEST_CASE("remesh --untangle-after-stall reaches the base simplification") {
  TempDir dir("nmc-cli-untangle");
  const std::string in = dir.file("bumpy.off");
  REQUIRE(write_mesh(in, nmc::test::bumpy_sphere(5, 0.25, 12.0)).is_ok());
  const nlohmann::json without = remesh(dir, in, dir.file("without.obj"), "--base-vertices 12");
  const nlohmann::json with = remesh(dir, in, dir.file("with.obj"), "--base-vertices 12 --untangle-after-stall");
  CHECK(without["options"]["untangle_after_stall"] == false);
  CHECK(with["options"]["untangle_after_stall"] == true);
  CHECK(without["base_vertices"].get<double>() > 1.05 * 12.0);
  CHECK(std::abs(with["base_vertices"].get<double>() - 12.0) <= 0.05 * 12.0);
  CHECK(with["genus"] == 0);
  CHECK(with["output_vertices"].get<double>() < without["output_vertices"].get<double>());
}

// The finest-level untangling takes intersecting pairs by default;
// --no-untangle-intersections leaves them out (and both flags together are a
// usage error).
TEST_CASE("remesh --no-untangle-intersections reaches the finest-level untangling") {
  TempDir dir("nmc-cli-untangle-pairs");
  const std::string in = dir.file("bumpy.off");
  REQUIRE(write_mesh(in, nmc::test::bumpy_sphere(3, 0.2, 8.0)).is_ok());
  const nlohmann::json with = remesh(dir, in, dir.file("with.obj"), "");
  const nlohmann::json without = remesh(dir, in, dir.file("without.obj"), "--no-untangle-intersections");
  CHECK(with["finest_untangle"]["intersections"] == true);
  CHECK(without["finest_untangle"]["intersections"] == false);
  CHECK(with["self_intersections"].get<size_t>() <= without["self_intersections"].get<size_t>());
  CHECK(with["flipped_faces"].get<size_t>() <= without["flipped_faces"].get<size_t>());
  const nmc::test::RunResult both = nmc::test::run_program(
      dir, NMC_EXE, "remesh '" + in + "' '" + dir.file("both.obj") + "' --untangle-intersections --no-untangle-intersections");
  CHECK(both.exit_code == 2);
}

// --relax-folds-after-stall and --retry-charts reach the base simplification:
// a torus that stalls above its request of 8 with untangling alone reaches it
// with the extra step (its invariants are checked in test_base_domain).
TEST_CASE("remesh --relax-folds-after-stall and --retry-charts reach the base simplification") {
  TempDir dir("nmc-cli-relax");
  const std::string in = dir.file("torus.off");
  REQUIRE(write_mesh(in, nmc::test::torus(48, 16)).is_ok());
  const std::string common = "--base-vertices 8 --untangle-after-stall";
  const nlohmann::json without = remesh(dir, in, dir.file("without.obj"), common);
  const nlohmann::json with =
      remesh(dir, in, dir.file("with.obj"), common + " --relax-folds-after-stall --retry-charts 2");
  CHECK(without["options"]["relax_folds_after_stall"] == false);
  CHECK(without["options"]["retry_charts"] == 0);
  CHECK(with["options"]["relax_folds_after_stall"] == true);
  CHECK(with["options"]["retry_charts"] == 2);
  CHECK(without["base_vertices"].get<double>() > 1.05 * 8.0);
  CHECK(std::abs(with["base_vertices"].get<double>() - 8.0) <= 0.05 * 8.0);
  CHECK(with["genus"] == 1);
}

// A report sent to a FIFO (or /dev/null) is written into it, not renamed over
// it: the rename would replace the special file with a regular one.
TEST_CASE("remesh report into a FIFO stays a FIFO") {
  TempDir dir("nmc-cli-remesh");
  const std::string in = dir.file("sphere.off"), fifo = dir.file("report.fifo"), got = dir.file("got.json");
  REQUIRE(write_mesh(in, nmc::test::icosphere(2)).is_ok());
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  // The reader gives up after 60 s, so a broken writer fails the test instead of hanging it.
  const std::string cmd = "timeout 60 cat '" + fifo + "' > '" + got + "' & '" + std::string(NMC_EXE) + "' remesh '" +
                          in + "' '" + dir.file("out.obj") + "' --levels 1 --report '" + fifo +
                          "' >/dev/null 2>&1; rc=$?; wait; exit $rc";
  const int status = std::system(("bash -c \"" + cmd + "\"").c_str());
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  struct stat st;
  REQUIRE(::stat(fifo.c_str(), &st) == 0);
  CHECK(S_ISFIFO(st.st_mode));
  const nlohmann::json j = nlohmann::json::parse(nmc::test::slurp(got));
  CHECK(j["levels"] == 1);
}

// The report's measurements run beside the remesher (tools/nmc/cmd_remesh.cpp):
// with one thread or two, the same output bytes and the same report but for
// its times, and its distances and intersection counts are those measured
// directly on the two meshes.
TEST_CASE("remesh output and report do not depend on --threads") {
  TempDir dir("nmc-cli-remesh");
  const std::string in = dir.file("bumpy.off");
  const TriMesh input = nmc::test::bumpy_sphere(3);
  REQUIRE(write_mesh(in, input).is_ok());
  nlohmann::json one = remesh(dir, in, dir.file("one.obj"), "--threads 1");
  nlohmann::json two = remesh(dir, in, dir.file("two.obj"), "--threads 2");
  CHECK(nmc::test::slurp(dir.file("one.obj")) == nmc::test::slurp(dir.file("two.obj")));
  for (nlohmann::json* j : {&one, &two})
    for (const char* key : {"seconds", "stage_seconds", "output"}) j->erase(key);
  CHECK(one == two);
  StatusOr<TriMesh> read_in = read_mesh(in);  // as nmc read it
  StatusOr<TriMesh> out = read_mesh(dir.file("two.obj"));
  REQUIRE(read_in.is_ok());
  REQUIRE(out.is_ok());
  const MetroResult m = metro(*read_in, *out);
  const double diag = bounding_box(read_in->points).diagonal();
  CHECK(two["rms_rel"].get<double>() == m.rms / diag);
  CHECK(two["hausdorff_rel"].get<double>() == m.hausdorff / diag);
  CHECK(two["self_intersections"].get<size_t>() == count_self_intersections(*out));
  CHECK(two["input_self_intersections"].get<size_t>() == count_self_intersections(*read_in));
  CHECK(m.rms > 0);
}
