// Tokens and numbers for the mesh file parsers (mesh_io_internal.h).
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "mesh_io_internal.h"

namespace nmc::detail {

bool TokenReader::next(std::string* token) {
  while (p_ < end_ && std::isspace(static_cast<unsigned char>(*p_))) ++p_;
  if (p_ == end_) return false;
  const char* b = p_;
  while (p_ < end_ && !std::isspace(static_cast<unsigned char>(*p_))) ++p_;
  token->assign(b, p_);
  return true;
}

bool TokenReader::next_number(double* value) {
  std::string t;
  if (!next(&t)) return false;
  char* stop = nullptr;
  *value = std::strtod(t.c_str(), &stop);  // t is terminated; stops at any embedded NUL
  return stop == t.c_str() + t.size();
}

bool TokenReader::next_integer(int64_t lo, int64_t hi, int64_t* value) {
  std::string t;
  if (!next(&t) || t.empty() || t.size() > 19) return false;
  size_t i = t[0] == '-' || t[0] == '+' ? 1 : 0;
  if (i == t.size() || t.find_first_not_of("0123456789", i) != std::string::npos) return false;
  errno = 0;
  const long long v = std::strtoll(t.c_str(), nullptr, 10);
  if (errno != 0 || v < lo || v > hi) return false;
  *value = v;
  return true;
}

bool TokenReader::at_end() {
  while (p_ < end_ && std::isspace(static_cast<unsigned char>(*p_))) ++p_;
  return p_ == end_;
}

std::string printable(const std::string& text, size_t limit) {
  std::string out = text.substr(0, limit);
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  if (text.size() > limit) out += "...";
  return out;
}

}  // namespace nmc::detail
