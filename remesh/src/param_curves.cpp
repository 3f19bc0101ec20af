// Stage 2 of Guskov et al., "Normal Meshes" (SIGGRAPH 2000, §3): the net of
// curves, the images of the base edges under the MAPS map Π. The curve of
// base edge (a, c) is the set of surface points whose parameter lies on the
// edge. It is traced through the input triangles whose vertices lie on
// different sides of the edge: in the edge chart (the two base faces beside
// the edge unfolded into one rhombus) the side of a vertex in F1 = (a,c,b)
// is +, in F2 = (c,a,d) it is − unless its d-coordinate is 0 (a point on the
// edge counts as +); vertices in other faces around a (or c) get their side
// in the ray chart of a (or c) towards the other end (BaseCharts::ray_chart,
// isometric like the rhombus and the flip check's charts, so neighbouring
// curves see the same geometry and do not cross where those charts agree).
// Crossing points on input edges are computed once per input edge, so
// curves that share a triangle are consistent. Where those charts disagree
// near a (input triangles spread over several base faces around it), the
// side can change more than once around a: each such way out is tried in
// turn, then the walk from c, until one reaches the other end (session 12:
// femur's 6 failed curves at the automatic base, 0 after).
#include <algorithm>

#include "maps_geometry.h"
#include "param_check.h"

namespace nmc {
namespace {

using maps::BaseCharts;
using maps::HalfEdges;
using maps::P2;

enum class Chart { kRhombus, kA, kC, kUnfold, kNone };

struct EdgeTracer {
  EdgeTracer(const TriMesh& i, const BaseDomain& dd, const HalfEdges& h, BaseCharts& ch)
      : input(i), d(dd), ihe(h), charts(ch) {}
  const TriMesh& input;
  const BaseDomain& d;
  const HalfEdges& ihe;
  BaseCharts& charts;
  uint32_t a = 0, c = 0, F1 = 0, F2 = 0;
  int ib = 0, id = 0;  // corner of b in F1, of d in F2
  double hb = 1, hd = 1;  // heights of b and d in the rhombus chart
  maps::Unfolding unfolding;
  bool unfolded = false;

  bool setup(uint32_t a_, uint32_t c_) {
    a = a_, c = c_;
    unfolded = false;
    const HalfEdges& bhe = charts.halfedges();
    const uint32_t h = bhe.find(a, c);
    if (h == HalfEdges::kNone || bhe.opp[h] == HalfEdges::kNone) return false;
    F1 = HalfEdges::face(h);
    F2 = HalfEdges::face(bhe.opp[h]);
    ib = int((h % 3 + 2) % 3);                 // F1 = (a, c, b) from a→c
    id = int((bhe.opp[h] % 3 + 2) % 3);        // F2 = (c, a, d) from c→a
    // Heights of b and d over ac relative to |ac|: the rhombus chart is the
    // isometric unfolding, as in check_parameterization.
    const TriMesh& B = charts.base();
    const Vec3 ac = B.points[c] - B.points[a];
    const double l2 = squared_norm(ac);
    const uint32_t vb = B.faces[F1][ib], vd = B.faces[F2][id];
    hb = l2 > 0 ? norm(cross(ac, B.points[vb] - B.points[a])) / l2 : 1.0;
    hd = l2 > 0 ? norm(cross(ac, B.points[vd] - B.points[a])) / l2 : 1.0;
    if (!(hb > 0)) hb = 1.0;
    if (!(hd > 0)) hd = 1.0;
    return true;
  }

