// nmc decode — decode a .nmc file (or a prefix of it) into a mesh.
#include "cli.h"

namespace nmc::cli {

void add_decode_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand("decode", "decode a .nmc file (or a prefix of it) into a mesh");
  commands.push_back({app, [] { return not_yet_built("decode"); }});
}

}  // namespace nmc::cli
