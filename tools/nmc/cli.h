// Shared frame of the nmc subcommands: exit codes, error reporting, atomic
// output files and JSON reports. Every subcommand uses these and nothing else
// for output, so all of them behave alike on failure.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "nmc/format.h"

namespace nmc::cli {

enum ExitCode : int { kExitOk = 0, kExitBadInput = 1, kExitUsage = 2 };

// A subcommand: its CLI11 sub-app and what to run when it was chosen.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};
using Commands = std::vector<Command>;

// Thrown by a subcommand for bad input or data: main prints "nmc: <what>"
// on one line and exits 1. Never thrown for usage errors (those exit 2).
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// Throws InputError with the status's message unless it is ok.
void check(const Status& status, const std::string& context = "");
template <typename T>
T value_or_throw(StatusOr<T> result, const std::string& context = "") {
  if (!result.is_ok()) check(result.status(), context);
  return std::move(result).value();
}

// After parsing: the first value given to a floating-point option of `app`
// that is not a finite number ("nan", "inf", "1e999"), as "--name: value
// 'nan' is not a finite number"; empty if there is none. CLI11 parses those
// spellings as doubles and its range checks let NaN through (every comparison
// with it is false), so main refuses them here, once for every subcommand.
std::string non_finite_option_value(const CLI::App& app);

// Prints a one-line warning "nmc: warning: ..." on stderr.
void warn(const std::string& message);

// An output file written under a temporary name in the same directory and
// renamed over the target only by commit(). If the object dies uncommitted the
// temporary is removed, so a failed command leaves no partial file and never
// touches an existing one. The temporary keeps the target's extension, so
// writers that choose a format by extension still work on temp_path().
// An existing target that is neither a regular file nor a directory (a device
// such as /dev/null, a FIFO) is written in place: nothing to rename there.
class AtomicOutput {
 public:
  explicit AtomicOutput(std::string target);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  const std::string& temp_path() const { return temp_; }
  const std::string& target() const { return target_; }
  void commit();  // throws InputError if the rename fails

 private:
  std::string target_, temp_;
  bool committed_ = false;
  bool in_place_ = false;  // target is a device or pipe: temp_path() is the target itself
};

// Whole-file helpers; "-" means stdin / stdout. Throw InputError on failure.
std::vector<uint8_t> read_file(const std::string& path);
void write_file_atomic(const std::string& path, const std::vector<uint8_t>& bytes);
void write_json_atomic(const std::string& path, const nlohmann::json& json);

// Subcommand registration, one function per cmd_*.cpp.
void add_check_command(CLI::App& root, Commands& commands);
void add_metro_command(CLI::App& root, Commands& commands);
void add_remesh_command(CLI::App& root, Commands& commands);
void add_encode_command(CLI::App& root, Commands& commands);
void add_decode_command(CLI::App& root, Commands& commands);
void add_info_command(CLI::App& root, Commands& commands);
void add_stream_command(CLI::App& root, Commands& commands);
void add_bench_command(CLI::App& root, Commands& commands);

// For commands whose issue is still open: prints "nmc NAME: not yet built" and exits 1.
int not_yet_built(const std::string& name);

}  // namespace nmc::cli
