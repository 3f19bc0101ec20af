// nmc — command-line front end of the normal-mesh codec.
// Exit codes: 0 success, 1 bad input or data, 2 usage.
#include <exception>
#include <iostream>

#include "cli.h"

int main(int argc, char** argv) {
  using namespace nmc::cli;
  CLI::App app{"nmc — normal-mesh geometry codec"};
  app.require_subcommand(1);
  Commands commands;
  add_remesh_command(app, commands);
  add_encode_command(app, commands);
  add_decode_command(app, commands);
  add_info_command(app, commands);
  add_stream_command(app, commands);
  add_metro_command(app, commands);
  add_check_command(app, commands);
  add_bench_command(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  if (const std::string bad = non_finite_option_value(app); !bad.empty()) {
    std::cerr << "nmc: " << bad << "\n";
    return kExitUsage;
  }
  for (const Command& c : commands) {
    if (!c.app->parsed()) continue;
    try {
      return c.run();
    } catch (const InputError& e) {
      std::cerr << "nmc " << c.app->get_name() << ": " << e.what() << "\n";
      return kExitBadInput;
    } catch (const std::bad_alloc&) {
      std::cerr << "nmc " << c.app->get_name() << ": out of memory\n";
      return kExitBadInput;
    } catch (const std::exception& e) {
      std::cerr << "nmc " << c.app->get_name() << ": " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  return kExitUsage;
}
