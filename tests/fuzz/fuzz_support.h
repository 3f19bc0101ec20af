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
// bytes (the head, and each chunk payload that is present), so mutations
// reach the parsers behind the checksums instead of dying at them — as PNG
// fuzzers fix CRCs. Walks the layout of spec/01 (format 0.3) with bounds
// checks by subtraction and stops at the first thing that does not parse.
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
  auto skip = [&](uint64_t k) {
    if (pos > n || n - pos < k) return false;
    pos += static_cast<size_t>(k);
    return true;
  };
  auto put32 = [&](size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) f[at + i] = static_cast<uint8_t>(v >> (8 * i));
  };
  uint64_t hsize;
  if (pos > n || !varint(&hsize) || n - pos < hsize || n - pos - hsize < 4) return;
  const size_t head_end = pos + static_cast<size_t>(hsize);  // the head checksum sits here
  put32(head_end, checksum32(f.data(), head_end));
  // The chunk sizes, from the TOC fields at the end of the head body.
  std::vector<uint64_t> sizes;
  uint64_t v, params, plane_field, extras;
  if (varint(&v) && varint(&v) && skip(26) && varint(&params) && skip(params) && varint(&v)) {
    sizes.push_back(v);
    if (varint(&plane_field)) {
      for (uint64_t k = 0; k < (plane_field >> 1) && pos < head_end && varint(&v); ++k) sizes.push_back(v);
      if (pos < head_end && varint(&extras))
        for (uint64_t k = 0; k < extras && pos < head_end && skip(1) && varint(&v); ++k) sizes.push_back(v);
    }
  }
  size_t at = head_end + 4;
  for (uint64_t size : sizes) {
    if (at > n || n - at < 4 || n - at - 4 < size) return;  // later payloads are absent
    put32(at, checksum32(f.data() + at + 4, static_cast<size_t>(size)));
    at += 4 + static_cast<size_t>(size);
  }
}

}  // namespace nmc::fuzz
