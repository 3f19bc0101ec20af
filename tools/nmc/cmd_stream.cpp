// nmc stream — decode a .nmc file at K geometrically spaced prefix sizes with
// one incremental decoder, write each mesh, and print a table of bytes,
// vertices, faces and (with --ref) PSNR against the original.
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "pipeline.h"

namespace nmc::cli {

void add_stream_command(CLI::App& root, Commands& commands) {
  struct Args {
    std::string in, outdir, ref, format = "ply";
    int steps = 8, level = -1;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand("stream", "decode a .nmc file at several prefix sizes");
  app->add_option("IN", a->in, "input .nmc file ('-' for standard input)")->required();
  app->add_option("OUTDIR", a->outdir, "directory for the decoded meshes and table.tsv")->required();
  app->add_option("--steps", a->steps, "number of prefix sizes")->capture_default_str()->check(CLI::Range(1, 1000));
  app->add_option("--ref", a->ref, "original mesh: adds PSNR (nmc metro) to the table");
  app->add_option("--format", a->format, "mesh format of the outputs (ply, obj, off)")->capture_default_str();
  app->add_option("--level", a->level, "output this level (default: as many as carry information)");
  app->add_flag("--json", a->json, "print the table as JSON");
  commands.push_back({app, [a] {
    const std::vector<uint8_t> bytes = read_file(a->in);
    std::unique_ptr<MeshReference> ref;
    if (!a->ref.empty()) ref = std::make_unique<MeshReference>(load_closed_mesh(a->ref));
    if (::mkdir(a->outdir.c_str(), 0777) != 0 && errno != EEXIST) throw InputError("cannot create " + a->outdir);

    // Prefix sizes: from the end of the base mesh to the whole file, geometric.
    DecoderOptions options;
    options.force_level = a->level;
    StreamDecoder dec(options);
    uint64_t base_end = 0;
    for (size_t n = 0; n < bytes.size() && !dec.has_mesh();) {
      const size_t piece = std::min<size_t>(64, bytes.size() - n);
      check(dec.feed(bytes.data() + n, piece), a->in);
      n += piece;
      base_end = n;
    }
    if (!dec.has_mesh()) check(dec.finish(), a->in);
    std::vector<uint64_t> sizes;
    for (int k = 0; k < a->steps; ++k) {
      const double t = a->steps == 1 ? 1.0 : static_cast<double>(k) / (a->steps - 1);
      const uint64_t s = static_cast<uint64_t>(std::llround(base_end * std::pow(double(bytes.size()) / base_end, t)));
      if (sizes.empty() || s > sizes.back()) sizes.push_back(std::min<uint64_t>(s, bytes.size()));
    }
    const double vin = std::max<uint64_t>(1, dec.header().input_vertex_count);
    nlohmann::json rows = nlohmann::json::array();
    std::string tsv = "bytes\tbpv\tlevel\tvertices\tfaces\tpsnr\trms_rel\thausdorff_rel\tfile\n";
    if (!a->json) std::printf("%10s %8s %6s %9s %9s %8s %11s\n", "bytes", "bpv", "level", "vertices", "faces", "PSNR", "hausdorff");
    uint64_t at = base_end;
    for (uint64_t s : sizes) {
      if (s > at) check(dec.feed(bytes.data() + at, static_cast<size_t>(s - at)), a->in);
      at = std::max(at, s);
      if (at == bytes.size()) check(dec.finish(), a->in);
      const TriMesh mesh = dec.current_mesh();
      char name[64];
      std::snprintf(name, sizeof name, "prefix_%09llu.%s", static_cast<unsigned long long>(s), a->format.c_str());
      const std::string path = a->outdir + "/" + name;
      {
        AtomicOutput out(path);
        check(write_mesh(out.temp_path(), mesh), path);
        out.commit();
      }
      nlohmann::json row = {{"bytes", s}, {"bpv", 8.0 * s / vin}, {"level", dec.output_level()},
                            {"vertices", mesh.points.size()}, {"faces", mesh.faces.size()}, {"file", path}};
      double psnr = NAN, rms_rel = NAN, haus_rel = NAN;
      if (ref) {
        const MetroResult m = ref->measure(mesh);
        psnr = m.psnr;
        rms_rel = m.rms / ref->diagonal();
        haus_rel = m.hausdorff / ref->diagonal();
        row["psnr"] = psnr;
        row["rms_rel"] = rms_rel;
        row["hausdorff_rel"] = haus_rel;
      }
      rows.push_back(row);
      char line[512];
      std::snprintf(line, sizeof line, "%llu\t%.4f\t%d\t%zu\t%zu\t%.3f\t%.4g\t%.4g\t%s\n", static_cast<unsigned long long>(s),
                    8.0 * s / vin, dec.output_level(), mesh.points.size(), mesh.faces.size(), psnr, rms_rel, haus_rel, name);
      tsv += line;
      if (!a->json)
        std::printf("%10llu %8.3f %6d %9zu %9zu %8.2f %11.3g\n", static_cast<unsigned long long>(s), 8.0 * s / vin,
                    dec.output_level(), mesh.points.size(), mesh.faces.size(), psnr, haus_rel);
    }
    write_file_atomic(a->outdir + "/table.tsv", std::vector<uint8_t>(tsv.begin(), tsv.end()));
    if (a->json) std::cout << rows.dump(2) << "\n";
    return kExitOk;
  }});
}

}  // namespace nmc::cli
