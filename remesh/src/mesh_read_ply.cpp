// PLY parser (mesh_io_internal.h), after Greg Turk's PLY format description
// (http://paulbourke.net/dataformats/ply/): a text header of element and
// property declarations up to "end_header", then the elements in order, as
// whitespace-separated ASCII numbers or packed binary of either byte order.
#include <cmath>
#include <cstring>

#include "mesh_io_internal.h"

namespace nmc::detail {
namespace {

enum class Type { kNone, kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

Type parse_type(const std::string& t) {
  if (t == "char" || t == "int8") return Type::kInt8;
  if (t == "uchar" || t == "uint8") return Type::kUint8;
  if (t == "short" || t == "int16") return Type::kInt16;
  if (t == "ushort" || t == "uint16") return Type::kUint16;
  if (t == "int" || t == "int32") return Type::kInt32;
  if (t == "uint" || t == "uint32") return Type::kUint32;
  if (t == "float" || t == "float32") return Type::kFloat32;
  if (t == "double" || t == "float64") return Type::kFloat64;
  return Type::kNone;
}

size_t type_size(Type t) {
  switch (t) {
    case Type::kInt8: case Type::kUint8: return 1;
    case Type::kInt16: case Type::kUint16: return 2;
    case Type::kInt32: case Type::kUint32: case Type::kFloat32: return 4;
    case Type::kFloat64: return 8;
    default: return 0;
  }
}

bool is_integer(Type t) { return t != Type::kFloat32 && t != Type::kFloat64; }

struct Property {
  std::string name;
  Type type = Type::kNone;        // of a scalar, or of a list's items
  Type count_type = Type::kNone;  // of a list's length; kNone for a scalar
  bool list() const { return count_type != Type::kNone; }
};
struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};
struct Layout {
  enum Format { kAscii, kBinaryLittleEndian, kBinaryBigEndian } format = kAscii;
  std::vector<Element> elements;
  size_t body = 0;  // offset of the first byte after "end_header\n"
};

// Parses the header; "" or what is wrong with it.
std::string parse_header(const std::string& bytes, Layout* layout) {
  size_t i = 0;
  bool have_format = false, first = true;
  while (i < bytes.size()) {
    size_t e = bytes.find('\n', i);
    if (e == std::string::npos) return "no 'end_header' line";
    std::string line = bytes.substr(i, e - i);
    i = e + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    for (char c : line)
      if ((static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f) return "control bytes in the header";
    TokenReader ls(line.data(), line.data() + line.size());
    std::string word;
    ls.next(&word);
    if (first) {
      if (word != "ply" || !ls.at_end()) return "the file does not start with 'ply'";
      first = false;
      continue;
    }
    if (word == "comment" || word == "obj_info") continue;
    if (word == "format") {
      std::string f, version;
      if (!ls.next(&f) || !ls.next(&version) || version != "1.0" || !ls.at_end() || have_format)
        return "the format line must be 'format ascii|binary_little_endian|binary_big_endian 1.0', once";
      if (f == "ascii") layout->format = Layout::kAscii;
      else if (f == "binary_little_endian") layout->format = Layout::kBinaryLittleEndian;
      else if (f == "binary_big_endian") layout->format = Layout::kBinaryBigEndian;
      else return "unknown format '" + printable(f) + "'";
      have_format = true;
    } else if (word == "element") {
      Element el;
      int64_t count = 0;
      if (!ls.next(&el.name) || !ls.next_integer(0, INT64_MAX, &count) || !ls.at_end())
        return "an element line must be 'element <name> <count>'";
      el.count = static_cast<uint64_t>(count);
      layout->elements.push_back(el);
    } else if (word == "property") {
      if (layout->elements.empty()) return "a property line before any element";
      Property p;
      std::string t;
      if (!ls.next(&t)) return "a property line without a type";
      if (t == "list") {
        std::string count_type, item_type;
        if (!ls.next(&count_type) || !ls.next(&item_type)) return "a list property without its types";
        p.count_type = parse_type(count_type);
        p.type = parse_type(item_type);
        if (p.count_type == Type::kNone || !is_integer(p.count_type))
          return "a list length of type '" + printable(count_type) + "' (an integer type is needed)";
      } else {
        p.type = parse_type(t);
      }
      if (p.type == Type::kNone) return "unknown property type";
      if (!ls.next(&p.name) || !ls.at_end()) return "a property line must end with the property's name";
      layout->elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      if (!have_format) return "no format line";
      if (!ls.at_end()) return "text after 'end_header'";
      layout->body = i;
      return "";
    } else {
      return "unknown header line '" + printable(word) + "'";
    }
  }
  return "no 'end_header' line";
}

// Values of the body, one at a time, in either encoding.
class BodyReader {
 public:
  BodyReader(const std::string& bytes, const Layout& layout)
      : p_(bytes.data() + layout.body), end_(bytes.data() + bytes.size()), format_(layout.format),
        text_(p_, end_) {}

  // The next value of type t; false if the body ends (or, in ASCII, the
  // token is not a number).
  bool value(Type t, double* v) {
    if (format_ == Layout::kAscii) return text_.next_number(v);
    const size_t n = type_size(t);
    if (static_cast<size_t>(end_ - p_) < n) return false;
    unsigned char b[8];
    std::memcpy(b, p_, n);
    p_ += n;
    if (format_ == Layout::kBinaryBigEndian)  // hosts are little-endian
      for (size_t k = 0; k < n / 2; ++k) std::swap(b[k], b[n - 1 - k]);
    auto as = [&](auto x) {
      std::memcpy(&x, b, sizeof x);
      return static_cast<double>(x);
    };
    switch (t) {
      case Type::kInt8: *v = as(int8_t()); break;
      case Type::kUint8: *v = as(uint8_t()); break;
      case Type::kInt16: *v = as(int16_t()); break;
      case Type::kUint16: *v = as(uint16_t()); break;
      case Type::kInt32: *v = as(int32_t()); break;
      case Type::kUint32: *v = as(uint32_t()); break;
      case Type::kFloat32: *v = as(float()); break;
      default: *v = as(double()); break;
    }
    return true;
  }
  // Whether the rest of the body can hold `count` more records of at least
  // `bytes` bytes each if binary, or of `values` values each if ASCII (a
  // value takes at least a digit and a blank).
  bool can_hold(uint64_t count, size_t bytes, size_t values) const {
    const uint64_t left = format_ == Layout::kAscii ? static_cast<uint64_t>(end_ - text_.position()) + 1
                                                    : static_cast<uint64_t>(end_ - p_);
    const uint64_t per = format_ == Layout::kAscii ? 2 * static_cast<uint64_t>(values) : bytes;
    return per == 0 || count <= left / per;
  }
  bool ascii() const { return format_ == Layout::kAscii; }

 private:
  const char* p_;
  const char* end_;
  Layout::Format format_;
  TokenReader text_;
};

}  // namespace

std::string read_ply(const std::string& bytes, PolygonSoup* soup) {
  Layout layout;
  const std::string header = parse_header(bytes, &layout);
  if (!header.empty()) return "malformed PLY header: " + header;
  BodyReader body(bytes, layout);
  const char* what = body.ascii() ? "malformed ASCII PLY: " : "truncated binary PLY: ";
  bool have_vertices = false;
  for (const Element& el : layout.elements) {
    const bool vertex = el.name == "vertex" && !have_vertices, face = el.name == "face";
    int xyz[3] = {-1, -1, -1};
    int indices = -1;
    for (size_t k = 0; k < el.properties.size(); ++k) {
      const Property& p = el.properties[k];
      for (int c = 0; c < 3; ++c)
        if (vertex && !p.list() && p.name == std::string(1, "xyz"[c])) xyz[c] = static_cast<int>(k);
      if (face && p.list() && (p.name == "vertex_indices" || p.name == "vertex_index")) indices = static_cast<int>(k);
    }
    if (vertex && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0))
      return "malformed PLY header: the vertex element needs scalar properties x, y and z";
    if (face && indices >= 0 && !is_integer(el.properties[indices].type))
      return "malformed PLY header: the face element's vertex indices are not of an integer type";
    // Counts are checked against the bytes left before anything is reserved.
    auto ends_inside = [&](uint64_t complete) {
      return std::string(what) + "file ends inside the " + printable(el.name) + " list (" + std::to_string(el.count) +
             " announced, " + std::to_string(complete) + " complete)";
    };
    if (el.properties.empty()) continue;  // items of no bytes
    if (!body.can_hold(el.count, el.properties.size(), el.properties.size()))
      return body.ascii() ? std::string(what) + "the body cannot hold the " + std::to_string(el.count) + " " +
                                printable(el.name) + " items the header announces"
                          : ends_inside(0);
    if (vertex) soup->points.reserve(el.count);
    for (uint64_t i = 0; i < el.count; ++i) {
      Vec3 point;
      for (size_t k = 0; k < el.properties.size(); ++k) {
        const Property& p = el.properties[k];
        const std::string where = printable(el.name) + " " + std::to_string(i) + ", property " + printable(p.name);
        double v = 0;
        if (!body.value(p.list() ? p.count_type : p.type, &v)) {
          return body.ascii() ? std::string(what) + "missing or non-numeric value at " + where : ends_inside(i);
        }
        if (!p.list()) {
          for (int c = 0; c < 3; ++c)
            if (static_cast<int>(k) == xyz[c]) point[c] = v;
          continue;
        }
        // An ASCII length can be any number: bound it before converting
        // (found by mesh_reader_fuzzer: 3e107 overflowed the cast).
        if (!(v >= 0 && v <= 4294967295.0) || v != std::floor(v))
          return std::string(what) + "bad list length at " + where;
        if (!body.can_hold(static_cast<uint64_t>(v), type_size(p.type), 1))
          return body.ascii() ? std::string(what) + "missing or non-numeric list item at " + where : ends_inside(i);
        const uint64_t length = static_cast<uint64_t>(v);
        for (uint64_t n = 0; n < length; ++n) {
          double item = 0;
          if (!body.value(p.type, &item))
            return body.ascii() ? std::string(what) + "missing or non-numeric list item at " + where : ends_inside(i);
          if (static_cast<int>(k) != indices) continue;
          if (item != std::floor(item) || std::fabs(item) > 9.0e15)
            return std::string(what) + "vertex index " + std::to_string(n) + " at " + where + " is not an integer";
          soup->corners.push_back(static_cast<int64_t>(item));
        }
        if (static_cast<int>(k) == indices) soup->end_polygon();
      }
      if (vertex) soup->points.push_back(point);
    }
    if (vertex) have_vertices = true;
  }
  if (!have_vertices) return "malformed PLY header: no vertex element";
  return "";
}

}  // namespace nmc::detail
