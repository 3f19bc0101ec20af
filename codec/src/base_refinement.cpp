// Progressive base-mesh precision (spec/02 §8, format 0.3): the low bits of
// the base coordinates travel at the start of the bit-plane chunks, each
// where the coefficients become fine enough to need it, so a short prefix
// does not pay for base precision its coarse details cannot use. A decoder
// places each coordinate at the midpoint of the grid values still possible,
// one whole bit-major pass at a time.
#include <algorithm>
#include <cmath>

#include "nmc/codec/base_mesh.h"

namespace nmc {

void refinement_bits_in_plane(const BaseRefinement& r, int k, int plane_count, int* first, int* end) {
  *first = *end = 0;
  if (plane_count <= 0 || k < 0 || k >= plane_count) return;
  // Chunk of bit i: min(plane[i], P − 1); non-decreasing in i.
  const auto chunk = [&](int i) { return std::min<int>(r.plane[i], plane_count - 1); };
  int i = 0;
  while (i < r.bits && chunk(i) < k) ++i;
  *first = i;
  while (i < r.bits && chunk(i) == k) ++i;
  *end = i;
}

uint64_t refinement_bytes_in_plane(const BaseRefinement& r, uint64_t vertices, int k, int plane_count) {
  int first = 0, end = 0;
  refinement_bits_in_plane(r, k, plane_count, &first, &end);
  return (3 * vertices * uint64_t(end - first) + 7) / 8;
}

std::vector<uint8_t> pack_refinement(const std::vector<GridPoint>& q, const BaseRefinement& r, int k,
                                     int plane_count) {
  int first = 0, end = 0;
  refinement_bits_in_plane(r, k, plane_count, &first, &end);
  std::vector<uint8_t> out((3 * q.size() * size_t(end - first) + 7) / 8, 0);
  size_t t = 0;
  for (int i = first; i < end; ++i) {
    const int b = r.bits - 1 - i;
    for (const GridPoint& p : q)
      for (int c = 0; c < 3; ++c, ++t) out[t >> 3] |= uint8_t(((p[c] >> b) & 1u) << (t & 7));
  }
  return out;
}

double refined_coordinate(const PositionGrid& grid, int axis, uint32_t known, int unknown_bits) {
  // known + (2^u − 1)/2 is a multiple of 1/2 below 2^31: exact in binary64.
  const double value = double(known) + 0.5 * double((uint64_t(1) << unknown_bits) - 1);
  const double offset = value * grid.step;  // rounded product, then rounded sum (as spec/02 §2)
  return grid.origin[axis] + offset;
}

std::vector<Vec3> refined_base_points(const PositionGrid& grid, const std::vector<GridPoint>& q,
                                      const BaseRefinement& r, int known_bits) {
  const int u = r.bits - std::min(std::max(known_bits, 0), r.bits);
  const uint32_t mask = ~((uint32_t(1) << u) - 1);
  std::vector<Vec3> out(q.size());
  for (size_t v = 0; v < q.size(); ++v)
    for (int c = 0; c < 3; ++c) out[v][c] = refined_coordinate(grid, c, q[v][c] & mask, u);
  return out;
}

int refinement_bits_known(const BaseRefinement& r, int planes, int plane_count) {
  if (planes <= 0) return 0;
  if (planes >= plane_count) return plane_count > 0 ? r.bits : 0;
  int first = 0, end = 0;
  refinement_bits_in_plane(r, planes - 1, plane_count, &first, &end);
  return end;
}

BaseRefinement choose_base_refinement(const PositionGrid& grid, double delta, int top_plane, int plane_count,
                                      int shift) {
  BaseRefinement r;
  if (plane_count <= 0) return r;
  // Bits from the least significant up; each later plane than the one before.
  std::vector<uint8_t> plane_of_bit;  // index b
  for (int b = 0; b < grid.bits - 1; ++b) {
    int k = 0;
    while (k < plane_count - 1 && std::ldexp(delta, top_plane - k) > std::ldexp(grid.step, b + shift)) ++k;
    if (k == 0) break;  // this bit and all above it: in the chunk
    plane_of_bit.push_back(uint8_t(std::min(k, 255)));
  }
  r.bits = int(plane_of_bit.size());
  r.plane.assign(plane_of_bit.rbegin(), plane_of_bit.rend());  // i = 0 is bit r − 1
  return r;
}

BaseRefiner::BaseRefiner(const PositionGrid& grid, DecodedBase base, int plane_count)
    : grid_(grid), mesh_(std::move(base.mesh)), q_(std::move(base.q)), r_(std::move(base.refinement)),
      plane_count_(plane_count) {}

uint64_t BaseRefiner::plane_bytes(int k) const { return refinement_bytes_in_plane(r_, q_.size(), k, plane_count_); }

Status BaseRefiner::feed(int k, const uint8_t* data, size_t size, size_t* taken) {
  *taken = 0;
  if (k < plane_) return NMC_FAILURE(kInvalidArgument, "base refinement: chunk %d after chunk %d", k, plane_);
  if (k > plane_) {
    if (plane_ >= 0 && fed_ < plane_bytes(plane_))
      return NMC_FAILURE(kCorrupt, "base refinement: bit-plane chunk %d ended inside its %llu refinement bytes",
                         plane_, static_cast<unsigned long long>(plane_bytes(plane_)));
    plane_ = k;
    fed_ = 0;
  }
  const uint64_t need = plane_bytes(k);
  if (fed_ >= need) return Status::ok();
  int first = 0, end = 0;
  refinement_bits_in_plane(r_, k, plane_count_, &first, &end);
  const uint64_t n = 3 * uint64_t(q_.size());  // coordinates
  const uint64_t plane_bits = n * uint64_t(end - first);
  const size_t take = static_cast<size_t>(std::min<uint64_t>(size, need - fed_));
  for (size_t j = 0; j < take; ++j, ++fed_) {
    const uint8_t byte = data[j];
    for (int s = 0; s < 8; ++s) {
      const uint64_t t = fed_ * 8 + uint64_t(s);  // bit index within this chunk's refinement
      const int bit = (byte >> s) & 1;
      if (t >= plane_bits) {
        if (bit) return NMC_FAILURE(kCorrupt, "base refinement: padding bit %d of bit-plane chunk %d is 1", s, k);
        continue;
      }
      const int i = first + int(t / n);
      const uint64_t c = t % n;
      const int b = r_.bits - 1 - i;  // the bit it sets; bits b−1..0 still unknown
      q_[c / 3][c % 3] |= uint32_t(bit) << b;
      // A pass (bit i of every coordinate) counts once complete, as a
      // coefficient plane's refinement pass does (spec/04 §7): a half-applied
      // pass would move some vertices and not their neighbours.
      if (c + 1 == n)
        for (size_t v = 0; v < q_.size(); ++v)
          for (int axis = 0; axis < 3; ++axis) mesh_.points[v][axis] = refined_coordinate(grid_, axis, q_[v][axis], b);
    }
  }
  *taken = take;
  return Status::ok();
}

}  // namespace nmc
