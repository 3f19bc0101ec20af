#include "cli.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

namespace nmc::cli {

void check(const Status& status, const std::string& context) {
  if (status.is_ok()) return;
  throw InputError(context.empty() ? status.to_string() : context + ": " + status.to_string());
}

std::string non_finite_option_value(const CLI::App& app) {
  for (const CLI::Option* opt : app.get_options()) {
    if (opt->get_type_name().find("FLOAT") == std::string::npos) continue;
    for (const std::string& given : opt->results()) {
      // A list option (--kappa 0.3,0.5) may hold several values in one string.
      std::stringstream items(given);
      for (std::string item; std::getline(items, item, ',');) {
        char* end = nullptr;
        const double v = std::strtod(item.c_str(), &end);
        if (end != item.c_str() && !std::isfinite(v))
          return opt->get_name() + ": value '" + item + "' is not a finite number";
      }
    }
  }
  for (const CLI::App* sub : app.get_subcommands()) {
    const std::string bad = non_finite_option_value(*sub);
    if (!bad.empty()) return bad;
  }
  return "";
}

void warn(const std::string& message) { std::cerr << "nmc: warning: " << message << "\n"; }

namespace {
std::string temp_name_for(const std::string& target) {
  const size_t slash = target.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : target.substr(0, slash + 1);
  const std::string base = slash == std::string::npos ? target : target.substr(slash + 1);
  const size_t dot = base.find_last_of('.');
  const std::string stem = dot == std::string::npos || dot == 0 ? base : base.substr(0, dot);
  const std::string ext = dot == std::string::npos || dot == 0 ? "" : base.substr(dot);
  return dir + "." + stem + ".nmc-tmp-" + std::to_string(::getpid()) + ext;
}
}  // namespace

AtomicOutput::AtomicOutput(std::string target) : target_(std::move(target)), temp_(temp_name_for(target_)) {
  // A device or a pipe (/dev/null, /dev/stdout, a FIFO) is written in place:
  // renaming a file over it would replace the device node, not write to it.
  struct stat st;
  if (::stat(target_.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
    temp_ = target_;
    in_place_ = true;
  }
}

AtomicOutput::~AtomicOutput() {
  if (!committed_ && !in_place_) std::remove(temp_.c_str());
}

void AtomicOutput::commit() {
  if (in_place_) {
    committed_ = true;
    return;
  }
  if (std::rename(temp_.c_str(), target_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(temp_.c_str());
    throw InputError("cannot write " + target_ + ": " + why);
  }
  committed_ = true;
}

std::vector<uint8_t> read_file(const std::string& path) {
  if (path == "-") {
    std::vector<uint8_t> bytes;
    char buf[1 << 16];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, stdin)) > 0) bytes.insert(bytes.end(), buf, buf + n);
    if (std::ferror(stdin)) throw InputError("cannot read standard input");
    return bytes;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open " + path + ": " + std::strerror(errno));
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_file_atomic(const std::string& path, const std::vector<uint8_t>& bytes) {
  if (path == "-") {
    if (std::fwrite(bytes.data(), 1, bytes.size(), stdout) != bytes.size() || std::fflush(stdout) != 0)
      throw InputError("cannot write standard output");
    return;
  }
  AtomicOutput out(path);
  {
    std::ofstream f(out.temp_path(), std::ios::binary | std::ios::trunc);
    if (!f) throw InputError("cannot write " + path + ": " + std::strerror(errno));
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    f.close();
    if (!f) throw InputError("cannot write " + path);
  }
  out.commit();
}

void write_json_atomic(const std::string& path, const nlohmann::json& json) {
  const std::string text = json.dump(2) + "\n";
  write_file_atomic(path, std::vector<uint8_t>(text.begin(), text.end()));
}

int not_yet_built(const std::string& name) {
  std::cerr << "nmc " << name << ": not yet built\n";
  return kExitBadInput;
}

}  // namespace nmc::cli
