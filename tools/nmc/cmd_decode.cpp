// nmc decode — decode a .nmc file, or a prefix of it, into a mesh. Reads the
// input incrementally (a slow pipe works); a stream that ends early is the
// normal case for a progressive format: the best mesh so far is written, a
// warning says the stream was truncated, and the exit code is 0.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>

#include "cli.h"
#include "pipeline.h"

namespace nmc::cli {

namespace {

struct DecodeArgs {
  std::string in, out, report;
  uint64_t bytes = 0;
  double bpv = 0;
  int level = -1;
  uint64_t max_faces = 0;
  bool salvage = false;
};

}  // namespace

void add_decode_command(CLI::App& root, Commands& commands) {
  auto a = std::make_shared<DecodeArgs>();
  CLI::App* app = root.add_subcommand("decode", "decode a .nmc file (or a prefix of it) into a mesh");
  app->add_option("IN", a->in, "input .nmc file ('-' for standard input)")->required();
  app->add_option("OUT", a->out, "output mesh (OBJ, OFF, PLY by extension)")->required();
  auto* bytes = app->add_option("--bytes", a->bytes, "decode only the first N bytes");
  app->add_option("--bpv", a->bpv, "decode only X bits per input vertex")->excludes(bytes);
  app->add_option("--level", a->level, "output this level (default: as many as carry information)");
  app->add_option("--max-faces", a->max_faces, "largest output face count");
  app->add_flag("--salvage", a->salvage, "on a corrupt chunk, keep what was verified before it");
  app->add_option("--report", a->report, "write a JSON report");
  commands.push_back({app, [a] {
    check(check_mesh_output_path(a->out), a->out);  // before reading, not after
    DecoderOptions options;
    options.force_level = a->level;
    options.max_output_faces = a->max_faces;
    options.salvage = a->salvage;
    StreamDecoder decoder(options);
    FILE* f = a->in == "-" ? stdin : std::fopen(a->in.c_str(), "rb");
    if (!f) throw InputError("cannot open " + a->in + ": " + std::strerror(errno));
    uint64_t limit = a->bytes;  // 0: everything
    uint64_t fed = 0;
    std::vector<uint8_t> buf(1 << 16);
    for (;;) {
      if (a->bpv > 0 && decoder.has_header() && limit == 0)
        limit = std::max<uint64_t>(1, static_cast<uint64_t>(std::floor(a->bpv * decoder.header().input_vertex_count / 8.0)));
      size_t want = buf.size();
      if (limit > 0) want = static_cast<size_t>(std::min<uint64_t>(want, limit - fed));
      if (limit > 0 && fed >= limit) break;
      // A small first read lets --bpv learn the vertex count from the header early.
      if (a->bpv > 0 && !decoder.has_header()) want = std::min<size_t>(want, 256);
      const size_t n = std::fread(buf.data(), 1, want, f);
      if (n == 0) break;
      fed += n;
      check(decoder.feed(buf.data(), n), a->in);
    }
    const bool read_error = std::ferror(f) != 0;
    if (f != stdin) std::fclose(f);
    if (read_error) throw InputError("cannot read " + a->in);
    const Status end = decoder.finish();
    if (!decoder.has_mesh()) check(end.is_ok() ? NMC_FAILURE(kCorrupt, "no base mesh") : end, a->in);
    const bool cut_on_request = limit > 0 && fed >= limit;
    if (end.code() == StatusCode::kTruncated && !cut_on_request)
      warn(a->in + ": stream truncated after " + std::to_string(fed) + " bytes; writing the mesh decoded so far");
    else if (!end.is_ok() && end.code() != StatusCode::kTruncated)
      warn(a->in + ": " + end.to_string() + "; writing what was verified before it");
    const TriMesh mesh = decoder.current_mesh();
    {
      AtomicOutput out(a->out);
      check(write_mesh(out.temp_path(), mesh), a->out);
      out.commit();
    }
    if (!a->report.empty()) {
      nlohmann::json r;
      r["bytes"] = fed;
      r["bits_per_input_vertex"] = 8.0 * fed / std::max<uint64_t>(1, decoder.header().input_vertex_count);
      r["status"] = end.is_ok() ? "complete" : status_code_name(end.code());
      r["level"] = decoder.output_level();
      r["planes_done"] = decoder.planes_done();
      r["plane_count"] = decoder.plane_count();
      r["vertices"] = mesh.points.size();
      r["faces"] = mesh.faces.size();
      write_json_atomic(a->report, r);
    }
    return kExitOk;
  }});
}

}  // namespace nmc::cli
