// Checks of the global MAPS parameterization (Guskov et al., "Normal
// Meshes", SIGGRAPH 2000, §3, stages 1–2): coordinates in range, no input
// triangle inverted in the parameter domain (triangles spread over several
// base faces are checked in a chart where those faces lie flat side by side),
// curves of different base edges do not cross, topology kept.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "maps_geometry.h"
#include "maps_orient.h"
#include "param_check.h"

namespace nmc {
namespace {

using maps::BaseCharts;
using maps::P2;

int euler_characteristic(const TriMesh& m) {
  // Distinct undirected edges: sorted keys, not a std::set (base flips
  // check the input once per score).
  std::vector<uint64_t> edges;
  edges.reserve(3 * m.faces.size());
  for (const Face& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const auto e = std::minmax(f[k], f[(k + 1) % 3]);
      edges.push_back((uint64_t(e.first) << 32) | e.second);
    }
  std::sort(edges.begin(), edges.end());
  const size_t E = size_t(std::unique(edges.begin(), edges.end()) - edges.begin());
  std::vector<char> used(m.points.size(), 0);
  for (const Face& f : m.faces)
    for (uint32_t v : f) used[v] = 1;
  const int V = int(std::count(used.begin(), used.end(), 1));
  return V - int(E) + int(m.faces.size());
}

// Position of a curve point on the boundary of input face f, as a perimeter
// parameter in [0, 3): corner k is k, edge (k, k+1) covers (k, k+1).
bool perimeter(const Face& F, const BaseDomain::CurvePoint& w, double& s) {
  for (int k = 0; k < 3; ++k) {
    const uint32_t p = F[k], q = F[(k + 1) % 3];
    if (w.u == w.v || w.t == 0 || w.t == 1) {
      const uint32_t at = (w.u == w.v || w.t == 0) ? w.u : w.v;
      if (p == at) {
        s = k;
        return true;
      }
      continue;
    }
    if (w.u == p && w.v == q) {
      s = k + w.t;
      return true;
    }
    if (w.u == q && w.v == p) {
      s = k + (1 - w.t);
      return true;
    }
  }
  return false;
}

bool strictly_between(double x, double lo, double hi) {  // on the circle [0, 3), from lo to hi
  if (lo < hi) return lo < x && x < hi;
  return x > lo || x < hi;
}

}  // namespace

ParamCheck check_parameterization(const TriMesh& input, const BaseDomain& d) {
  return check_parameterization(input, d, true);
}

ParamCheck check_parameterization(const TriMesh& input, const BaseDomain& d, bool euler) {
  ParamCheck r;
  const TriMesh& base = d.base;
  if (euler) {
    r.base_euler = euler_characteristic(base);
    r.input_euler = euler_characteristic(input);
  }

  const size_t nbf = base.faces.size();
  for (size_t v = 0; v < input.points.size(); ++v) {
    const BaryPoint& p = v < d.input_param.size() ? d.input_param[v] : BaryPoint{uint32_t(nbf), {}};
    bool bad = p.face >= nbf;
    double s = 0;
    for (double b : p.b) {
      bad |= !(b >= -1e-9 && b <= 1 + 1e-9);
      s += b;
    }
    bad |= !(std::abs(s - 1) <= 1e-9);
    r.vertices_outside += bad;
  }
  if (r.vertices_outside) return r;

  // Flips, in the face, edge or vertex chart that holds the three parameters.
  BaseCharts charts(base);
  const maps::HalfEdges& bhe = charts.halfedges();
  auto pos = [&](uint32_t v) { return base.points[v]; };
  // Base rings, walked and measured once each.
  std::vector<maps::LevelRing> rings(base.points.size());
  std::vector<char> ring_state(base.points.size(), 0);  // 0 not walked, 1 closed, 2 unknown
  auto ring = [&](uint32_t c) -> maps::LevelRing* {
    if (!ring_state[c]) {
      std::vector<uint32_t>& out = rings[c].nb;
      const uint32_t start = bhe.out[c];
      uint32_t h = start;
      if (start != maps::HalfEdges::kNone) do {
          out.push_back(bhe.to(h));
          h = bhe.ccw(h);
        } while (h != maps::HalfEdges::kNone && h != start && out.size() <= base.faces.size());
      ring_state[c] = start != maps::HalfEdges::kNone && h == start ? 1 : 2;
    }
    return ring_state[c] == 1 ? &rings[c] : nullptr;
  };
  for (const Face& t : input.faces) {
    const BaryPoint* P[3] = {&d.input_param[t[0]], &d.input_param[t[1]], &d.input_param[t[2]]};
    P2 z[3];
    bool ok = true;
    int oriented = 0;  // decided by orientation_in_level
    if (P[0]->face == P[1]->face && P[1]->face == P[2]->face) {
      for (int i = 0; i < 3; ++i) z[i] = BaseCharts::face_chart(*P[i]);
    } else {
      // The charts the simplification refused flips in (maps_orient.h).
      maps::TriplePoint T[3];
      for (int i = 0; i < 3; ++i) {
        const Face& F = base.faces[P[i]->face];
        T[i].tri = {F[0], F[1], F[2]};
        T[i].b = {P[i]->b[0], P[i]->b[1], P[i]->b[2]};
        for (int k = 0; k < 3; ++k)
          if (P[i]->b[k] == 1) T[i].tri = {F[k], F[k], F[k]}, T[i].b = {1, 0, 0};  // a base vertex
      }
      const int o = maps::orientation_in_level(T, pos, ring);
      if (o != 0) {
        oriented = o;
      } else {  // input triangle larger than a base 1-ring: unfold a strip of faces
        std::vector<uint32_t> fs = {P[0]->face, P[1]->face, P[2]->face};
        std::sort(fs.begin(), fs.end());
        fs.erase(std::unique(fs.begin(), fs.end()), fs.end());
        maps::Unfolding unfolding;
        unfolding.build(base, charts.halfedges(), fs[0], 0, 1.0, fs, 8);
        ok = true;
        for (int j = 0; j < 3 && ok; ++j) ok = unfolding.map(*P[j], z[j]);
      }
    }
    static const bool debug = std::getenv("NMC_PARAM_DEBUG") != nullptr;
    if (oriented) {
      if (oriented < 0) {
        ++r.flipped_triangles;
        if (debug) std::fprintf(stderr, "tri %u %u %u: flipped in a level chart, faces %u %u %u\n", t[0], t[1], t[2],
                                P[0]->face, P[1]->face, P[2]->face);
      }
      continue;
    }
    if (debug && (!ok || maps::orient2(z[0], z[1], z[2]) < 0)) {
      std::fprintf(stderr, "tri %u %u %u: %s faces", t[0], t[1], t[2], ok ? "flipped" : "unchecked");
      for (int i = 0; i < 3; ++i) {
        const BaryPoint& q = *P[i];
        const Face& F = base.faces[q.face];
        std::fprintf(stderr, " [f%u (%u %u %u) %.3g %.3g %.3g -> %.4g %.4g]", q.face, F[0], F[1], F[2], q.b[0], q.b[1],
                     q.b[2], z[i].x, z[i].y);
      }
      std::fprintf(stderr, " area %.3g\n", ok ? maps::orient2(z[0], z[1], z[2]) : 0.0);
    }
    if (!ok) {
      ++r.unchecked_triangles;
      continue;
    }
    const double area = maps::orient2(z[0], z[1], z[2]);
    if (std::abs(area) <= 1e-14) ++r.degenerate_triangles;
    else if (area < 0) ++r.flipped_triangles;
  }

  // Crossings: chords of different curves inside one input triangle whose
  // ends interleave (or touch away from a shared base vertex).
  struct Chord {
    size_t curve;
    double s, e;
    bool s_end, e_end;  // at a curve end (base vertex)
  };
  std::map<uint32_t, std::vector<Chord>> by_face;
  for (size_t ci = 0; ci < d.curves.size(); ++ci) {
    const BaseDomain::Curve& c = d.curves[ci];
    for (size_t i = 0; i + 1 < c.where.size() && i < c.faces.size(); ++i) {
      const Face& F = input.faces[c.faces[i]];
      Chord ch{ci, 0, 0, i == 0, i + 2 == c.where.size()};
      if (!perimeter(F, c.where[i], ch.s) || !perimeter(F, c.where[i + 1], ch.e)) continue;
      if (ch.s == ch.e) continue;  // passes through a vertex of this triangle
      by_face[c.faces[i]].push_back(ch);
    }
  }
  for (const auto& kv : by_face) {
    const std::vector<Chord>& chords = kv.second;
    for (size_t i = 0; i < chords.size(); ++i)
      for (size_t j = i + 1; j < chords.size(); ++j) {
        const Chord &x = chords[i], &y = chords[j];
        if (x.curve == y.curve) continue;
        // Touching ends: allowed only where both curves end at one base vertex.
        bool touch = false;
        const double xs[2] = {x.s, x.e}, ys[2] = {y.s, y.e};
        const bool xe[2] = {x.s_end, x.e_end}, ye[2] = {y.s_end, y.e_end};
        for (int a = 0; a < 2; ++a)
          for (int b = 0; b < 2; ++b)
            if (xs[a] == ys[b] && !(xe[a] && ye[b])) touch = true;
        const bool in1 = strictly_between(y.s, x.s, x.e), in2 = strictly_between(y.e, x.s, x.e);
        const bool out1 = strictly_between(y.s, x.e, x.s), out2 = strictly_between(y.e, x.e, x.s);
        if (touch || (in1 && out2) || (in2 && out1)) {
          ++r.crossing_curves;
          if (std::getenv("NMC_PARAM_DEBUG")) {
            const Face& F = input.faces[kv.first];
            std::fprintf(stderr, "crossing in input face %u (%u %u %u): curve %u-%u chord %.4g..%.4g, curve %u-%u chord %.4g..%.4g%s\n",
                         kv.first, F[0], F[1], F[2], d.curves[x.curve].a, d.curves[x.curve].c, x.s, x.e,
                         d.curves[y.curve].a, d.curves[y.curve].c, y.s, y.e, touch ? " (touch)" : "");
            for (uint32_t v : F) {
              const BaryPoint& q = d.input_param[v];
              const Face& B = base.faces[q.face];
              std::fprintf(stderr, "   v%u: f%u (%u %u %u) %.4g %.4g %.4g\n", v, q.face, B[0], B[1], B[2], q.b[0], q.b[1], q.b[2]);
            }
          }
        }
      }
  }

  // Base faces against their patches, and their shape.
  std::vector<Vec3> patch_normal(nbf);
  for (const Face& t : input.faces) {
    const uint32_t f = d.input_param[t[0]].face;
    if (d.input_param[t[1]].face != f || d.input_param[t[2]].face != f) continue;
    patch_normal[f] += cross(input.points[t[1]] - input.points[t[0]], input.points[t[2]] - input.points[t[0]]);
  }
  r.min_base_quality = nbf ? 1.0 : 0.0;
  for (size_t f = 0; f < nbf; ++f) {
    const Face& F = base.faces[f];
    const Vec3 n = cross(base.points[F[1]] - base.points[F[0]], base.points[F[2]] - base.points[F[0]]);
    if (squared_norm(patch_normal[f]) > 0 && dot(n, patch_normal[f]) < 0) ++r.base_flipped_faces;
    r.min_base_quality =
        std::min(r.min_base_quality, maps::triangle_quality(base.points[F[0]], base.points[F[1]], base.points[F[2]]));
  }
  return r;
}

}  // namespace nmc