  // Which chart holds p: the rhombus when p lies in F1 or F2 (then q is p
  // written in that face), else the star of a, else the star of c.
  Chart locate(uint32_t p, BaryPoint& q) {
    const BaryPoint& in = d.input_param[p];
    if (charts.reexpress(in, F1, q) || charts.reexpress(in, F2, q)) return Chart::kRhombus;
    if (charts.in_star(a, in, q)) return Chart::kA;
    if (charts.in_star(c, in, q)) return Chart::kC;
    // Far from the edge (input triangles larger than a base 1-ring): the
    // faces around the diamond unfolded isometrically.
    if (!unfolded) {
      unfolded = true;
      const TriMesh& B = charts.base();
      const double l = norm(B.points[c] - B.points[a]);
      unfolding.build(B, charts.halfedges(), F1, (ib + 1) % 3, l > 0 ? 1.0 / l : 1.0, {}, 4);
    }
    P2 z;
    if (unfolding.map(in, z)) return Chart::kUnfold;
    return Chart::kNone;
  }
  Chart home(uint32_t p) {
    BaryPoint q;
    return locate(p, q);
  }
  // Signed distance-like value of p in a chart (+ on F1's side).
  double value(uint32_t p, Chart ch) {
    BaryPoint q;
    P2 z;
    switch (ch) {
      case Chart::kRhombus:
        if (locate(p, q) != Chart::kRhombus) return 0;
        return q.face == F1 ? q.b[ib] * hb : -q.b[id] * hd;
      case Chart::kA:  // c on a's +x axis: + on F1's side is +y
        if (!charts.ray_chart(a, c, d.input_param[p], z)) return 0;
        return z.y;
      case Chart::kC:  // a on c's +x axis: F1 is clockwise from a, −y
        if (!charts.ray_chart(c, a, d.input_param[p], z)) return 0;
        return -z.y;
      case Chart::kUnfold:
        if (!unfolding.map(d.input_param[p], z)) return 0;
        return z.y;
      default:
        return 0;
    }
  }
  // +1, -1, or 0 when p has no side (too far from the edge, or a or c itself).
  int side(uint32_t p) {
    if (p == d.base_to_input[a] || p == d.base_to_input[c]) return 0;
    BaryPoint q;
    const Chart ch = locate(p, q);
    if (ch == Chart::kRhombus) return q.face == F2 && q.b[id] > 0 ? -1 : 1;
    if (ch == Chart::kNone) return 0;
    return value(p, ch) >= 0 ? 1 : -1;
  }
  // Where the curve crosses input edge u→v (sides differ): t along u→v.
  double crossing(uint32_t u, uint32_t v) {
    const Chart hu = home(u), hv = home(v);
    Chart ch = Chart::kNone;
    if (hu == Chart::kUnfold || hv == Chart::kUnfold) ch = Chart::kUnfold;
    else if (hu == Chart::kRhombus && hv == Chart::kRhombus) ch = Chart::kRhombus;
    else if (hu != Chart::kC && hv != Chart::kC && hu != Chart::kNone && hv != Chart::kNone) ch = Chart::kA;
    else if (hu != Chart::kA && hv != Chart::kA && hu != Chart::kNone && hv != Chart::kNone) ch = Chart::kC;
    if (ch == Chart::kNone) return 0.5;
    const double su = value(u, ch), sv = value(v, ch);
    const double den = su - sv;
    if (den == 0) return 0.5;
    return std::clamp(su / den, 0.0, 1.0);
  }

  BaseDomain::CurvePoint point_on(uint32_t h, BaseDomain::Curve& curve) {
    const uint32_t u = ihe.from(h), v = ihe.to(h);
    const double t = crossing(u, v);
    curve.points.push_back(input.points[u] * (1 - t) + input.points[v] * t);
    curve.where.push_back({u, v, t});
    return curve.where.back();
  }

  // Every way out of A where the side changes from − to + going
  // counter-clockwise (the ray towards c; the opposite ray changes from +
  // to −): first those whose two vertices lie in a's star or the rhombus,
  // where the sides come from one chart, then the others. Usually there is
  // one; where the charts disagree near A there are more, and the first may
  // lead the walk back to A or away from the edge.
  void starts(uint32_t A, std::vector<uint32_t>& out) {
    out.clear();
    const uint32_t h0 = ihe.out[A];
    for (int pass = 0; pass < 2; ++pass) {
      uint32_t h = h0;
      size_t guard = 0;
      do {
        const uint32_t p = ihe.to(h), q = ihe.to(HalfEdges::next(h));
        const bool near = home(p) != Chart::kUnfold && home(p) != Chart::kC && home(q) != Chart::kUnfold &&
                          home(q) != Chart::kC;
        if (near == (pass == 0) && side(p) == -1 && side(q) == 1) out.push_back(h);
        h = ihe.ccw(h);
      } while (h != HalfEdges::kNone && h != h0 && ++guard < ihe.opp.size());
    }
  }

