// nmc metro — Metro-style distance between two meshes.
#include "cli.h"

namespace nmc::cli {

void add_metro_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand("metro", "Metro-style distance between two meshes");
  commands.push_back({app, [] { return not_yet_built("metro"); }});
}

}  // namespace nmc::cli
