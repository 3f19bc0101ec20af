// PLY header layout and the double-precision coordinate pass of mesh_io
// (see mesh_io_internal.h for why it exists).
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "mesh_io_internal.h"

namespace nmc::detail {
namespace {

int ply_type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

bool read_all(const std::string& path, std::string* bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  bytes->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

// Splits text into lines, skipping empty lines and (if hash_comments) lines
// starting with '#'; calls f(line_begin, line_end) until it returns false.
template <typename F>
void for_each_line(const std::string& text, size_t from, bool hash_comments, F&& f) {
  size_t i = from;
  while (i < text.size()) {
    size_t e = text.find('\n', i);
    if (e == std::string::npos) e = text.size();
    size_t b = i;
    while (b < e && (text[b] == ' ' || text[b] == '\t' || text[b] == '\r')) ++b;
    i = e + 1;
    if (b == e || (hash_comments && text[b] == '#')) continue;
    if (!f(text.data() + b, text.data() + e)) return;
  }
}

// Parses three doubles from [p, end); false if fewer are there.
bool three_doubles(const char* p, const char* end, Vec3* out) {
  std::string line(p, end);  // strtod needs a terminated string
  const char* s = line.c_str();
  for (int k = 0; k < 3; ++k) {
    char* next = nullptr;
    const double v = std::strtod(s, &next);
    if (next == s) return false;
    (*out)[k] = v;
    s = next;
  }
  return true;
}

// One pass over an ASCII OFF file: header keyword, "nv nf ne" (possibly on
// the keyword's line), nv vertex lines, nf face lines "n i1 .. in".
struct OffScan {
  bool understood = false;  // a text OFF variant this pass reads
  uint64_t nv = 0, nf = 0;
  std::vector<Vec3> points;
  uint64_t faces = 0;       // complete face lines seen
  std::vector<int64_t> corners;          // vertex index per face corner, as written
  std::vector<size_t> polygon_begin{0};  // face i is corners[begin[i], begin[i+1])
  std::string problem;      // structural problem, "" if none
};

OffScan scan_off(const std::string& text) {
  OffScan scan;
  int stage = 0;  // 0 keyword, 1 counts, 2 vertices, 3 faces
  for_each_line(text, 0, true, [&](const char* b, const char* e) {
    std::string line(b, e);
    if (stage == 0) {
      std::istringstream ls(line);
      std::string keyword;
      ls >> keyword;
      // Plain, colour, normal and texture variants only; no nOFF/4OFF, no binary.
      if (keyword.size() < 3 || keyword.compare(keyword.size() - 3, 3, "OFF") != 0 ||
          keyword.find_first_of("n4") != std::string::npos)
        return false;
      std::string rest;
      std::getline(ls, rest);
      if (rest.find("BINARY") != std::string::npos) return false;
      scan.understood = true;
      stage = 1;
      if (rest.find_first_not_of(" \t\r") == std::string::npos) return true;
      line = rest;
    }
    if (stage == 1) {
      std::istringstream ls(line);
      if (!(ls >> scan.nv >> scan.nf)) {
        scan.problem = "the line after the OFF keyword must give the vertex and face counts";
        return false;
      }
      if (scan.nv == 0 || scan.nf == 0) {
        scan.problem = "mesh is empty (" + std::to_string(scan.nv) + " vertices, " + std::to_string(scan.nf) + " faces)";
        return false;
      }
      stage = 2;
      scan.points.reserve(std::min<uint64_t>(scan.nv, text.size() / 6 + 1));
      return scan.nf > 0 || scan.nv > 0;
    }
    if (stage == 2) {
      Vec3 p;
      if (!three_doubles(b, e, &p)) {
        scan.problem = "vertex " + std::to_string(scan.points.size()) + " does not have three coordinates";
        return false;
      }
      scan.points.push_back(p);
      if (scan.points.size() == scan.nv) stage = 3;
      return scan.points.size() < scan.nv || scan.nf > 0;
    }
    std::istringstream ls(line);
    long long n = 0;
    if (!(ls >> n) || n < 0) {
      scan.problem = "face " + std::to_string(scan.faces) + " does not start with its corner count";
      return false;
    }
    if (n < 3) {
      scan.problem = "face " + std::to_string(scan.faces) + " has " + std::to_string(n) + " corners";
      return false;
    }
    for (long long k = 0; k < n; ++k) {
      long long index;
      if (!(ls >> index)) {
        scan.problem = "face " + std::to_string(scan.faces) + " has fewer than the " + std::to_string(n) +
                       " vertex indices it announces";
        return false;
      }
      scan.corners.push_back(index);  // bounded by the line's length
    }
    scan.polygon_begin.push_back(scan.corners.size());
    ++scan.faces;
    return scan.faces < scan.nf;
  });
  if (scan.understood && scan.problem.empty()) {
    if (stage == 1)
      scan.problem = "the vertex and face counts are missing";
    else if (scan.points.size() < scan.nv)
      scan.problem = "the file ends after " + std::to_string(scan.points.size()) + " of " + std::to_string(scan.nv) +
                     " vertices";
    else if (scan.faces < scan.nf)
      scan.problem = "the file ends after " + std::to_string(scan.faces) + " of " + std::to_string(scan.nf) + " faces";
  }
  return scan;
}

bool obj_coordinates(const std::string& text, std::vector<Vec3>* points) {
  bool ok = true;
  for_each_line(text, 0, true, [&](const char* b, const char* e) {
    if (e - b >= 2 && b[0] == 'v' && (b[1] == ' ' || b[1] == '\t')) {
      Vec3 p;
      if (!three_doubles(b + 2, e, &p)) {
        ok = false;
        return false;
      }
      points->push_back(p);
    }
    return true;
  });
  return ok;
}

double read_binary_scalar(const char* p, const std::string& type, bool swap) {
  unsigned char b[8];
  const int n = ply_type_size(type);
  std::memcpy(b, p, n);
  if (swap)
    for (int i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
  auto as = [&](auto v) {
    std::memcpy(&v, b, sizeof v);
    return static_cast<double>(v);
  };
  if (type == "char" || type == "int8") return as(int8_t());
  if (type == "uchar" || type == "uint8") return as(uint8_t());
  if (type == "short" || type == "int16") return as(int16_t());
  if (type == "ushort" || type == "uint16") return as(uint16_t());
  if (type == "int" || type == "int32") return as(int32_t());
  if (type == "uint" || type == "uint32") return as(uint32_t());
  if (type == "float" || type == "float32") return as(float());
  return as(double());
}

bool ply_coordinates(const std::string& path, std::vector<Vec3>* points) {
  PlyLayout layout;
  if (!read_ply_layout(path, &layout)) return false;
  // Elements before "vertex" must be skippable, vertex properties all scalars.
  uint64_t skip_bytes = 0, skip_lines = 0;
  const PlyElement* vertex = nullptr;
  for (const PlyElement& el : layout.elements) {
    if (el.name == "vertex") {
      vertex = &el;
      break;
    }
    skip_lines += el.count;
    for (const PlyProperty& p : el.properties) {
      if (p.list || p.size == 0) return false;
      skip_bytes += el.count * p.size;
    }
  }
  if (!vertex) return false;
  int xyz[3] = {-1, -1, -1};
  uint64_t stride = 0;
  std::vector<uint64_t> offset;
  for (size_t i = 0; i < vertex->properties.size(); ++i) {
    const PlyProperty& p = vertex->properties[i];
    if (p.list || p.size == 0) return false;
    offset.push_back(stride);
    stride += p.size;
    for (int k = 0; k < 3; ++k)
      if (p.name == std::string(1, "xyz"[k])) xyz[k] = static_cast<int>(i);
  }
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) return false;
  std::string bytes;
  if (!read_all(path, &bytes)) return false;

  if (layout.format == PlyLayout::kAscii) {
    uint64_t line_no = 0;
    bool ok = true;
    for_each_line(bytes, layout.data_offset, false, [&](const char* b, const char* e) {
      if (line_no++ < skip_lines) return true;
      std::istringstream ls(std::string(b, e));
      std::vector<std::string> tokens;
      for (std::string t; ls >> t;) tokens.push_back(t);
      if (tokens.size() < vertex->properties.size()) {
        ok = false;
        return false;
      }
      Vec3 p;
      for (int k = 0; k < 3; ++k) p[k] = std::strtod(tokens[xyz[k]].c_str(), nullptr);
      points->push_back(p);
      return points->size() < vertex->count;
    });
    return ok && points->size() == vertex->count;
  }
  const bool swap = layout.format == PlyLayout::kBinaryBigEndian;  // hosts are little-endian
  const uint64_t begin = layout.data_offset + skip_bytes;
  if (begin + vertex->count * stride > bytes.size()) return false;
  points->resize(vertex->count);
  for (uint64_t v = 0; v < vertex->count; ++v) {
    const char* rec = bytes.data() + begin + v * stride;
    for (int k = 0; k < 3; ++k)
      (*points)[v][k] = read_binary_scalar(rec + offset[xyz[k]], vertex->properties[xyz[k]].type, swap);
  }
  return true;
}

// True if only white space is left on a header line.
bool nothing_more(std::istringstream& ls) {
  std::string extra;
  return !(ls >> extra);
}

}  // namespace

bool read_ply_layout(const std::string& path, PlyLayout* layout) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.compare(0, 3, "ply") != 0) return false;
  bool have_format = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // A header is text. OpenMesh's header scanner loops and allocates without
    // bound on some control bytes (found by mesh_reader_fuzzer), so such a
    // header never reaches it.
    for (char c : line)
      if ((static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f) return false;
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      // "format <kind> 1.0" and nothing else: OpenMesh's header scanner never
      // returns when the version does not parse (found by mesh_reader_fuzzer).
      std::string f, version;
      if (!(ls >> f >> version) || version != "1.0" || !nothing_more(ls)) return false;
      if (f == "ascii") layout->format = PlyLayout::kAscii;
      else if (f == "binary_little_endian") layout->format = PlyLayout::kBinaryLittleEndian;
      else if (f == "binary_big_endian") layout->format = PlyLayout::kBinaryBigEndian;
      else return false;
      have_format = true;
    } else if (word == "element") {
      PlyElement el;
      std::string count;
      if (!(ls >> el.name >> count) || !nothing_more(ls) || count.empty() || count.size() > 10 ||
          count.find_first_not_of("0123456789") != std::string::npos)
        return false;
      el.count = std::stoull(count);
      if (el.count > 0x7fffffffu) return false;  // OpenMesh counts in int
      layout->elements.push_back(el);
    } else if (word == "property") {
      // Every token the grammar asks for, with known types: OpenMesh's header
      // scanner never returns on a property line without a name (found by
      // mesh_reader_fuzzer).
      if (layout->elements.empty()) return false;
      PlyProperty p;
      std::string t;
      if (!(ls >> t)) return false;
      if (t == "list") {
        std::string count_type;
        if (!(ls >> count_type >> p.type >> p.name)) return false;
        p.list = true;
        p.count_size = ply_type_size(count_type);
        if (p.count_size == 0) return false;
      } else {
        p.type = t;
        if (!(ls >> p.name)) return false;
      }
      p.size = ply_type_size(p.type);
      if (p.size == 0 || !nothing_more(ls)) return false;
      layout->elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      if (!have_format) return false;
      layout->data_offset = static_cast<uint64_t>(in.tellg());
      in.seekg(0, std::ios::end);
      layout->file_size = static_cast<uint64_t>(in.tellg());
      return true;
    }
  }
  return false;
}

