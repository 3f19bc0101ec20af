// Shared by the fuzz targets: a property check that fires in release builds
// too (conventions practice 4: NDEBUG builds are exactly as strict), a tiny
// byte producer, and the structural check of a decoded mesh.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <unordered_set>
#include <vector>

#include "nmc/format/container.h"

#include "nmc/codec/mesh.h"

// abort() so libFuzzer (and the plain driver) report the input as a crash.
#define FUZZ_CHECK(cond)                                                                   \
  do {                                                                                     \
    if (!(cond)) {                                                                         \
      std::fprintf(stderr, "fuzz property failed: %s (%s:%d)\n", #cond, __FILE__, __LINE__); \
      std::abort();                                                                        \
    }                                                                                      \
  } while (0)

namespace nmc::fuzz {

// Takes bytes from the front; 0 once exhausted (so every input is valid).
class ByteSource {
 public:
  ByteSource(const uint8_t* data, size_t size) : p_(data), end_(data + size) {}
  uint8_t byte() { return p_ < end_ ? *p_++ : 0; }
  // Uniform-ish in [lo, hi].
  int range(int lo, int hi) { return lo + static_cast<int>(byte() % static_cast<unsigned>(hi - lo + 1)); }
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }
  const uint8_t* data() const { return p_; }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
};

// A decoder's output must be a closed, oriented, edge-manifold triangle mesh
// with finite points: every face's indices in range and distinct, every
// directed edge used once and its reverse used once.
inline bool is_closed_oriented_finite(const TriMesh& m) {
  for (const Vec3& p : m.points)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  const uint64_t n = m.points.size();
  std::unordered_set<uint64_t> directed;
  directed.reserve(m.faces.size() * 3);
  for (const Face& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      const uint64_t a = f[k], b = f[(k + 1) % 3];
      if (a >= n || b >= n || a == b) return false;
      if (!directed.insert(a << 32 | b).second) return false;
    }
  }
  for (uint64_t e : directed)
    if (!directed.count((e & 0xFFFFFFFFu) << 32 | e >> 32)) return false;
  return true;
}

// Rewrites every checksum of a (possibly mutated) .nmc file so it matches the
// bytes (header, TOC, and each chunk payload that is present), so mutations
// reach the parsers behind the checksums instead of dying at them — as PNG
// fuzzers fix CRCs. Walks the layout of spec/01 with bounds checks by
// subtraction and stops at the first thing that does not parse.
inline void fix_checksums(std::vector<uint8_t>& f) {
  const size_t n = f.size();
  size_t pos = 11;  // magic, version, file flags
  auto varint = [&](uint64_t* v) {
    *v = 0;
    for (int i = 0; i < 10; ++i) {
      if (pos >= n) return false;
      const uint8_t b = f[pos++];
      *v |= uint64_t(b & 0x7F) << (7 * i);
      if (!(b & 0x80)) return true;
    }
    return false;
  };
  auto put32 = [&](size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) f[at + i] = static_cast<uint8_t>(v >> (8 * i));
  };
  uint64_t hsize;
  if (pos > n || !varint(&hsize) || n - pos < hsize || n - pos - hsize < 4) return;
  pos += hsize;
  put32(pos, checksum32(f.data(), pos));
  pos += 4;
  const size_t toc_start = pos;
  uint64_t tsize;
  if (!varint(&tsize) || n - pos < tsize || n - pos - tsize < 4) return;
  const size_t toc_end = pos + tsize;  // the TOC checksum sits here
  uint64_t count;
  if (!varint(&count)) return;
  size_t payload = toc_end + 4;
  for (uint64_t i = 0; i < count && pos < toc_end; ++i) {
    if (toc_end - pos < 2) break;
    pos += 2;  // type, flags
    uint64_t size;
    if (!varint(&size) || pos > toc_end || toc_end - pos < 4) break;
    if (payload <= n && n - payload >= size) {
      put32(pos, checksum32(f.data() + payload, static_cast<size_t>(size)));
      payload += size;
    } else {
      payload = n + 1;  // later payloads are absent
    }
    pos += 4;
  }
  put32(toc_end, checksum32(f.data() + toc_start, toc_end - toc_start));
}

}  // namespace nmc::fuzz