  bool trace(BaseDomain::Curve& curve) {
    const uint32_t A = d.base_to_input[a], C = d.base_to_input[c];
    std::vector<uint32_t> from;
    starts(A, from);
    if (from.empty()) {
      curve.points.assign(1, input.points[A]);
      curve.where.assign(1, {A, A, 0});
      curve.faces.clear();
      const uint32_t hc = ihe.find(A, C);
      if (hc == HalfEdges::kNone) return false;
      curve.points.push_back(input.points[C]);
      curve.where.push_back({C, C, 0});
      curve.faces.push_back(HalfEdges::face(hc));
      return true;
    }
    // The first start that reaches C.
    for (uint32_t start : from)
      if (walk(start, curve)) return true;
    return false;
  }

  // The walk from A out through the triangle of half-edge `start` (A→p)
  // across the input triangles the curve crosses, until C.
  bool walk(uint32_t start, BaseDomain::Curve& curve) {
    const uint32_t A = d.base_to_input[a], C = d.base_to_input[c];
    curve.points.assign(1, input.points[A]);
    curve.where.assign(1, {A, A, 0});
    curve.faces.clear();
    uint32_t e = HalfEdges::next(start);  // p→q
    curve.faces.push_back(HalfEdges::face(start));
    point_on(e, curve);
    for (size_t steps = 0; steps <= input.faces.size(); ++steps) {
      const uint32_t o = ihe.opp[e];
      if (o == HalfEdges::kNone) return false;
      const uint32_t g = HalfEdges::face(o);
      const uint32_t q = ihe.from(o), r = ihe.to(HalfEdges::next(o));
      curve.faces.push_back(g);
      if (r == C) {
        curve.points.push_back(input.points[C]);
        curve.where.push_back({C, C, 0});
        return true;
      }
      const int sr = side(r);
      if (sr == 0) return false;
      // Triangle (q, p, r): the sign changes on p→r if r is on q's side.
      e = sr == side(q) ? HalfEdges::next(o) : HalfEdges::prev(o);
      point_on(e, curve);
    }
    return false;
  }
};

}  // namespace

void compute_curves(const TriMesh& input, BaseDomain& d) { compute_curves(input, HalfEdges(input), d); }

void compute_curves(const TriMesh& input, const HalfEdges& ihe, BaseDomain& d) {
  d.curves.clear();
  d.curve_failures = 0;
  BaseCharts charts(d.base);
  const HalfEdges& bhe = charts.halfedges();
  EdgeTracer tracer(input, d, ihe, charts);
  for (uint32_t h = 0; h < bhe.opp.size(); ++h) {
    const uint32_t a = bhe.from(h), c = bhe.to(h);
    if (a > c) continue;
    BaseDomain::Curve curve;
    curve.a = a;
    curve.c = c;
    bool traced = tracer.setup(a, c) && tracer.trace(curve);
    if (!traced && tracer.setup(c, a) && tracer.trace(curve)) {
      // Traced from the other end (the charts near c agree where those near
      // a did not): the same curve, reversed.
      std::reverse(curve.points.begin(), curve.points.end());
      std::reverse(curve.where.begin(), curve.where.end());
      std::reverse(curve.faces.begin(), curve.faces.end());
      traced = true;
    }
    if (!traced) {
      ++d.curve_failures;
      const uint32_t A = d.base_to_input[a], C = d.base_to_input[c];
      curve.points = {input.points[A], input.points[C]};
      curve.where = {{A, A, 0}, {C, C, 0}};
      curve.faces = {0};
    }
    d.curves.push_back(std::move(curve));
  }
  std::sort(d.curves.begin(), d.curves.end(), [](const BaseDomain::Curve& x, const BaseDomain::Curve& y) {
    return x.a != y.a ? x.a < y.a : x.c < y.c;
  });
}

}  // namespace nmc
