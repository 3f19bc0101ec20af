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

// Context-model switches. The defaults are the normative model; the others exist only
// to measure what each context feature is worth (tests/test_zerotree.cpp [.bench]).
struct ContextConfig {
  bool component = true;          // normal vs tangential
  int level_cap = 0;              // levels ≥ cap share contexts (0..7; 0: no level context)
  bool parent = false;            // significance bits: parent significant
  bool siblings = true;           // significance bits: significant siblings (0..3)
  bool self_sig = true;           // set A: the node itself significant
  bool child_count = true;        // set B: significant children (0, 1, ≥2)
  bool sign_parent = true;        // sign: parent's sign (none / + / −)
  bool sign_siblings = false;     // sign: signs of significant siblings (none / more + / more −)
  bool forced_last_child = true;  // 4th leaf child implied significant (no symbol)
  bool reset_per_plane = false;   // reset all probabilities at every chunk
};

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

// Context table layout (indices into probs).
constexpr int kCtxSig = 0;                  // 2 kinds × 2 comp × 8 level × 2 parent × 4 siblings
constexpr int kCtxSign = kCtxSig + 256;     // 2 comp × 3 parent state × 3 sibling state
constexpr int kCtxRefine = kCtxSign + 18;   // 2 comp
constexpr int kCtxSetA = kCtxRefine + 4;    // 2 comp × 8 level × 2 self
constexpr int kCtxSetB = kCtxSetA + 32;     // 2 comp × 8 level × 3 children
constexpr int kNumContexts = kCtxSetB + 48;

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

  void reset_contexts() { probs_.assign(kNumContexts, 2048); }

  // Moves to the next (lower) plane; precondition: phase() == kPlaneDone.
  void next_plane() {
    --n_;
    lsp_old_ = lsp_.size();
    phase_ = kLip;
    i_ = w_ = 0;
    sub_ = 0;
    if (cfg_.reset_per_plane) reset_contexts();
  }

  // Runs the current plane until it is complete (true) or the coder has no symbol
  // (false). Coder::code(Kind, gid, uint16_t& prob, int& bit) -> bool.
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
            if (!c.code(kSigLip, nd.gid, probs_[ctx_sig(kSigLip, nd)], bit)) return false;
            if (!bit) {
              lip_[w_++] = nd;
              ++i_;
              break;
            }
            sub_ = 1;
          }
          int neg;
          if (!c.code(kSign, nd.gid, probs_[ctx_sign(nd)], neg)) return false;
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
              if (!c.code(kSetA, nd.gid, probs_[ctx_set_a(nd)], bit)) return false;
              if (!bit) {
                lis_[w_++] = nd;
                ++i_;
                break;
              }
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
                } else if (!c.code(kSigChild, ch.gid, probs_[ctx_sig(kSigChild, ch)], bit)) {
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
                if (!c.code(kSign, ch.gid, probs_[ctx_sign(ch)], neg)) return false;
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
          if (!c.code(kSetB, nd.gid, probs_[ctx_set_b(nd)], bit)) return false;
          if (!bit) {
            lis_[w_++] = nd;
            ++i_;
            break;
          }
          for (int k = 0; k < 4; ++k) lis_.push_back(child(nd, k));
          ++i_;
          break;
        }
        case kRefinePhase: {
          // Tight loop: the most frequent symbols at high rates.
          const uint32_t bitmask = 1u << n_;
          uint16_t* const probs = probs_.data() + kCtxRefine;
          for (; i_ < lsp_old_; ++i_) {
            SigEntry& s = lsp_[i_];
            int bit;
            if (!c.code(kRefine, s.gid, probs[comp_class(s.comp)], bit)) return false;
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
    flags_[nd.gid] = static_cast<uint8_t>(kFlagSig | (neg ? kFlagNeg : 0));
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
    return kCtxSig + ((((k * 2 + comp_class(nd.comp)) * 8 + level_class(nd.level)) * 2 + par) * 4 + sib);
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
    return kCtxSign + (comp_class(nd.comp) * 3 + ps) * 3 + ss;
  }

  int ctx_set_a(const Node& nd) const {
    const int self = cfg_.self_sig ? (flags_[nd.gid] & kFlagSig) : 0;
    return kCtxSetA + (comp_class(nd.comp) * 8 + level_class(nd.level)) * 2 + self;
  }
  int ctx_set_b(const Node& nd) const {
    int cnt = 0;
    if (cfg_.child_count) {
      const Node c0 = child(nd, 0);
      for (int s = 0; s < 4; ++s) cnt += flags_[c0.gid + s] & kFlagSig;
      cnt = std::min(cnt, 2);
    }
    return kCtxSetB + (comp_class(nd.comp) * 8 + level_class(nd.level)) * 3 + cnt;
  }

  ContextConfig cfg_;
  uint32_t e0_ = 0;
  int levels_ = 0, comps_ = 0;
  uint64_t per_comp_ = 0;
  std::vector<uint64_t> level_offset_;
  std::vector<uint8_t> flags_;
  std::vector<Node> lip_, lis_;
  std::vector<SigEntry> lsp_;
  std::vector<uint16_t> probs_;
  int n_ = 0;
  Phase phase_ = kLip;
  size_t i_ = 0, w_ = 0, lsp_old_ = 0;
  int sub_ = 0;
  int max_level_ = 0;
};

}  // namespace zt
}  // namespace nmc
