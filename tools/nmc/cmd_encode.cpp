// nmc encode — remesh and encode a mesh into a .nmc file.
#include "cli.h"

namespace nmc::cli {

void add_encode_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand("encode", "remesh and encode a mesh into a .nmc file");
  commands.push_back({app, [] { return not_yet_built("encode"); }});
}

}  // namespace nmc::cli
