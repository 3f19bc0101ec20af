// nmc info — print the header, levels and chunk table of a .nmc file.
#include "cli.h"

namespace nmc::cli {

void add_info_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand("info", "print the header, levels and chunk table of a .nmc file");
  commands.push_back({app, [] { return not_yet_built("info"); }});
}

}  // namespace nmc::cli