std::string binary_ply_truncation(const PlyLayout& layout) {
  if (layout.format == PlyLayout::kAscii) return "";
  const uint64_t body = layout.file_size - layout.data_offset;
  uint64_t need = 0;  // lower bound: a list has at least its count (faces: count + 3 indices)
  for (const PlyElement& el : layout.elements) {
    uint64_t per = 0;
    for (const PlyProperty& p : el.properties) {
      if (p.size == 0 || (p.list && p.count_size == 0)) return "";
      per += p.list ? p.count_size + (el.name == "face" ? 3 * p.size : 0) : p.size;
    }
    // Guard against absurd counts overflowing the bound.
    if (per > 0 && el.count > (UINT64_MAX - need) / per) return "the header announces more data than can exist";
    need += el.count * per;
    if (body < need)
      return "file ends inside the " + el.name + " list (" + std::to_string(el.count) + " announced, " +
             std::to_string(body) + " bytes of data present)";
  }
  return "";
}

std::string ascii_ply_structure_problem(const std::string& path, const PlyLayout& layout) {
  if (layout.format != PlyLayout::kAscii) return "";
  std::string text;
  if (!read_all(path, &text) || layout.data_offset > text.size()) return "";
  // Every value the header announces must be there and be a number: OpenMesh's
  // ASCII reader keeps reading from a failed stream, appending without bound
  // (found by mesh_reader_fuzzer).
  const char* p = text.data() + layout.data_offset;
  const char* const end = text.data() + text.size();
  auto next_number = [&](double* value) {
    while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
    if (p == end) return false;
    const char* token = p;
    while (p < end && !std::isspace(static_cast<unsigned char>(*p))) ++p;
    const std::string t(token, p);
    char* stop = nullptr;
    *value = std::strtod(t.c_str(), &stop);
    return stop == t.c_str() + t.size();
  };
  for (const PlyElement& el : layout.elements)
    for (uint64_t i = 0; i < el.count; ++i)
      for (const PlyProperty& prop : el.properties) {
        const std::string where = el.name + " " + std::to_string(i) + ", property " + prop.name;
        double v = 0;
        if (!next_number(&v)) return "missing or non-numeric value at " + where;
        if (!prop.list) continue;
        if (!(v >= 0 && v <= 1e6) || v != std::floor(v)) return "bad list length at " + where;
        const uint64_t length = static_cast<uint64_t>(v);
        for (uint64_t k = 0; k < length; ++k)
          if (!next_number(&v)) return "missing or non-numeric list item at " + where;
      }
  return "";
}

