// What several subcommands share: loading a closed input mesh with one-line
// errors, measuring meshes against a fixed reference, and the whole encode
// pipeline (remesh or recognise → code → rate–distortion table → cut).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nmc/remesh.h"

namespace nmc::cli {

// read_mesh + validate_closed_manifold; throws InputError naming the problem.
// Fills `info` (if given) with counts, genus, components and cleaning notes.
TriMesh load_closed_mesh(const std::string& path, nlohmann::json* info = nullptr);

// A reference surface measured against many meshes: its AABB tree and
// samples are built once.
class Reference {
 public:
  explicit Reference(TriMesh mesh, const MetroOptions& options = MetroOptions());
  MetroResult measure(const TriMesh& other) const;
  const TriMesh& mesh() const { return mesh_; }
  double diagonal() const { return diagonal_; }

 private:
  TriMesh mesh_;
  MetroOptions options_;
  SurfaceDistance tree_;
  std::vector<Vec3> samples_;
  double diagonal_ = 0;
};

// Cheaper sampling for the rate–distortion table the encoder stores
// (informative figures; `nmc metro` uses the full default budget).
MetroOptions rd_table_metro_options();

struct EncodePipelineOptions {
  int levels = 4;
  BaseDomainOptions domain;
  NormalRemeshOptions remesh;
  ZerotreeOptions coder;
  bool semi_regular = false;   // the input is already a remeshed normal mesh (canonical order)
  bool rd_table = true;        // measure each bit-plane and store the table in the header
  uint64_t target_bytes = 0;   // 0: the whole stream
  double target_bpv = 0;       // bits per input vertex
  double target_psnr = 0;      // dB against the input
};

struct EncodePipelineResult {
  std::vector<uint8_t> file;
  nlohmann::json report;
};

// Throws InputError on failure.
EncodePipelineResult encode_mesh(const TriMesh& input, const EncodePipelineOptions& options);

}  // namespace nmc::cli
