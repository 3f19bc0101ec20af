// nmc remesh — remesh a closed triangle mesh into a normal mesh.
#include "cli.h"

namespace nmc::cli {

void add_remesh_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand("remesh", "remesh a closed triangle mesh into a normal mesh");
  commands.push_back({app, [] { return not_yet_built("remesh"); }});
}

}  // namespace nmc::cli
