// Text OFF parser (mesh_io_internal.h): OFF, COFF, NOFF, STOFF and their
// combinations, '#' comments, the counts on the keyword's line or the next.
// Extra values on a vertex line (colour, normal, texture) are ignored.
#include <algorithm>
#include <cstdint>

#include "mesh_io_internal.h"

namespace nmc::detail {
namespace {

// The first word of the file, for naming an unsupported variant.
std::string first_word(const std::string& text) {
  std::string word;
  for_each_line(text, 0, true, [&](const char* b, const char* e) {
    TokenReader(b, e).next(&word);
    return false;
  });
  return word;
}

}  // namespace

std::string read_off(const std::string& text, PolygonSoup* soup) {
  enum Stage { kKeyword, kCounts, kVertices, kFaces, kDone } stage = kKeyword;
  uint64_t nv = 0, nf = 0, faces = 0;
  bool understood = false;
  std::string problem;
  for_each_line(text, 0, true, [&](const char* b, const char* e) {
    TokenReader line(b, e);
    if (stage == kKeyword) {
      std::string keyword;
      line.next(&keyword);
      // Plain, colour, normal and texture variants only; no nOFF/4OFF, no binary.
      if (keyword.size() < 3 || keyword.compare(keyword.size() - 3, 3, "OFF") != 0 ||
          keyword.find_first_of("n4") != std::string::npos || std::string(line.position(), e).find("BINARY") != std::string::npos)
        return false;
      understood = true;
      stage = kCounts;
      if (line.at_end()) return true;  // counts on the next line
    }
    if (stage == kCounts) {
      int64_t v = 0, f = 0;
      if (!line.next_integer(0, INT64_MAX, &v) || !line.next_integer(0, INT64_MAX, &f)) {
        problem = "the line after the OFF keyword must give the vertex and face counts";
        return false;
      }
      nv = static_cast<uint64_t>(v);
      nf = static_cast<uint64_t>(f);
      if (nv == 0 || nf == 0) {
        problem = "mesh is empty (" + std::to_string(nv) + " vertices, " + std::to_string(nf) + " faces)";
        return false;
      }
      soup->points.reserve(std::min<uint64_t>(nv, text.size() / 6 + 1));  // a vertex line has >= 6 bytes
      stage = kVertices;
      return true;
    }
    if (stage == kVertices) {
      Vec3 p;
      if (!line.next_point(&p)) {
        problem = "vertex " + std::to_string(soup->points.size()) + " does not have three coordinates";
        return false;
      }
      soup->points.push_back(p);
      if (soup->points.size() == nv) stage = kFaces;
      return true;
    }
    int64_t n = 0;
    if (!line.next_integer(0, INT64_MAX, &n)) {
      problem = "face " + std::to_string(faces) + " does not start with its corner count";
      return false;
    }
    if (n < 3) {
      problem = "face " + std::to_string(faces) + " has " + std::to_string(n) + " corners";
      return false;
    }
    for (int64_t k = 0; k < n; ++k) {
      int64_t index = 0;
      if (!line.next_integer(INT64_MIN / 2, INT64_MAX / 2, &index)) {
        problem = "face " + std::to_string(faces) + " has fewer than the " + std::to_string(n) +
                  " vertex indices it announces";
        return false;
      }
      soup->corners.push_back(index);  // bounded by the line's length
    }
    soup->end_polygon();
    if (++faces == nf) stage = kDone;
    return stage != kDone;
  });
  if (!understood)
    return "unsupported OFF variant '" + printable(first_word(text), 40) +
           "' (text OFF, COFF, NOFF, STOFF and their combinations are read; binary OFF, nOFF and 4OFF are not)";
  if (problem.empty()) {
    if (stage == kCounts)
      problem = "the vertex and face counts are missing";
    else if (stage == kVertices)
      problem = "the file ends after " + std::to_string(soup->points.size()) + " of " + std::to_string(nv) + " vertices";
    else if (stage == kFaces)
      problem = "the file ends after " + std::to_string(faces) + " of " + std::to_string(nf) + " faces";
  }
  return problem.empty() ? "" : "malformed OFF: " + problem;
}

}  // namespace nmc::detail
