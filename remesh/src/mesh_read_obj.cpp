// Wavefront OBJ parser (mesh_io_internal.h): geometry only. "v" lines give
// positions (a fourth, weight, value is ignored), "f" lines polygons whose
// corners are v, v/t, v//n or v/t/n with 1-based or negative (relative)
// vertex indices; every other statement (vt, vn, g, o, s, usemtl, l, ...)
// is skipped. A '#' starts a comment anywhere on a line.
#include <algorithm>
#include <cctype>

#include "mesh_io_internal.h"

namespace nmc::detail {
namespace {

// The vertex index of one face corner (v, v/t, v//n or v/t/n, each a
// non-zero integer, only t may be left out); false if the token is not one.
bool obj_corner(const std::string& token, int64_t* vertex) {
  size_t i = 0;
  for (int field = 0; field < 3; ++field) {
    const size_t start = i;
    if (i < token.size() && token[i] == '-') ++i;
    const size_t digits = i;
    while (i < token.size() && std::isdigit(static_cast<unsigned char>(token[i]))) ++i;
    const bool empty = i == start;
    if (!empty && (i == digits || token.find_first_not_of('0', digits) >= i || i - digits > 15))
      return false;  // "-", zero, or more digits than any file could index
    if (empty && field != 1) return false;
    if (field == 0) *vertex = std::stoll(token.substr(0, i));
    if (i == token.size()) return !empty;
    if (token[i] != '/') return false;
    ++i;
  }
  return false;
}

}  // namespace

std::string read_obj(const std::string& text, PolygonSoup* soup) {
  std::string problem;
  size_t face = 0;
  for_each_line(text, 0, true, [&](const char* b, const char* e) {
    const char* hash = std::find(b, e, '#');
    TokenReader line(b, hash);
    std::string keyword;
    line.next(&keyword);
    if (keyword == "v") {
      Vec3 p;
      if (!line.next_point(&p)) {
        problem = "vertex " + std::to_string(soup->points.size()) + " does not have three coordinates";
        return false;
      }
      soup->points.push_back(p);
      return true;
    }
    if (keyword != "f") return true;
    const size_t first = soup->corners.size();
    const int64_t defined = static_cast<int64_t>(soup->points.size());  // relative indices count back from here
    for (std::string token; line.next(&token);) {
      int64_t v = 0;
      if (!obj_corner(token, &v)) {
        problem = "face " + std::to_string(face) + " has a corner '" + printable(token) + "' that is not a vertex index";
        return false;
      }
      soup->corners.push_back(v > 0 ? v - 1 : defined + v);
    }
    if (soup->corners.size() - first < 3) {
      problem = "face " + std::to_string(face) + " has " + std::to_string(soup->corners.size() - first) + " corners";
      return false;
    }
    soup->end_polygon();
    ++face;
    return true;
  });
  return problem.empty() ? "" : "malformed OBJ: " + problem;
}

}  // namespace nmc::detail
