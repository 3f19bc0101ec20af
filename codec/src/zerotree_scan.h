// SPIHT set partitioning on 4-ary edge trees (internal), shared by the encoder and the
// decoder so that both walk exactly the same symbol sequence. Normative in
// spec/04-coefficient-coding.md §3–§4 (contexts §5.2).
//
// Said, Pearlman, "A New, Fast, and Efficient Image Codec Based on Set Partitioning in
// Hierarchical Trees", IEEE TCSVT 6(3), 1996: LIP, LIS (type A = D(e), type B = L(e)),
// LSP; a sorting pass and a refinement pass per bit-plane.
//
// The pass is a resumable state machine: run_plane() asks its Coder for one symbol at
// a time and, if the Coder has no symbol yet (decoder waiting for bytes), returns with
// all state intact; the next call continues at exactly that symbol.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace nmc {
namespace zt {

enum Kind : uint8_t { kSigLip = 0, kSigChild = 1, kSign = 2, kRefine = 3, kSetA = 4, kSetB = 5 };

// Context-model switches. The defaults are the normative model (spec/04 §5); the others
// exist only to measure what each feature is worth (tests/test_zerotree.cpp [.bench],
// [.realbench]).
struct ContextConfig {
  bool component = true;          // normal vs tangential
  int level_cap = 0;              // levels ≥ cap share contexts (0..7; 0: no level context)
  bool parent = false;            // significance bits: parent significant
  bool siblings = true;           // significance bits: significant siblings (0..3)
  bool cross = true;              // tangential significance bits and set A: the other tangential
                                  // component of the same node significant (for set A: its D(n))
  bool self_sig = true;           // set A: the node itself significant
  bool child_count = true;        // set B: significant children (0, 1, ≥2)
  bool cross_set_b = false;       // tangential set B: the other tangential component's L(n) significant
  bool sign_parent = true;        // sign: parent's sign (none / + / −)
  bool sign_siblings = false;     // sign: signs of significant siblings (none / more + / more −)
  bool cross_sign = false;        // tangential sign: the other tangential component's sign
  bool refine_first = false;      // refinement: first refinement of the entry
  int refine_level_cap = 0;       // refinement: level context (as level_cap)
  bool forced_last_child = true;  // 4th leaf child implied significant (no symbol)
  bool reset_per_plane = false;   // reset all probabilities at every chunk
  // Probability estimator (spec/04 §5.1): 2 = mean of two 16-bit estimates adapting
  // with shifts shift_a and shift_b, each shift lowered to ⌊log2(n + 2)⌋ for the first
  // symbols of a context (warmup); 1 = one 16-bit estimate (shift_a); 0 = format 0.1:
  // 12 bits, shift 5, no warm-up.
  int estimator = 2;
  int shift_a = 4, shift_b = 7;
  bool warmup = true;
};

// Adaptive probability state of one context.
struct Ctx {
  uint16_t a = 0, b = 0;  // P(0) in units of 2^-16 (estimator 0: a in units of 2^-12)
  uint8_t n = 0;          // symbols coded, saturating at 255
};

// ⌊log2(n + 2)⌋ for n = 0..255: the warm-up shift of a context after n symbols.
struct WarmupTable {
  uint8_t shift[256];
  constexpr WarmupTable() : shift() {
    for (int n = 0; n < 256; ++n) {
      int v = n + 2, k = 0;
      while (v >>= 1) ++k;
      shift[n] = static_cast<uint8_t>(k);
    }
  }
};
inline constexpr WarmupTable kWarmup{};

struct Node {
  uint32_t gid;    // comp·per_comp + id; id = level offset + e
  uint8_t level;
  uint8_t comp;
  uint8_t type_b;  // LIS only: 0 = D(e) (type A), 1 = L(e) (type B)
  uint8_t unused;
};

struct SigEntry {
  uint32_t gid;
  uint32_t mag;  // known magnitude bits
  uint8_t level;
  uint8_t comp;
};

constexpr uint8_t kFlagSig = 1;
constexpr uint8_t kFlagNeg = 2;
constexpr uint8_t kFlagDSig = 4;   // D(n) found significant (a set A symbol 1)
constexpr uint8_t kFlagLSig = 8;   // L(n) found significant (a set B symbol 1)

// Context table layout (indices into probs).
constexpr int kCtxSig = 0;                  // 2 kinds × 2 comp × 8 level × 2 parent × 4 siblings × 2 cross
constexpr int kCtxSign = kCtxSig + 512;     // 2 comp × 3 parent state × 3 sibling state
constexpr int kCtxRefine = kCtxSign + 18;   // 2 comp × 8 level × 2 first
constexpr int kCtxSetA = kCtxRefine + 32;   // 2 comp × 8 level × 2 self × 2 cross
constexpr int kCtxSetB = kCtxSetA + 64;     // 2 comp × 8 level × 3 children × 2 cross
constexpr int kNumContexts = kCtxSetB + 96;

class Scan {
 public:
  enum Phase : uint8_t { kLip, kLis, kRefinePhase, kPlaneDone };

