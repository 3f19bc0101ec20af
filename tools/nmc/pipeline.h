// What several subcommands share: loading a closed input mesh with one-line
// errors, and the encoder's result as a JSON report.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "nmc/remesh.h"

namespace CLI {
class App;
}

namespace nmc::cli {

// --finest-fit / --no-finest-fit and its --fit-* settings (FinestFitOptions),
// shared by nmc remesh and nmc encode.
void add_finest_fit_options(CLI::App* app, FinestFitOptions& options);

// --area-cap (BaseDomainOptions::area_cap): the base simplification refuses a
// collapse whose heaviest new face would carry more than X times the mean
// input area per requested base face; shared by nmc remesh, encode and bench.
void add_area_cap_option(CLI::App* app, double& area_cap);
// --area-cap-retry (BaseSearchOptions::retry_area_cap), nmc encode and bench.
void add_area_cap_retry_option(CLI::App* app, double& retry_area_cap);
// --base-split-retry / --no-base-split-retry (BaseSearchOptions::retry_base_split), nmc encode and bench.
void add_base_split_retry_option(CLI::App* app, bool& retry_base_split);
// --base-split and its --base-split-* settings (BaseSplitOptions), shared by
// nmc remesh, encode and bench.
void add_base_split_options(CLI::App* app, BaseSplitOptions& options);

// read_mesh + validate_closed_manifold; throws InputError naming the problem.
// Fills `info` (if given) with counts, genus, components and cleaning notes.
TriMesh load_closed_mesh(const std::string& path, nlohmann::json* info = nullptr);

// The report keys of `nmc encode --report`.
nlohmann::json encode_report(const EncodeMeshResult& r, uint64_t input_vertices);

}  // namespace nmc::cli
