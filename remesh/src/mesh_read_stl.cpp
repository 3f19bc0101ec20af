// STL parser (mesh_io_internal.h). Binary: an 80-byte header, a uint32
// triangle count, then 50 bytes per triangle (normal, three corners as
// float32, a 16-bit attribute); the size must match the count exactly.
// ASCII: "solid" ... facets of "facet normal", "outer loop", "vertex x y z"
// per corner, "endloop", "endfacet" ... "endsolid". Normals are ignored (the
// corners' order gives the orientation).
#include <cstring>

#include "mesh_io_internal.h"

namespace nmc::detail {
bool is_binary_stl(const std::string& bytes, uint32_t* count) {
  if (bytes.size() < 84) return false;
  std::memcpy(count, bytes.data() + 80, 4);
  return bytes.size() == 84 + 50 * static_cast<uint64_t>(*count);
}

namespace {

std::string read_binary(const std::string& bytes, uint32_t count, PolygonSoup* soup) {
  soup->points.reserve(3 * static_cast<size_t>(count));  // the size was checked against count
  for (uint32_t t = 0; t < count; ++t) {
    const char* rec = bytes.data() + 84 + 50 * static_cast<size_t>(t) + 12;  // past the normal
    for (int c = 0; c < 3; ++c) {
      float xyz[3];
      std::memcpy(xyz, rec + 12 * c, 12);
      soup->corners.push_back(static_cast<int64_t>(soup->points.size()));
      soup->points.push_back({xyz[0], xyz[1], xyz[2]});
    }
    soup->end_polygon();
  }
  return "";
}

std::string read_ascii(const std::string& text, PolygonSoup* soup) {
  // The first line is "solid" and the solid's name.
  const size_t i = text.find('\n');
  if (i == std::string::npos) return "the file ends after 'solid'";
  TokenReader in(text.data() + i, text.data() + text.size());
  std::string word;
  size_t facet = 0;
  auto expect = [&](const char* w) { return in.next(&word) && word == w; };
  auto problem = [&](const std::string& what) { return "facet " + std::to_string(facet) + " " + what; };
  while (in.next(&word)) {
    if (word == "endsolid") return "";
    if (word != "facet") return problem("does not start with 'facet' (found '" + printable(word) + "')");
    double n;
    if (!expect("normal") || !in.next_number(&n) || !in.next_number(&n) || !in.next_number(&n))
      return problem("has no 'normal nx ny nz'");
    if (!expect("outer") || !expect("loop")) return problem("has no 'outer loop'");
    size_t corners = 0;
    while (in.next(&word) && word == "vertex") {
      Vec3 p;
      if (!in.next_point(&p)) return problem("has a vertex without three coordinates");
      soup->corners.push_back(static_cast<int64_t>(soup->points.size()));
      soup->points.push_back(p);
      ++corners;
    }
    if (word != "endloop") return problem("does not end its loop with 'endloop'");
    if (corners != 3) return problem("has " + std::to_string(corners) + " corners");
    if (!expect("endfacet")) return problem("does not end with 'endfacet'");
    soup->end_polygon();
    ++facet;
  }
  return "the file ends after " + std::to_string(facet) + " facets, before 'endsolid'";
}

}  // namespace

std::string read_stl(const std::string& bytes, PolygonSoup* soup) {
  uint32_t count = 0;
  // Binary files may also begin with "solid", so the size test comes first.
  if (is_binary_stl(bytes, &count)) return read_binary(bytes, count, soup);
  const size_t start = bytes.find_first_not_of(" \t\r\n");
  if (start != std::string::npos && bytes.compare(start, 5, "solid") == 0) {
    const std::string why = read_ascii(bytes.substr(start), soup);
    return why.empty() ? "" : "malformed ASCII STL: " + why;
  }
  if (bytes.size() < 84)
    return "truncated binary STL: " + std::to_string(bytes.size()) + " bytes, fewer than the 84 of its header";
  return "truncated binary STL: the header announces " + std::to_string(count) + " triangles (" +
         std::to_string(84 + 50 * static_cast<uint64_t>(count)) + " bytes) but the file has " +
         std::to_string(bytes.size()) + " bytes";
}

}  // namespace nmc::detail
