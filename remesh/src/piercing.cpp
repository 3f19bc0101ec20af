// Piercing (Guskov et al., "Normal Meshes", SIGGRAPH 2000, §3 stage 6; design
// algorithm.md §7). For the new vertex on level-j edge {a, c}: the line
// s + t·n (t of either sign) is intersected with every input piece inside the
// two level-j faces beside the edge — the region R of the parameter domain
// they cover, each a straight triangle in its base face's chart — found
// through the patch grids of that base face and its neighbours. Of several
// hits the one whose parameter is nearest the parametric midpoint u(v) wins;
// it is accepted if |u(q) − u(v)| < κ·|u(a) − u(v)|.
#include "piercing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace nmc::detail {
namespace {

constexpr double kBaryTol = 1e-10;   // line-triangle test, relative to the piece
constexpr double kInsideTol = 1e-9;  // hit inside the level face, in chart units

// The affine map from f's chart to the local (reference) coordinates of g,
// f == g or a neighbour: g's corners as seen in f's chart.
struct ChartMap {
  Vec2 c[3];
  bool identity = true;
  Vec2 to_local(const Vec2& x) const {
    if (identity) return x;
    double b[3];
    barycentric2(x, c[0], c[1], c[2], b);
    const auto& R = reference_corners();
    return R[0] * b[0] + R[1] * b[1] + R[2] * b[2];
  }
  Vec2 from_local(const Vec2& x) const {
    if (identity) return x;
    const auto& R = reference_corners();
    double b[3];
    barycentric2(x, R[0], R[1], R[2], b);
    return c[0] * b[0] + c[1] * b[1] + c[2] * b[2];
  }
};

ChartMap chart_map(const BaseCharts& ch, uint32_t f, uint32_t g) {
  ChartMap m;
  if (f == g) return m;
  m.identity = false;
  for (int i = 0; i < 3; ++i) {
    BaryPoint unit{g, {0, 0, 0}};
    unit.b[i] = 1;
    m.c[i] = *ch.to_chart(f, unit);
  }
  return m;
}

// Line s + t·d against triangle (v0, v1, v2): barycentrics and t (Möller–Trumbore, no t bound).
// The degeneracy test (two square roots) comes after the barycentric ones,
// which reject most pieces; a degenerate piece fails it whatever u and v are,
// so the answer is the same.
bool line_triangle(const Vec3& s, const Vec3& d, const Vec3& v0, const Vec3& v1, const Vec3& v2, double bary[3],
                   double* t) {
  Vec3 e1 = v1 - v0, e2 = v2 - v0;
  Vec3 p = cross(d, e2);
  double det = dot(e1, p);
  double inv = 1.0 / det;
  Vec3 tv = s - v0;
  double u = dot(tv, p) * inv;
  if (u < -kBaryTol || u > 1 + kBaryTol) return false;
  Vec3 q = cross(tv, e1);
  double v = dot(d, q) * inv;
  if (v < -kBaryTol || u + v > 1 + kBaryTol) return false;
  double scale = norm(e1) * norm(e2);
  if (!(std::fabs(det) > 1e-14 * scale) || scale == 0) return false;
  *t = dot(e2, q) * inv;
  bary[0] = 1 - u - v;
  bary[1] = u;
  bary[2] = v;
  return true;
}

}  // namespace

double closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, double bary[3]) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  auto set = [&](double u, double v, double w) {
    bary[0] = u, bary[1] = v, bary[2] = w;
    return squared_norm(a * u + b * v + c * w - p);
  };
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return set(1, 0, 0);
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return set(0, 1, 0);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return set(1 - v, v, 0);
  }
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return set(0, 0, 1);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return set(1 - w, 0, w);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return set(0, 1 - w, w);
  }
  const double den = va + vb + vc;
  if (!(den > 0)) return set(1, 0, 0);
  const double v = vb / den, w = vc / den;
  return set(1 - v - w, v, w);
}

