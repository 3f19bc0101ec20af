// nmc bench — rate-distortion benchmark against Draco.
#include "cli.h"

namespace nmc::cli {

void add_bench_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand("bench", "rate-distortion benchmark against Draco");
  commands.push_back({app, [] { return not_yet_built("bench"); }});
}

}  // namespace nmc::cli