  void init(uint32_t base_edges, int levels, int comps, int top_plane, const ContextConfig& cfg) {
    cfg_ = cfg;
    e0_ = base_edges;
    levels_ = levels;
    comps_ = comps;
    uint64_t per = 0, count = base_edges;
    level_offset_.assign(1, 0);
    for (int j = 0; j < levels; ++j) {
      per += count;
      level_offset_.push_back(per);
      count *= 4;
    }
    per_comp_ = per;
    flags_.assign(static_cast<size_t>(per * comps), 0);
    lip_.clear();
    lis_.clear();
    lsp_.clear();
    // Growing the lists by doubling costs copies and page faults on every decode;
    // reserve what most streams reach (bounded, so huge limits do not reserve GBs).
    const size_t reserve = static_cast<size_t>(std::min<uint64_t>(per * comps, uint64_t(1) << 22));
    lip_.reserve(reserve);
    lsp_.reserve(reserve);
    lis_.reserve(reserve / 2);
    if (levels > 0) {
      for (int c = 0; c < comps; ++c)
        for (uint32_t e = 0; e < base_edges; ++e)
          lip_.push_back(Node{static_cast<uint32_t>(c * per + e), 0, static_cast<uint8_t>(c), 0, 0});
      if (levels >= 2)
        for (int c = 0; c < comps; ++c)
          for (uint32_t e = 0; e < base_edges; ++e)
            lis_.push_back(Node{static_cast<uint32_t>(c * per + e), 0, static_cast<uint8_t>(c), 0, 0});
    }
    n_ = top_plane;
    phase_ = kLip;
    i_ = w_ = 0;
    sub_ = 0;
    lsp_old_ = 0;
    max_level_ = 0;
    reset_contexts();
  }

  void reset_contexts() {
    Ctx init;
    init.a = init.b = cfg_.estimator == 0 ? 2048 : 32768;
    probs_.assign(kNumContexts, init);
  }

  // Moves to the next (lower) plane; precondition: phase() == kPlaneDone.
  void next_plane() {
    --n_;
    lsp_old_ = lsp_.size();
    phase_ = kLip;
    i_ = w_ = 0;
    sub_ = 0;
    if (cfg_.reset_per_plane) reset_contexts();
  }

  // Codes one symbol with context `ctx`, then adapts it. Coder::code(Kind, gid,
  // uint32_t p0, int prob_bits, int& bit) -> bool (false: no symbol yet).
  template <class Coder>
  bool code(Coder& c, Kind kind, uint32_t gid, int ctx, int& bit) {
    Ctx& x = probs_[ctx];
    if (cfg_.estimator == 0) {
      if (!c.code(kind, gid, x.a, 12, bit)) return false;
      if (bit) x.a = static_cast<uint16_t>(x.a - (x.a >> 5));
      else x.a = static_cast<uint16_t>(x.a + ((4096 - x.a) >> 5));
      return true;
    }
    uint32_t p = cfg_.estimator == 1 ? x.a : (uint32_t(x.a) + x.b + 1) >> 1;
    p = std::min<uint32_t>(std::max<uint32_t>(p, kPMin), 65536 - kPMin);
    if (!c.code(kind, gid, p, 16, bit)) return false;
    const int warm = cfg_.warmup ? kWarmup.shift[x.n] : 16;
    adapt16(x.a, bit, std::min(warm, cfg_.shift_a));
    if (cfg_.estimator == 2) adapt16(x.b, bit, std::min(warm, cfg_.shift_b));
    if (x.n < 255) ++x.n;
    return true;
  }
  static constexpr uint32_t kPMin = 32;
  static void adapt16(uint16_t& p, int bit, int shift) {
    if (bit) p = static_cast<uint16_t>(p - (p >> shift));
    else p = static_cast<uint16_t>(p + ((65535 - p) >> shift));
  }

