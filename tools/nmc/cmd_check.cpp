// nmc check — validate mesh files and print a table (name, V, F, genus, components, closed manifold).
#include "cli.h"

namespace nmc::cli {

void add_check_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand("check", "validate mesh files and print a table (name, V, F, genus, components, closed manifold)");
  commands.push_back({app, [] { return not_yet_built("check"); }});
}

}  // namespace nmc::cli
