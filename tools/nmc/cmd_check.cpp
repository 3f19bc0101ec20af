// nmc check — validate mesh files and print a table (name, V, F, genus,
// components, closed manifold). Exit 0 if every file is a valid closed
// manifold, 1 otherwise; each problem is also one line on stderr.
#include <algorithm>
#include <iostream>
#include <memory>

#include "cli.h"
#include "nmc/remesh.h"

namespace nmc::cli {
namespace {

struct CheckOptions {
  std::vector<std::string> files;
  bool json = false;  // a JSON array on stdout instead of the table
};

struct CheckRow {
  std::string file, name, problem, notes;
  bool read = false;
  SurfaceTopology topo;
  MeshCleanReport clean;
};

std::string base_name(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// Drops a leading "PATH: " that read_mesh puts before its messages.
std::string without_path(const std::string& message, const std::string& path) {
  const std::string prefix = path + ": ";
  return message.compare(0, prefix.size(), prefix) == 0 ? message.substr(prefix.size()) : message;
}

std::string cleaning_notes(const MeshCleanReport& r) {
  std::string s;
  auto add = [&](size_t n, const char* what) {
    if (n == 0) return;
    if (!s.empty()) s += ", ";
    s += std::to_string(n) + " " + what;
  };
  add(r.triangulated_polygons, "polygons triangulated");
  add(r.merged_vertices, "coincident vertices merged");
  add(r.dropped_degenerate_faces, "degenerate faces dropped");
  add(r.dropped_duplicate_faces, "duplicate faces dropped");
  add(r.unreferenced_vertices_removed, "unused vertices removed");
  return s;
}

CheckRow check_one(const std::string& path) {
  CheckRow row;
  row.file = path;
  row.name = path == "-" ? "(stdin)" : base_name(path);
  StatusOr<TriMesh> mesh = read_mesh(path, &row.clean);
  if (!mesh.is_ok()) {
    row.problem = without_path(mesh.status().message(), path);
    return row;
  }
  row.read = true;
  row.notes = cleaning_notes(row.clean);
  const Status valid = validate_closed_manifold(*mesh, &row.topo);
  if (!valid.is_ok()) row.problem = valid.message();
  return row;
}

nlohmann::json to_json(const CheckRow& r) {
  nlohmann::json j;
  j["file"] = r.file;
  j["closed_manifold"] = r.read && r.topo.closed_manifold;
  if (!r.problem.empty()) j["problem"] = r.problem;
  if (r.read) {
    j["vertices"] = r.topo.vertices;
    j["edges"] = r.topo.edges;
    j["faces"] = r.topo.faces;
    j["components"] = r.topo.components;
    j["genus"] = r.topo.genus;
    j["genus_per_component"] = r.topo.genus_per_component;
    j["cleaning"] = {{"merged_vertices", r.clean.merged_vertices},
                     {"dropped_degenerate_faces", r.clean.dropped_degenerate_faces},
                     {"dropped_duplicate_faces", r.clean.dropped_duplicate_faces},
                     {"triangulated_polygons", r.clean.triangulated_polygons},
                     {"unreferenced_vertices_removed", r.clean.unreferenced_vertices_removed}};
  }
  return j;
}

void print_table(const std::vector<CheckRow>& rows) {
  std::vector<std::vector<std::string>> cells;
  cells.push_back({"name", "V", "F", "genus", "components", "closed manifold"});
  for (const CheckRow& r : rows) {
    std::string verdict = r.read && r.topo.closed_manifold ? "yes" : "no: " + r.problem;
    if (!r.notes.empty()) verdict += " (" + r.notes + ")";
    if (!r.read) {
      cells.push_back({r.name, "-", "-", "-", "-", verdict});
      continue;
    }
    // Genus is only meaningful for a closed manifold.
    cells.push_back({r.name, std::to_string(r.topo.vertices), std::to_string(r.topo.faces),
                     r.topo.closed_manifold ? std::to_string(r.topo.genus) : "-",
                     std::to_string(r.topo.components), verdict});
  }
  std::vector<size_t> width(cells[0].size(), 0);
  for (const auto& row : cells)
    for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  for (const auto& row : cells) {
    std::string line;
    for (size_t c = 0; c < row.size(); ++c) {
      const bool numeric = c >= 1 && c <= 4;
      const std::string pad(width[c] - row[c].size(), ' ');
      if (c > 0) line += "  ";
      line += c + 1 == row.size() ? row[c] : (numeric ? pad + row[c] : row[c] + pad);
    }
    std::cout << line << "\n";
  }
}

int run_check(const CheckOptions& options) {
  std::vector<CheckRow> rows;
  bool all_valid = true;
  for (const std::string& file : options.files) {
    rows.push_back(check_one(file));
    const CheckRow& r = rows.back();
    if (!r.problem.empty()) {
      all_valid = false;
      std::cerr << "nmc check: " << r.file << ": " << r.problem << "\n";
    }
  }
  if (options.json) {
    nlohmann::json all = nlohmann::json::array();
    for (const CheckRow& r : rows) all.push_back(to_json(r));
    std::cout << all.dump(2) << "\n";
  } else {
    print_table(rows);
  }
  return all_valid ? kExitOk : kExitBadInput;
}

}  // namespace

void add_check_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand(
      "check", "validate mesh files and print a table (name, V, F, genus, components, closed manifold)");
  auto options = std::make_shared<CheckOptions>();
  app->add_option("files", options->files, "mesh files (.obj .off .ply .stl; - for stdin)")->required();
  app->add_flag("--json", options->json, "print a JSON array instead of the table");
  app->footer("Exit status: 0 if every file is a closed, consistently oriented manifold; 1 otherwise.");
  commands.push_back({app, [options] { return run_check(*options); }});
}

}  // namespace nmc::cli