namespace {

bool inside(const Vec2& x, const Vec2 t[3]) {
  double area = signed_area2(t[0], t[1], t[2]);
  if (!(area > 0)) return false;
  double b[3];
  barycentric2(x, t[0], t[1], t[2], b);
  // Tolerance in chart units: scale barycentric slack by the face size.
  double h = std::sqrt(area);
  double tol = kInsideTol / std::max(h, 1e-12);
  return b[0] >= -tol && b[1] >= -tol && b[2] >= -tol;
}

// How far outside triangle t (chart units) inside() may accept a point: its
// barycentric tolerance times the largest altitude, at most the diameter.
double inside_slack(const Vec2 t[3]) {
  const double area = signed_area2(t[0], t[1], t[2]);
  if (!(area > 0)) return 0;  // inside() accepts nothing
  const double tol = kInsideTol / std::max(std::sqrt(area), 1e-12);
  const double diam = std::max({norm2(t[1] - t[0]), norm2(t[2] - t[1]), norm2(t[0] - t[2])});
  return tol * diam;
}

BaryPoint local_to_bary(uint32_t g, const Vec2& uv) {
  const auto& R = reference_corners();
  double b[3];
  barycentric2(uv, R[0], R[1], R[2], b);
  return normalized(BaryPoint{g, {b[0], b[1], b[2]}});
}

}  // namespace

Vec2 chart_point(const BaseCharts& ch, uint32_t f, const BaryPoint& p) {
  auto uv = ch.to_chart(f, p);
  if (!uv) throw std::logic_error("normal remesh: parameter point outside its chart");
  return *uv;
}