// One OBJ face corner: v, v/t, v//n or v/t/n, each a non-zero integer.
bool obj_corner(const std::string& token) {
  size_t i = 0;
  for (int field = 0; field < 3; ++field) {
    const size_t start = i;
    if (i < token.size() && token[i] == '-') ++i;
    const size_t digits = i;
    while (i < token.size() && std::isdigit(static_cast<unsigned char>(token[i]))) ++i;
    const bool empty = i == start;
    if (!empty && (i == digits || token.find_first_not_of('0', digits) >= i)) return false;  // "-", or zero
    if (empty && field != 1) return false;  // only the texture index may be left out
    if (i == token.size()) return !empty;
    if (token[i] != '/') return false;
    ++i;
  }
  return false;
}

std::string obj_structure_problem(const std::string& path) {
  std::string text;
  if (!read_all(path, &text)) return "";
  // OpenMesh's OBJ reader asserts on a face whose corners do not parse
  // (found by mesh_reader_fuzzer); such a face never reaches it.
  size_t line_no = 0, face = 0;
  std::string problem;
  for_each_line(text, 0, true, [&](const char* b, const char* e) {
    ++line_no;
    std::istringstream ls(std::string(b, e));
    std::string keyword, token;
    ls >> keyword;
    if (keyword != "f") return true;
    int corners = 0;
    while (ls >> token && token[0] != '#') {
      if (!obj_corner(token)) {
        problem = "face " + std::to_string(face) + " has a corner '" + token.substr(0, 20) +
                  "' that is not a vertex index";
        for (char& c : problem)
          if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
        return false;
      }
      ++corners;
    }
    if (corners < 3) {
      problem = "face " + std::to_string(face) + " has " + std::to_string(corners) + " corners";
      return false;
    }
    ++face;
    return true;
  });
  return problem;
}

