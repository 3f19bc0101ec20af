// Base-mesh connectivity traversal: the cut-border state machine shared by
// encoder and decoder, and the encoder's traversal (spec/02-base-mesh.md §7).
// Edgebreaker family: J. Rossignac, "Edgebreaker", IEEE TVCG 1999; S. Gumhold,
// W. Straßer, "Real time compression of triangle mesh connectivity", SIGGRAPH 1998.
#include "base_connectivity.h"

#include <unordered_map>

namespace nmc {
namespace base_traversal {

Status State::start_component() {
  if (!idle()) return NMC_FAILURE(kCorrupt, "base mesh: a component starts while a loop is open");
  if (uint64_t(next_vertex_) + 3 > vertex_count_)
    return NMC_FAILURE(kCorrupt, "base mesh: a new component needs more than %u vertices", vertex_count_);
  const uint32_t v = next_vertex_;
  next_vertex_ += 3;
  faces_.push_back({v, v + 1, v + 2});
  // Boundary edges v→v+1, v+1→v+2, v+2→v; the gate is v+2→v.
  stack_.push_back(Loop{{v, v + 2}, {v + 1, v}, {v + 2, v + 1}});
  return Status::ok();
}

Status State::apply(Op op, uint32_t s, uint32_t j) {
  if (stack_.empty()) return NMC_FAILURE(kCorrupt, "base mesh: operation %d with no open loop", int(op));
  Loop& cur = stack_.back();
  const size_t n = cur.size();  // ≥ 3 (kept so by every operation)
  const uint32_t a = cur.front().v, b = cur.back().v;
  uint32_t x = 0;
  switch (op) {
    case kC:
      if (next_vertex_ >= vertex_count_)
        return NMC_FAILURE(kCorrupt, "base mesh: more than %u vertices are created", vertex_count_);
      x = next_vertex_++;
      cur.back().opp = a;
      cur.push_back({x, b});
      break;
    case kL:
      if (n < 4) return NMC_FAILURE(kCorrupt, "base mesh: L on a loop of %zu vertices", n);
      x = cur[n - 2].v;
      cur.pop_back();
      cur.back().opp = b;
      break;
    case kR:
      if (n < 4) return NMC_FAILURE(kCorrupt, "base mesh: R on a loop of %zu vertices", n);
      x = cur[1].v;
      cur.pop_front();
      cur.back().opp = a;
      break;
    case kE:
      x = cur[1].v;
      if (cur[n - 2].v != x) return NMC_FAILURE(kCorrupt, "base mesh: E on a loop that does not close");
      cur.pop_back();
      cur.pop_back();
      cur.pop_front();
      if (cur.empty()) stack_.pop_back();
      else if (cur.size() < 3) return NMC_FAILURE(kCorrupt, "base mesh: E leaves a loop of %zu vertices", cur.size());
      break;
    case kS: {
      if (n < 5 || j < 2 || j > n - 3)
        return NMC_FAILURE(kCorrupt, "base mesh: S at %u on a loop of %zu vertices", j, n);
      x = cur[j].v;
      // Loops [l0..lj] (below) and [lj..l(n-1)] (current); copy the shorter.
      if (j + 1 <= n - j) {
        Loop first(cur.begin(), cur.begin() + j + 1);
        first.back().opp = b;
        cur.erase(cur.begin(), cur.begin() + j);
        cur.back().opp = a;
        stack_.insert(stack_.end() - 1, std::move(first));
      } else {
        Loop second(cur.begin() + j, cur.end());
        second.back().opp = a;
        cur.erase(cur.begin() + j + 1, cur.end());
        cur.back().opp = b;
        stack_.push_back(std::move(second));
      }
      break;
    }
    case kM: {
      if (stack_.size() < 2 || s > stack_.size() - 2)
        return NMC_FAILURE(kCorrupt, "base mesh: M with loop %u of %zu", s, stack_.size() - 1);
      const size_t k = stack_.size() - 2 - s;
      const Loop& other = stack_[k];
      if (j >= other.size()) return NMC_FAILURE(kCorrupt, "base mesh: M at %u on a loop of %zu", j, other.size());
      x = other[j].v;
      // [l0..l(n-1)] + [k_j..k_(m-1), k_0..k_(j-1)] + [x].
      cur.back().opp = a;
      cur.insert(cur.end(), other.begin() + j, other.end());
      cur.insert(cur.end(), other.begin(), other.begin() + j);
      cur.push_back({x, b});
      stack_.erase(stack_.begin() + static_cast<std::ptrdiff_t>(k));
      break;
    }
    default:
      return NMC_FAILURE(kCorrupt, "base mesh: unknown operation %d", int(op));
  }
  if (x == a || x == b) return NMC_FAILURE(kCorrupt, "base mesh: operation %d makes a degenerate face", int(op));
  faces_.push_back({a, b, x});
  return Status::ok();
}

namespace {

uint64_t key(uint32_t a, uint32_t b) { return (uint64_t(a) << 32) | b; }

}  // namespace

bool traverse(const std::vector<Face>& faces, uint32_t vertex_count, std::vector<Step>* steps,
              std::vector<uint32_t>* new_to_old, std::vector<Face>* new_faces) {
  constexpr uint32_t kUnset = UINT32_MAX;
  const size_t F = faces.size();
  std::unordered_map<uint64_t, uint32_t> half;  // directed edge → face
  half.reserve(3 * F);
  for (size_t f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) {
      if (faces[f][k] >= vertex_count) return false;
      if (!half.emplace(key(faces[f][k], faces[f][(k + 1) % 3]), uint32_t(f)).second) return false;
    }
  const auto face_of = [&](uint32_t u, uint32_t v) {
    const auto it = half.find(key(u, v));
    return it == half.end() ? kUnset : it->second;
  };
  // The vertex after u in face f.
  const auto after = [&](uint32_t f, uint32_t u) {
    const Face& t = faces[f];
    return t[0] == u ? t[1] : t[1] == u ? t[2] : t[0];
  };
  std::vector<uint8_t> done(F, 0);
  std::vector<uint32_t> old_to_new(vertex_count, kUnset);
  new_to_old->clear();
  steps->clear();
  // Is face g in the gap of the loop corner at position j: the unprocessed faces
  // around its vertex from the twin of its outgoing boundary edge onwards?
  const auto in_gap = [&](const Loop& loop, size_t j, uint32_t g) {
    const uint32_t xo = (*new_to_old)[loop[j].v], qo = (*new_to_old)[loop[(j + 1) % loop.size()].v];
    uint32_t h = face_of(qo, xo);
    for (size_t step = 0; step < F && h != kUnset; ++step) {
      if (h == g) return true;
      if (done[h]) return false;
      h = face_of(after(h, xo), xo);
    }
    return false;
  };

  State st(vertex_count);
  size_t next_face = 0, processed = 0;
  while (processed < F) {
    Step step;
    uint32_t g = kUnset;
    if (st.idle()) {
      while (done[next_face]) ++next_face;
      g = uint32_t(next_face);
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = faces[g][k];
        if (old_to_new[v] != kUnset) return false;
        old_to_new[v] = uint32_t(new_to_old->size());
        new_to_old->push_back(v);
      }
      if (!st.start_component().is_ok()) return false;
      step.start = true;
    } else {
      const Loop& cur = st.current();
      const size_t n = cur.size();
      const uint32_t ao = (*new_to_old)[cur.front().v], bo = (*new_to_old)[cur.back().v];
      g = face_of(ao, bo);
      if (g == kUnset || done[g]) return false;
      const uint32_t xo = after(g, bo);
      if (old_to_new[xo] == kUnset) {
        step.op = kC;
        old_to_new[xo] = uint32_t(new_to_old->size());
        new_to_old->push_back(xo);
      } else {
        const uint32_t x = old_to_new[xo];
        const bool left = cur[n - 2].v == x, right = cur[1].v == x;
        if (left && right) step.op = kE;
        else if (left) step.op = kL;
        else if (right) step.op = kR;
        else {
          bool found = false;
          for (size_t j = 2; j + 2 < n && !found; ++j)
            if (cur[j].v == x && in_gap(cur, j, g)) {
              step.op = kS;
              step.j = uint32_t(j);
              found = true;
            }
          for (uint32_t s = 0; s + 1 < st.loop_count() && !found; ++s) {
            const Loop& other = st.below(s);
            for (size_t j = 0; j < other.size() && !found; ++j)
              if (other[j].v == x && in_gap(other, j, g)) {
                step.op = kM;
                step.s = s;
                step.j = uint32_t(j);
                found = true;
              }
          }
          if (!found) return false;
        }
      }
      if (!st.apply(step.op, step.s, step.j).is_ok()) return false;
    }
    done[g] = 1;
    ++processed;
    steps->push_back(step);
  }
  if (!st.idle() || st.vertices() != vertex_count) return false;
  *new_faces = st.faces();
  return true;
}

}  // namespace base_traversal
}  // namespace nmc