PierceResult pierce_edge(const PierceContext& ctx, uint32_t e, double kappa, bool closest_midpoint) {
  const Level& L = *ctx.level;
  const BaseCharts& ch = *ctx.charts;
  const auto& P = *ctx.params;
  PierceResult r;
  r.s = butterfly_predict(L, *ctx.points, e);
  r.n = edge_normal(L, *ctx.points, e);
  const uint32_t a = L.edges[e].a, c = L.edges[e].c;
  const uint32_t side_face[2] = {L.edge_faces[e][0], L.edge_faces[e][1]};
  const uint32_t base_face[2] = {side_face[0] >> (2 * ctx.j), side_face[1] >> (2 * ctx.j)};
  const uint32_t Fl = base_face[0];

  // Parametric midpoint, in the left face's chart.
  Vec2 ua = chart_point(ch, Fl, P[a]), uc = chart_point(ch, Fl, P[c]);
  Vec2 uv = (ua + uc) * 0.5;
  auto mid = ch.from_chart(Fl, uv, 1e-7);
  if (!mid) throw std::logic_error("normal remesh: edge midpoint outside its chart");
  r.mid_param = *mid;
  r.mid = surface_point(*ctx.overlay, r.mid_param).point;
  const double radius = norm2(ua - uv);

  const Vec3 m3 = ((*ctx.points)[a] + (*ctx.points)[c]) * 0.5;
  double near_d = INFINITY;
  // Of equally near hits the first in (side, chart, piece) order wins.
  double best = INFINITY;
  std::array<uint32_t, 3> best_at = {0, 0, 0};
  for (int side = 0; side < 2; ++side) {
    const uint32_t F = base_face[side];
    const Face& lf = L.faces[side_face[side]];
    Vec2 tri[3];
    for (int k = 0; k < 3; ++k) tri[k] = chart_point(ch, F, P[lf[k]]);
    const uint32_t gs[4] = {F, ch.neighbor(F, 0), ch.neighbor(F, 1), ch.neighbor(F, 2)};
    for (int gi = 0; gi < 4; ++gi) {
      const uint32_t g = gs[gi];
      bool dup = false;
      for (int k = 0; k < gi; ++k) dup |= gs[k] == g;
      if (dup) continue;
      ChartMap m = chart_map(ch, F, g);
      Vec2 lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
      for (const Vec2& t : tri) {
        Vec2 x = m.to_local(t);
        lo = Vec2(std::min(lo.x, x.x), std::min(lo.y, x.y));
        hi = Vec2(std::max(hi.x, x.x), std::max(hi.y, x.y));
      }
      if (hi.x < 0 || lo.x > 1 || hi.y < 0 || lo.y > reference_corners()[2].y) continue;
      const Patch& pa = ctx.overlay->patches[g];
      // A piece whose uv box misses [lo, hi] by more than `slack` cannot hold
      // a point that inside() accepts (the grid cells only bound it to a
      // cell): skipped before the 3D tests. The chart maps between a face and
      // its flaps are isometries, so inside()'s tolerance (barycentric tol
      // times at most the triangle's diameter) carries over; the margin on
      // top is far above it and the pieces' own barycentric slack.
      const double slack = 1e-6 + 4 * inside_slack(tri);
      const Vec2 lo_s(lo.x - slack, lo.y - slack), hi_s(hi.x + slack, hi.y + slack);
      for_pieces_in_box(pa, lo, hi, [&](uint32_t t) {
        const auto& T = pa.tris[t];
        {
          const Vec2 &u0 = pa.uv[T[0]], &u1 = pa.uv[T[1]], &u2 = pa.uv[T[2]];
          if (std::min({u0.x, u1.x, u2.x}) > hi_s.x || std::max({u0.x, u1.x, u2.x}) < lo_s.x ||
              std::min({u0.y, u1.y, u2.y}) > hi_s.y || std::max({u0.y, u1.y, u2.y}) < lo_s.y)
            return;
        }
        double b[3], tt;
        if (closest_midpoint) {
          double nb[3];
          const double d2 = closest_on_triangle(m3, pa.pos[T[0]], pa.pos[T[1]], pa.pos[T[2]], nb);
          if (d2 < near_d) {
            const Vec2 local = pa.uv[T[0]] * nb[0] + pa.uv[T[1]] * nb[1] + pa.uv[T[2]] * nb[2];
            if (inside(m.from_local(local), tri)) {
              const BaryPoint bp = local_to_bary(g, local);
              auto ql = ch.to_chart(Fl, bp);
              if (ql && ch.to_chart(base_face[1], bp)) {
                near_d = d2;
                r.near_found = true;
                r.near = pa.pos[T[0]] * nb[0] + pa.pos[T[1]] * nb[1] + pa.pos[T[2]] * nb[2];
                r.near_param = bp;
                r.near_ratio = radius > 0 ? norm2(*ql - uv) / radius : INFINITY;
              }
            }
          }
        }
        if (!line_triangle(r.s, r.n, pa.pos[T[0]], pa.pos[T[1]], pa.pos[T[2]], b, &tt)) return;
        Vec2 local = pa.uv[T[0]] * b[0] + pa.uv[T[1]] * b[1] + pa.uv[T[2]] * b[2];
        if (!inside(m.from_local(local), tri)) return;
        BaryPoint bp = local_to_bary(g, local);
        // The vertex must be placeable in the charts of both faces beside the edge.
        auto ql = ch.to_chart(Fl, bp);
        if (!ql || !ch.to_chart(base_face[1], bp)) return;
        const double d = norm2(*ql - uv);
        const std::array<uint32_t, 3> at = {uint32_t(side), uint32_t(gi), t};
        if (d < best || (d == best && at < best_at)) {
          best = d;
          best_at = at;
          r.hit = true;
          r.q = r.s + r.n * tt;
          r.q_param = bp;
        }
      });
    }
  }
  if (r.hit) {
    r.q_offset = dot(r.q - r.s, r.n);
    r.aperture_ratio = radius > 0 ? best / radius : INFINITY;
    r.accepted = kappa >= 1 || r.aperture_ratio < kappa;
  }
  return r;
}

}  // namespace nmc::detail