  // Runs the current plane until it is complete (true) or the coder has no symbol
  // (false).
  template <class Coder>
  bool run_plane(Coder& c) {
    for (;;) {
      switch (phase_) {
        case kLip: {
          if (i_ == lip_.size()) {
            lip_.resize(w_);
            phase_ = kLis;
            i_ = w_ = 0;
            sub_ = 0;
            break;
          }
          const Node nd = lip_[i_];
          if (sub_ == 0) {
            int bit;
            if (!code(c, kSigLip, nd.gid, ctx_sig(kSigLip, nd), bit)) return false;
            if (!bit) {
              lip_[w_++] = nd;
              ++i_;
              break;
            }
            sub_ = 1;
          }
          int neg;
          if (!code(c, kSign, nd.gid, ctx_sign(nd), neg)) return false;
          make_significant(nd, neg);
          sub_ = 0;
          ++i_;
          break;
        }
        case kLis: {
          if (i_ == lis_.size()) {
            lis_.resize(w_);
            phase_ = kRefinePhase;
            i_ = 0;
            break;
          }
          Node nd = lis_[i_];
          if (!nd.type_b) {
            if (sub_ == 0) {
              int bit;
              if (!code(c, kSetA, nd.gid, ctx_set_a(nd), bit)) return false;
              if (!bit) {
                lis_[w_++] = nd;
                ++i_;
                break;
              }
              flags_[nd.gid] |= kFlagDSig;
              sub_ = 1;
            }
            const bool leaves = nd.level + 2 >= levels_;  // L(e) empty
            while (sub_ <= 8) {
              const int k = (sub_ - 1) >> 1;
              const Node ch = child(nd, k);
              if (sub_ & 1) {
                int bit;
                if (k == 3 && leaves && cfg_.forced_last_child && !any_sig(ch.gid - 3, 3)) {
                  bit = 1;  // D(e) = O(e) is significant and the other three are not
                } else if (!code(c, kSigChild, ch.gid, ctx_sig(kSigChild, ch), bit)) {
                  return false;
                }
                if (!bit) {
                  lip_.push_back(ch);
                  sub_ += 2;
                } else {
                  sub_ += 1;
                }
              } else {
                int neg;
                if (!code(c, kSign, ch.gid, ctx_sign(ch), neg)) return false;
                make_significant(ch, neg);
                sub_ += 1;
              }
            }
            if (!leaves) {
              nd.type_b = 1;
              lis_.push_back(nd);
            }
            sub_ = 0;
            ++i_;
            break;
          }
          int bit;
          if (!code(c, kSetB, nd.gid, ctx_set_b(nd), bit)) return false;
          if (!bit) {
            lis_[w_++] = nd;
            ++i_;
            break;
          }
          flags_[nd.gid] |= kFlagLSig;
          for (int k = 0; k < 4; ++k) lis_.push_back(child(nd, k));
          ++i_;
          break;
        }
        case kRefinePhase: {
          // Tight loop: the most frequent symbols at high rates.
          const uint32_t bitmask = 1u << n_;
          for (; i_ < lsp_old_; ++i_) {
            SigEntry& s = lsp_[i_];
            int bit;
            if (!code(c, kRefine, s.gid, ctx_refine(s), bit)) return false;
            if (bit) s.mag |= bitmask;
          }
          phase_ = kPlaneDone;
          return true;
        }
        case kPlaneDone:
          return true;
      }
    }
  }

  // Plane down to which LSP entry `index` counts as known for the
  // reconstruction (spec/04 §7): an entry older than this plane takes its
  // refinement bit only once the whole refinement pass of the plane is done.
  // Refining entries one at a time raises the error of those whose value lay
  // near the old midpoint, and the first entries refined are the coarse ones
  // with the widest support: mid-pass, PSNR measured up to 0.15 dB below the
  // pass's start; held, a longer prefix stays within ~0.02 dB.
  int known_plane(size_t index) const {
    if (index >= lsp_old_ || phase_ == kPlaneDone) return n_;
    return n_ + 1;
  }

  const std::vector<SigEntry>& lsp() const { return lsp_; }
  const std::vector<uint64_t>& level_offset() const { return level_offset_; }
  uint64_t per_comp() const { return per_comp_; }
  int plane() const { return n_; }
  Phase phase() const { return phase_; }
  int max_level() const { return max_level_; }
  uint8_t flag(uint32_t gid) const { return flags_[gid]; }
  size_t list_entries() const { return lip_.size() + lis_.size() + lsp_.size(); }

