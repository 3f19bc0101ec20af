// nmc stream — decode a .nmc file at several prefix sizes.
#include "cli.h"

namespace nmc::cli {

void add_stream_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand("stream", "decode a .nmc file at several prefix sizes");
  commands.push_back({app, [] { return not_yet_built("stream"); }});
}

}  // namespace nmc::cli