std::string read_text_off(const std::string& path, std::vector<Vec3>* points, std::vector<int64_t>* corners,
                          std::vector<size_t>* polygon_begin) {
  std::string text;
  if (!read_all(path, &text)) return "cannot read the file";
  OffScan scan = scan_off(text);
  if (scan.understood) {
    if (!scan.problem.empty()) return scan.problem;
    points->swap(scan.points);
    corners->swap(scan.corners);
    polygon_begin->swap(scan.polygon_begin);
    return "";
  }
  std::string keyword;
  for_each_line(text, 0, true, [&](const char* b, const char* e) {
    std::istringstream(std::string(b, e)) >> keyword;
    return false;
  });
  if (keyword.size() > 40) keyword = keyword.substr(0, 40) + "...";
  for (char& c : keyword)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return "unsupported OFF variant '" + keyword +
         "' (text OFF, COFF, NOFF, STOFF and their combinations are read; binary OFF, nOFF and 4OFF are not)";
}

bool read_double_coordinates(const std::string& path, const std::string& format, std::vector<Vec3>* points) {
  points->clear();
  if (format == "ply") return ply_coordinates(path, points);
  std::string text;
  if (!read_all(path, &text)) return false;
  if (format == "obj") return obj_coordinates(text, points);
  return false;
}

}  // namespace nmc::detail