 private:
  Node child(const Node& nd, int k) const {
    const uint64_t base = uint64_t(nd.comp) * per_comp_;
    const uint64_t id = nd.gid - base;
    return Node{static_cast<uint32_t>(base + 4 * id + e0_ + k), static_cast<uint8_t>(nd.level + 1), nd.comp, 0, 0};
  }
  bool any_sig(uint32_t first, int count) const {
    for (int s = 0; s < count; ++s)
      if (flags_[first + s] & kFlagSig) return true;
    return false;
  }
  void make_significant(const Node& nd, int neg) {
    flags_[nd.gid] |= static_cast<uint8_t>(kFlagSig | (neg ? kFlagNeg : 0));
    lsp_.push_back(SigEntry{nd.gid, 1u << n_, nd.level, nd.comp});
    max_level_ = std::max(max_level_, nd.level + 1);
  }
  int comp_class(int comp) const { return cfg_.component && comp > 0 ? 1 : 0; }
  int level_class(int level) const { return std::min(level, cfg_.level_cap); }
  // Parent gid of a node at level ≥ 1.
  uint32_t parent(const Node& nd) const {
    const uint64_t base = uint64_t(nd.comp) * per_comp_;
    return static_cast<uint32_t>(base + (nd.gid - base - e0_) / 4);
  }
  // Flags of the other tangential component of the same node (0 for the normal one).
  uint8_t cross_flags(const Node& nd) const {
    if (nd.comp == 0) return 0;
    return nd.comp == 1 ? flags_[nd.gid + per_comp_] : flags_[nd.gid - per_comp_];
  }
  int ctx_sig(Kind kind, const Node& nd) const {
    int par = 0, sib = 0;
    if (nd.level > 0) {
      const uint32_t p = parent(nd);
      if (cfg_.parent) par = flags_[p] & kFlagSig;
      if (cfg_.siblings) {
        const uint64_t base = uint64_t(nd.comp) * per_comp_;
        const uint32_t first = static_cast<uint32_t>(base + 4 * (p - base) + e0_);
        for (int s = 0; s < 4; ++s) sib += flags_[first + s] & kFlagSig;  // self is not significant
      }
    }
    const int k = kind == kSigChild ? 1 : 0;
    const int cross = cfg_.cross ? cross_flags(nd) & kFlagSig : 0;
    return kCtxSig +
           (((((k * 2 + comp_class(nd.comp)) * 8 + level_class(nd.level)) * 2 + par) * 4 + sib) * 2 + cross);
  }
  int ctx_sign(const Node& nd) const {
    int ps = 0;
    if (cfg_.sign_parent && nd.level > 0) {
      const uint8_t f = flags_[parent(nd)];
      ps = (f & kFlagSig) ? ((f & kFlagNeg) ? 2 : 1) : 0;
    }
    int ss = 0;
    if (cfg_.sign_siblings && nd.level > 0) {
      const uint32_t p = parent(nd);
      const uint64_t base = uint64_t(nd.comp) * per_comp_;
      const uint32_t first = static_cast<uint32_t>(base + 4 * (p - base) + e0_);
      int balance = 0;
      for (int s = 0; s < 4; ++s) {
        const uint8_t f = flags_[first + s];
        if (f & kFlagSig) balance += (f & kFlagNeg) ? -1 : 1;
      }
      ss = balance > 0 ? 1 : (balance < 0 ? 2 : 0);
    }
    if (cfg_.cross_sign && nd.comp > 0) {
      const uint8_t f = cross_flags(nd);
      ss = (f & kFlagSig) ? ((f & kFlagNeg) ? 2 : 1) : 0;
    }
    return kCtxSign + (comp_class(nd.comp) * 3 + ps) * 3 + ss;
  }

  int ctx_refine(const SigEntry& s) const {
    const int first = cfg_.refine_first && (s.mag >> (n_ + 1)) == 1 ? 1 : 0;
    return kCtxRefine + (comp_class(s.comp) * 8 + std::min<int>(s.level, cfg_.refine_level_cap)) * 2 + first;
  }
  int ctx_set_a(const Node& nd) const {
    const int self = cfg_.self_sig ? (flags_[nd.gid] & kFlagSig) : 0;
    const int cross = cfg_.cross && (cross_flags(nd) & kFlagDSig) ? 1 : 0;
    return kCtxSetA + ((comp_class(nd.comp) * 8 + level_class(nd.level)) * 2 + self) * 2 + cross;
  }
  int ctx_set_b(const Node& nd) const {
    int cnt = 0;
    if (cfg_.child_count) {
      const Node c0 = child(nd, 0);
      for (int s = 0; s < 4; ++s) cnt += flags_[c0.gid + s] & kFlagSig;
      cnt = std::min(cnt, 2);
    }
    const int cross = cfg_.cross_set_b && (cross_flags(nd) & kFlagLSig) ? 1 : 0;
    return kCtxSetB + ((comp_class(nd.comp) * 8 + level_class(nd.level)) * 3 + cnt) * 2 + cross;
  }

  ContextConfig cfg_;
  uint32_t e0_ = 0;
  int levels_ = 0, comps_ = 0;
  uint64_t per_comp_ = 0;
  std::vector<uint64_t> level_offset_;
  std::vector<uint8_t> flags_;
  std::vector<Node> lip_, lis_;
  std::vector<SigEntry> lsp_;
  std::vector<Ctx> probs_;
  int n_ = 0;
  Phase phase_ = kLip;
  size_t i_ = 0, w_ = 0, lsp_old_ = 0;
  int sub_ = 0;
  int max_level_ = 0;
};

}  // namespace zt
}  // namespace nmc
