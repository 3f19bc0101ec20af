// Internals of mesh_io: this project's parsers for OFF, PLY, OBJ and STL.
//
// Every format is parsed here rather than by OpenMesh: its readers loop,
// assert or allocate without bound on hostile files (nine such failures were
// found by tests/fuzz/mesh_reader_fuzzer, see tests/fuzz/crashes/), and
// OpenMesh 9 delivers positions as floats where the file holds doubles.
// Each parser works on the file's bytes, never allocates more than the bytes
// can hold, and returns "" or a one-line problem that names the format and
// where ("malformed OBJ: face 3 has 2 corners"). Indices are kept as written
// (0-based, possibly out of range); read_mesh checks them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc::detail {

// Vertices and polygons exactly as a file gives them.
struct PolygonSoup {
  std::vector<Vec3> points;
  std::vector<int64_t> corners;          // 0-based vertex index per polygon corner (may be invalid)
  std::vector<size_t> polygon_begin{0};  // polygon i is corners[begin[i], begin[i+1])

  size_t polygon_count() const { return polygon_begin.size() - 1; }
  void end_polygon() { polygon_begin.push_back(corners.size()); }
};

// "obj" for "a/b.OBJ"; "" if the file name has no extension.
std::string lower_extension(const std::string& path);

// Text OFF (OFF, COFF, NOFF, STOFF and their combinations; '#' comments;
// counts on the keyword's line or the next). Problems: "malformed OFF: the
// file ends after 2 of 4 vertices", "malformed OFF: face 3 has 2 corners",
// "unsupported OFF variant 'X' ..." (binary OFF, nOFF, 4OFF, unknown keywords).
std::string read_off(const std::string& bytes, PolygonSoup* soup);

// PLY, ASCII or binary (either byte order): the "vertex" element's x, y, z
// (any numeric type) and the "face" element's vertex_indices (or
// vertex_index) list; other elements and properties are skipped. Problems:
// "malformed PLY header (...)", "truncated binary PLY: file ends inside the
// face list ...", "malformed ASCII PLY: missing or non-numeric value at ...".
std::string read_ply(const std::string& bytes, PolygonSoup* soup);

// OBJ: "v x y z" and "f" lines with corners v, v/t, v//n or v/t/n (negative
// = relative to the last vertex); every other line is ignored. Problems:
// "malformed OBJ: face 0 has a corner 'x' that is not a vertex index",
// "malformed OBJ: face 0 has 2 corners", "malformed OBJ: vertex 3 does not
// have three coordinates".
std::string read_obj(const std::string& bytes, PolygonSoup* soup);

// STL, binary (80-byte header, triangle count, 50 bytes per triangle) or
// ASCII ("solid" ... "endsolid"). Every facet's corners are separate points
// (read_mesh merges coincident ones). Problems: "truncated binary STL: ...",
// "malformed ASCII STL: facet 3 ...".
std::string read_stl(const std::string& bytes, PolygonSoup* soup);
// True if the bytes are a binary STL: the size matches the triangle count
// exactly (*count gets that count). read_stl and format sniffing share it.
bool is_binary_stl(const std::string& bytes, uint32_t* count);

// ---- shared by the parsers (mesh_read_text.cpp) ----

// Splits text from `from` into lines, skipping empty lines and (if
// hash_comments) lines whose first non-blank character is '#'; calls
// f(line_begin, line_end) (leading blanks and a trailing '\r' removed) until
// it returns false.
template <typename F>
void for_each_line(const std::string& text, size_t from, bool hash_comments, F&& f) {
  size_t i = from;
  while (i < text.size()) {
    size_t e = text.find('\n', i);
    if (e == std::string::npos) e = text.size();
    size_t b = i;
    while (b < e && (text[b] == ' ' || text[b] == '\t' || text[b] == '\r')) ++b;
    const size_t next = e + 1;
    while (e > b && text[e - 1] == '\r') --e;
    i = next;
    if (b == e || (hash_comments && text[b] == '#')) continue;
    if (!f(text.data() + b, text.data() + e)) return;
  }
}

// Reads whitespace-separated tokens from [p, end).
class TokenReader {
 public:
  TokenReader(const char* p, const char* end) : p_(p), end_(end) {}
  // The next token, or false at the end.
  bool next(std::string* token);
  // The next token parsed in full as a number (strtod's syntax, so "nan" and
  // "inf" parse: read_mesh names non-finite coordinates itself).
  bool next_number(double* value);
  // Three numbers (next_number each) into p.
  bool next_point(Vec3* p) { return next_number(&p->x) && next_number(&p->y) && next_number(&p->z); }
  // The next token parsed in full as an integer in [lo, hi].
  bool next_integer(int64_t lo, int64_t hi, int64_t* value);
  bool at_end();
  const char* position() const { return p_; }

 private:
  const char* p_;
  const char* end_;
};

// Printable form of at most `limit` bytes of untrusted text for a message.
std::string printable(const std::string& text, size_t limit = 20);

}  // namespace nmc::detail
