// nmc info — header, levels, chunk table and the bytes each level needs.
#include <cstdio>
#include <iostream>

#include "cli.h"
#include "nmc/codec.h"

namespace nmc::cli {

void add_info_command(CLI::App& root, Commands& commands) {
  struct Args {
    std::string in;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* app = root.add_subcommand("info", "print the header, levels and chunk table of a .nmc file");
  app->add_option("IN", a->in, "input .nmc file ('-' for standard input)")->required();
  app->add_flag("--json", a->json, "print JSON");
  commands.push_back({app, [a] {
    const std::vector<uint8_t> bytes = read_file(a->in);
    ParsedContainer parsed;
    const Status s = parse_container(bytes.data(), bytes.size(), DecodeLimits(), &parsed);
    if (!parsed.have_toc) check(s, a->in);
    const FileHeader& h = parsed.header;
    StatusOr<CoderParams> params = read_coder_params(h.coder_params.data(), h.coder_params.size());
    if (!params.is_ok()) check(params.status(), a->in);

    // Feed chunk by chunk to learn the output level after each one.
    StreamDecoder dec;
    nlohmann::json chunks = nlohmann::json::array();
    uint64_t at = 0;
    for (size_t i = 0; i < parsed.toc.size(); ++i) {
      const ChunkInfo& c = parsed.toc[i];
      const uint64_t end = c.offset + c.size;
      if (end > bytes.size()) break;
      check(dec.feed(bytes.data() + at, static_cast<size_t>(end - at)), a->in);
      at = end;
      nlohmann::json j;
      j["index"] = i;
      j["type"] = chunk_type_name(c.type);
      j["ordinal"] = c.ordinal;
      j["offset"] = c.offset;
      j["bytes"] = c.size;
      j["partial"] = (c.flags & kChunkFlagPartial) != 0;
      j["checksum"] = c.checksum;
      j["level_after"] = dec.has_mesh() ? dec.output_level() : -1;
      j["file_bytes_after"] = end;
      chunks.push_back(j);
    }
    nlohmann::json out;
    out["file_bytes"] = bytes.size();
    out["format_version"] = std::to_string(h.format_major) + "." + std::to_string(h.format_minor);
    out["input_vertices"] = h.input_vertex_count;
    out["input_faces"] = h.input_face_count;
    out["box_min"] = h.box_min;
    out["box_max"] = h.box_max;
    out["levels"] = h.levels;
    out["position_bits"] = h.position_bits;
    out["step"] = params->step;
    out["gamma"] = params->gamma_eighths / 8.0;
    out["top_plane"] = params->top_plane;
    out["plane_count"] = params->plane_count;
    out["tangential"] = params->code_tangential();
    out["tangential_weight"] = params->tangential_eighths / 8.0;        // τ_0: t1, t2 step s_j·2^{τ_0 + τ_1 j}
    out["tangential_slope"] = params->tangential_slope_eighths / 8.0;  // τ_1
    out["status"] = s.is_ok() ? "complete" : s.to_string();
    out["head_bytes"] = parsed.chunk_area_offset;  // preamble + head block: the bytes before chunk 0
    nlohmann::json rd = nlohmann::json::array();
    for (const RdPoint& p : h.rd_table) {
      const ChunkInfo& c = parsed.toc[p.chunk];
      rd.push_back({{"chunk", p.chunk}, {"chunk_bytes", p.chunk_bytes}, {"file_bytes", c.offset + c.size},
                    {"psnr", p.psnr_centi_db / 100.0}});
    }
    out["rd_table"] = rd;
    out["chunks"] = chunks;
    // Bytes of file needed before each level first appears.
    nlohmann::json per_level = nlohmann::json::object();
    for (const auto& c : chunks)
      if (c["level_after"].get<int>() >= 0 && !per_level.contains(std::to_string(c["level_after"].get<int>())))
        per_level[std::to_string(c["level_after"].get<int>())] = c["file_bytes_after"];
    out["bytes_to_level"] = per_level;
    if (a->json) {
      std::cout << out.dump(2) << "\n";
      return kExitOk;
    }
    std::printf("%s: %zu bytes, format %s, %s\n", a->in.c_str(), bytes.size(), out["format_version"].get<std::string>().c_str(),
                out["status"].get<std::string>().c_str());
    std::printf("head: %llu bytes before the first chunk (each chunk adds a 4-byte checksum)\n",
                static_cast<unsigned long long>(parsed.chunk_area_offset));
    std::printf("input: %llu vertices, %llu faces, box [%g %g %g] - [%g %g %g]\n",
                static_cast<unsigned long long>(h.input_vertex_count), static_cast<unsigned long long>(h.input_face_count),
                h.box_min[0], h.box_min[1], h.box_min[2], h.box_max[0], h.box_max[1], h.box_max[2]);
    std::printf("levels %u, base grid %u bits, step %g, gamma %g, planes %u (top %u), tangential %s", unsigned(h.levels),
                unsigned(h.position_bits), params->step, params->gamma_eighths / 8.0, unsigned(params->plane_count),
                unsigned(params->top_plane), params->code_tangential() ? "yes" : "no");
    if (params->code_tangential())
      std::printf(" (step 2^(%g + %g j) of the normal one)", params->tangential_eighths / 8.0,
                  params->tangential_slope_eighths / 8.0);
    std::printf("\n");
    std::printf("%5s  %-10s %8s %10s %10s %6s\n", "chunk", "type", "ordinal", "bytes", "end", "level");
    for (const auto& c : chunks)
      std::printf("%5zu  %-10s %8u %10llu %10llu %6d%s\n", c["index"].get<size_t>(), c["type"].get<std::string>().c_str(),
                  c["ordinal"].get<unsigned>(), static_cast<unsigned long long>(c["bytes"].get<uint64_t>()),
                  static_cast<unsigned long long>(c["file_bytes_after"].get<uint64_t>()), c["level_after"].get<int>(),
                  c["partial"].get<bool>() ? "  (partial)" : "");
    if (!h.rd_table.empty()) {
      std::printf("rate-distortion table (file bytes through a chunk → PSNR):");
      for (const RdPoint& p : h.rd_table)
        std::printf(" %llu→%.2f", static_cast<unsigned long long>(parsed.toc[p.chunk].offset + parsed.toc[p.chunk].size),
                    p.psnr_centi_db / 100.0);
      std::printf("\n");
    }
    return kExitOk;
  }});
}

}  // namespace nmc::cli
