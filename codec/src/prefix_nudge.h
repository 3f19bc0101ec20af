// Encoder-side guard for progressive quality (internal; encoder.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include "nmc/codec/encoder.h"

namespace nmc {

// A quantized value pushed just across the boundary of its refinement bit at
// `plane`, keeping its higher bits: up = the bit becomes 1 (the value rises to
// the half-interval's lower end), else 0 (it falls to the lower half's top).
struct PrefixNudge {
  uint32_t level = 0, edge = 0;
  uint8_t comp = 0, plane = 0;
  bool up = false;
};

// Applies nudge `n` to q (sign kept) if |q| is significant above n.plane,
// its bit n.plane is not yet the wanted one and the move is at most
// max_move·2^plane quanta. Returns whether q changed.
bool apply_prefix_nudge(const PrefixNudge& n, double max_move, int32_t& q);

struct PrefixNudgeOptions {
  // A plane end may lose at most this much PSNR (dB) against the state just
  // before its refinement pass counts (the end of its sorting pass).
  double tolerance_db = 0.01;
  // A value moves by at most this fraction of its refinement interval 2^n.
  double max_move = 0.125;
  int max_trials_per_plane = 48;  // candidates tried per plane end, cheapest first
};

// Checks the plane ends of `q` from plane index first_plane on (0 = the top
// plane, as encode_quantized will choose it; planes below min_plane are not
// coded): a plane end must stay within tolerance of the end of its sorting
// pass, in vertex squared error against in.finest_points at the decoder's
// automatic level and at level L. At the first plane end that does not, tries
// nudges of the values refined there, cheapest first, keeps those that lower
// the error, appends them to `nudges` and returns that plane index (the
// caller re-runs its closed loop with the nudges, then checks on from the next
// plane). Returns -1 if every plane end checked is within tolerance.
int find_prefix_nudges(const EncodeInput& in, const Hierarchy& h, const CoderParams& params, int min_plane,
                       const QuantizedPyramid& q, int first_plane, const PrefixNudgeOptions& options,
                       std::vector<PrefixNudge>& nudges);

}  // namespace nmc
