// Internals of mesh_io: the text OFF reader, structural checks that keep
// hostile files away from OpenMesh's other readers, PLY header layout, and
// the double-precision pass over vertex coordinates. OpenMesh 9's readers
// deliver positions as floats; for the formats that can hold more (ASCII
// OBJ/PLY, double binary PLY) the coordinates are re-read here at full
// precision and used when they agree with OpenMesh's to float precision.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nmc/codec/mesh.h"

namespace nmc::detail {

// "obj" for "a/b.OBJ"; "" if the file name has no extension.
std::string lower_extension(const std::string& path);

struct PlyProperty {
  std::string name, type;             // type of a scalar, or of a list's items
  int size = 0;                       // bytes of a scalar / of a list's item; 0 if unknown type
  bool list = false;
  int count_size = 0;                 // bytes of a list's count
};
struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};
struct PlyLayout {
  enum Format { kAscii, kBinaryLittleEndian, kBinaryBigEndian } format = kAscii;
  std::vector<PlyElement> elements;
  uint64_t data_offset = 0;  // bytes before the body (just after "end_header\n")
  uint64_t file_size = 0;
};
// Parses a PLY header; false if the file is not PLY or the header is malformed.
bool read_ply_layout(const std::string& path, PlyLayout* layout);

// Problem of a binary PLY whose body is shorter than its header announces
// ("file ends inside the vertex list ..."), or "" if the size is plausible
// or cannot be judged (lists of unknown length make only a lower bound).
std::string binary_ply_truncation(const PlyLayout& layout);

// Problem of an ASCII PLY body that does not hold every value its header
// announces ("missing or non-numeric value at face 3, property
// vertex_indices"), or "" if it does or the file is not ASCII PLY.
std::string ascii_ply_structure_problem(const std::string& path, const PlyLayout& layout);

// Problem of an OBJ file's face lines ("face 3 has a corner 'x' that is not
// a vertex index", "face 0 has 2 corners"), or "" if every "f" line has at
// least three corners of the form v, v/t, v//n or v/t/n.
std::string obj_structure_problem(const std::string& path);

// Reads a text OFF file (OFF, COFF, NOFF, STOFF and their combinations; '#'
// comments; counts on the keyword's line or the next) with this project's
// parser: OpenMesh's OFF reader reserves from unchecked counts and never
// returns on some malformed files (found by mesh_reader_fuzzer). Returns ""
// and the points and polygons as written, or the problem: "the file ends
// after 2 of 4 vertices", "face 3 has 2 corners", "unsupported OFF variant
// 'X'" (binary OFF, nOFF, 4OFF, unknown keywords), ...
std::string read_text_off(const std::string& path, std::vector<Vec3>* points, std::vector<int64_t>* corners,
                          std::vector<size_t>* polygon_begin);

// Vertex coordinates of `path` (format "obj" or "ply") read at double
// precision, in file order. Returns false when the layout is not one this
// pass understands; then OpenMesh's floats are used as they are.
bool read_double_coordinates(const std::string& path, const std::string& format, std::vector<Vec3>* points);

}  // namespace nmc::detail
