// The MAPS conformal z^a map of a 1-ring (Lee, Sweldens, Schröder, Cowsar,
// Dobkin, "MAPS", SIGGRAPH 1998, §3.2; algorithm.md §2.2), half-edges of an
// indexed mesh, and the charts of the base domain.
#include <algorithm>

#include "maps_geometry.h"

namespace nmc {
namespace maps {

namespace {

// The largest spoke and the angles' sum, in spoke order. False where a
// spoke has no length (no direction, pitfall 6) or the angles sum to nothing.
bool spoke_extent(const std::vector<double>& theta, const std::vector<double>& radius, double& rmax, double& total) {
  rmax = 0;
  total = 0;
  for (size_t k = 0; k < radius.size(); ++k) {
    if (!(radius[k] > 0)) return false;
    rmax = std::max(rmax, radius[k]);
    total += theta[k];
  }
  return total > 0 && std::isfinite(total);
}

// ring_spokes, then spoke_extent.
bool measure_ring(const Vec3& centre, const std::vector<Vec3>& ring, std::vector<double>& theta,
                  std::vector<double>& radius, double& rmax, double& total) {
  ring_spokes(centre, ring, theta, radius);
  return spoke_extent(theta, radius, rmax, total);
}

}  // namespace

void ring_spokes(const Vec3& centre, const std::vector<Vec3>& ring, std::vector<double>& theta,
                 std::vector<double>& radius) {
  const size_t K = ring.size();
  theta.resize(K);
  radius.resize(K);
  for (size_t k = 0; k < K; ++k) {
    const Vec3 e1 = ring[k] - centre, e2 = ring[(k + 1) % K] - centre;
    radius[k] = norm(e1);
    // atan2 of |e1×e2| and e1·e2: radians, accurate for small and large angles.
    theta[k] = std::atan2(norm(cross(e1, e2)), dot(e1, e2));
  }
}

bool flatten_ring(const Vec3& centre, const std::vector<Vec3>& ring, std::vector<P2>& z,
                  std::vector<double>* scaled_angles, double radius_power) {
  const size_t K = ring.size();
  z.assign(K, P2{});
  if (K < 3) return false;
  static thread_local std::vector<double> theta, radius;
  ring_spokes(centre, ring, theta, radius);
  return flatten_spokes(theta, radius, z, scaled_angles, radius_power);
}

bool flatten_spokes(const std::vector<double>& theta, const std::vector<double>& radius, std::vector<P2>& z,
                    std::vector<double>* scaled_angles, double radius_power) {
  const size_t K = radius.size();
  z.assign(K, P2{});
  if (K < 3) return false;
  double rmax = 0, total = 0;
  if (!spoke_extent(theta, radius, rmax, total)) return false;
  const double a = 2.0 * M_PI / total;
  if (scaled_angles) scaled_angles->resize(K);
  double phi = 0;
  bool ok = true;
  for (size_t k = 0; k < K; ++k) {
    // Radii are normalised before the power: a is large at sharp cones.
    const double r = radius_power == 0 ? 1.0 : std::pow(radius[k] / rmax, a * radius_power);
    z[k] = P2{r * std::cos(phi), r * std::sin(phi)};
    const double s = a * theta[k];
    if (scaled_angles) (*scaled_angles)[k] = s;
    // A scaled angle ≥ π inverts its flat triangle (pitfall 5).
    if (!(s < M_PI - 1e-9)) ok = false;
    phi += s;
  }
  return ok;
}

bool flatten_ring_weighted(const Vec3& centre, const std::vector<Vec3>& ring, const std::vector<double>& g,
                           std::vector<P2>& z) {
  const size_t K = ring.size();
  z.assign(K, P2{});
  if (K < 3 || g.size() != K) return false;
  for (double gk : g)
    if (!(gk > 0)) return false;
  double rmax = 0, total = 0;
  static thread_local std::vector<double> theta, radius;
  if (!measure_ring(centre, ring, theta, radius, rmax, total)) return false;
  // Σ θ_k·exp(λ·g_k) increases with λ: bracket 2π, then bisect (a fixed
  // number of steps, so the result is the same on every run).
  auto sum_at = [&](double lambda) {
    double s = 0;
    for (size_t k = 0; k < K; ++k) s += theta[k] * std::exp(lambda * g[k]);
    return s;
  };
  double lo = 0, hi = 0;
  if (total < 2 * M_PI) {
    hi = 1;
    while (sum_at(hi) < 2 * M_PI)
      if ((hi *= 2) > 1e6) return false;
  } else {
    lo = -1;
    while (sum_at(lo) > 2 * M_PI)
      if ((lo *= 2) < -1e6) return false;
  }
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (sum_at(mid) < 2 * M_PI ? lo : hi) = mid;
  }
  const double lambda = 0.5 * (lo + hi), norm_to_2pi = 2 * M_PI / sum_at(lambda);
  double phi = 0;
  for (size_t k = 0; k < K; ++k) {
    const double r = radius[k] / rmax;
    z[k] = P2{r * std::cos(phi), r * std::sin(phi)};
    const double s = theta[k] * std::exp(lambda * g[k]) * norm_to_2pi;
    if (!(s < M_PI - 1e-9)) return false;  // inverts its flat triangle
    phi += s;
  }
  return true;
}

HalfEdges::HalfEdges(const TriMesh& m) : mesh(&m) {
  // Opposite of u→v: the least half-edge v→u (what a map from (from, to)
  // keeping each key's first half-edge gives), found by a binary search in
  // v's outgoing half-edges sorted by end vertex, not in a hash map of all
  // 3F (compute_curves builds the input's at every base-flip score).
  const size_t nh = 3 * m.faces.size();
  const size_t nv = m.points.size();
  opp.assign(nh, kNone);
  out.assign(nv, kNone);
  std::vector<uint32_t> first(nv + 1, 0);
  for (uint32_t h = 0; h < nh; ++h) ++first[from(h) + 1];
  for (size_t v = 0; v < nv; ++v) first[v + 1] += first[v];
  std::vector<uint64_t> by_from(nh);  // (to << 32 | h), grouped by from
  {
    std::vector<uint32_t> fill(first.begin(), first.end() - 1);
    for (uint32_t h = 0; h < nh; ++h) {
      by_from[fill[from(h)]++] = (uint64_t(to(h)) << 32) | h;
      if (out[from(h)] == kNone) out[from(h)] = h;
    }
  }
  for (size_t v = 0; v < nv; ++v) std::sort(by_from.begin() + first[v], by_from.begin() + first[v + 1]);
  for (uint32_t h = 0; h < nh; ++h) {
    const uint32_t u = from(h), v = to(h);
    const auto begin = by_from.begin() + first[v], end = by_from.begin() + first[v + 1];
    const auto it = std::lower_bound(begin, end, uint64_t(u) << 32);
    if (it != end && uint32_t(*it >> 32) == u) opp[h] = uint32_t(*it);
  }
}

uint32_t HalfEdges::find(uint32_t u, uint32_t v) const {
  const uint32_t start = out[u];
  if (start == kNone) return kNone;
  uint32_t h = start;
  do {
    if (to(h) == v) return h;
    h = ccw(h);
  } while (h != kNone && h != start);
  return kNone;
}

BaseCharts::BaseCharts(const TriMesh& base) : base_(base), he_(base), charts_(base.points.size()) {}

P2 BaseCharts::face_chart(const BaryPoint& p) {
  return P2{p.b[1] + 0.5 * p.b[2], 0.5 * std::sqrt(3.0) * p.b[2]};
}

BaseCharts::VertexChart& BaseCharts::chart(uint32_t v) {
  VertexChart& c = charts_[v];
  if (c.built) return c;
  c.built = true;
  const uint32_t start = he_.out[v];
  if (start == HalfEdges::kNone) return c;
  std::vector<Vec3> pos;
  uint32_t h = start;
  do {
    c.ring.push_back(he_.to(h));
    c.faces.push_back(HalfEdges::face(h));
    pos.push_back(base_.points[he_.to(h)]);
    h = he_.ccw(h);
  } while (h != HalfEdges::kNone && h != start && c.ring.size() <= base_.faces.size());
  // The chart is used even when a scaled angle reaches π (it is then not an
  // embedding there, and checks through it may report flips).
  flatten_ring(base_.points[v], pos, c.z);
  c.ok = c.ring.size() >= 3;
  const size_t K = c.ring.size();
  c.radius.resize(K);
  c.theta.resize(K);
  for (size_t k = 0; k < K; ++k) {
    const Vec3 e0 = pos[k] - base_.points[v], e1 = pos[(k + 1) % K] - base_.points[v];
    c.radius[k] = norm(e0);
    c.theta[k] = std::atan2(norm(cross(e0, e1)), dot(e0, e1));
    c.total += c.theta[k];
  }
  c.ok = c.ok && c.total > 0;
  return c;
}

bool BaseCharts::reexpress(const BaryPoint& p, uint32_t face, BaryPoint& out) const {
  if (face == p.face) {
    out = p;
    return true;
  }
  const Face& src = base_.faces[p.face];
  const Face& dst = base_.faces[face];
  BaryPoint q;
  q.face = face;
  q.b[0] = q.b[1] = q.b[2] = 0;
  for (int j = 0; j < 3; ++j) {
    if (p.b[j] == 0) continue;
    int k = 0;
    while (k < 3 && dst[k] != src[j]) ++k;
    if (k == 3) return false;
    q.b[k] = p.b[j];
  }
  out = q;
  return true;
}

bool BaseCharts::in_star(uint32_t v, const BaryPoint& p, BaryPoint& out) {
  if (face_has_vertex(p.face, v)) {
    out = p;
    return true;
  }
  VertexChart& c = chart(v);
  for (uint32_t f : c.faces)
    if (reexpress(p, f, out)) return true;
  return false;
}

bool BaseCharts::vertex_chart(uint32_t v, const BaryPoint& p_in, P2& out) {
  VertexChart& c = chart(v);
  if (!c.ok) return false;
  BaryPoint p;
  if (!in_star(v, p_in, p)) return false;
  const size_t K = c.ring.size();
  for (size_t k = 0; k < K; ++k) {
    if (c.faces[k] != p.face) continue;
    const Face& F = base_.faces[p.face];
    out = P2{};
    for (int j = 0; j < 3; ++j) {
      if (F[j] == c.ring[k]) out = out + p.b[j] * c.z[k];
      else if (F[j] == c.ring[(k + 1) % K]) out = out + p.b[j] * c.z[(k + 1) % K];
    }
    return true;
  }
  return false;
}

bool BaseCharts::ray_chart(uint32_t v, uint32_t w, const BaryPoint& p_in, P2& out) {
  VertexChart& c = chart(v);
  if (!c.ok) return false;
  BaryPoint p;
  if (!in_star(v, p_in, p)) return false;
  const size_t K = c.ring.size();
  size_t j = K;
  for (size_t k = 0; k < K && j == K; ++k)
    if (c.ring[k] == w) j = k;
  if (j == K) return false;
  for (size_t k = 0; k < K; ++k) {
    if (c.faces[k] != p.face) continue;
    // Face f_k placed isometrically, r_k at angle phi (counter-clockwise from
    // w), then the point's polar angle folded into (−Θ/2, Θ/2].
    double phi = 0;
    for (size_t m = j; m != k; m = (m + 1) % K) phi += c.theta[m];
    const Face& F = base_.faces[p.face];
    P2 z{};
    for (int i = 0; i < 3; ++i) {
      if (F[i] == c.ring[k]) z = z + p.b[i] * P2{c.radius[k] * std::cos(phi), c.radius[k] * std::sin(phi)};
      else if (F[i] == c.ring[(k + 1) % K]) {
        const double a = phi + c.theta[k], r = c.radius[(k + 1) % K];
        z = z + p.b[i] * P2{r * std::cos(a), r * std::sin(a)};
      }
    }
    const double r = std::sqrt(dot2(z, z));
    if (!(r > 0)) {
      out = P2{0, 0};
      return true;
    }
    // Angle of z continued from phi (z lies within the face's wedge).
    double ang = phi + std::atan2(cross2(P2{std::cos(phi), std::sin(phi)}, z), dot2(P2{std::cos(phi), std::sin(phi)}, z));
    const double half = 0.5 * c.total;
    if (ang > half) ang -= c.total;
    // Past π the unfolding would overlap itself: beyond a right angle from
    // the ray the angles are compressed so that ±Θ/2 lands at ±π, keeping the
    // chart isometric near the ray and the sides right everywhere.
    if (half > M_PI && std::abs(ang) > 0.5 * M_PI)
      ang = std::copysign(0.5 * M_PI + (std::abs(ang) - 0.5 * M_PI) * (0.5 * M_PI) / (half - 0.5 * M_PI), ang);
    out = P2{r * std::cos(ang), r * std::sin(ang)};
    return true;
  }
  return false;
}

bool BaseCharts::vertex_chart_corner(uint32_t v, uint32_t w, P2& out) {
  VertexChart& c = chart(v);
  if (!c.ok) return false;
  for (size_t k = 0; k < c.ring.size(); ++k)
    if (c.ring[k] == w) {
      out = c.z[k];
      return true;
    }
  return false;
}

bool BaseCharts::edge_chart(uint32_t a, uint32_t c, const BaryPoint& p_in, P2& out) const {
  BaryPoint p = p_in;
  if (!face_has_vertex(p.face, a) || !face_has_vertex(p.face, c)) {
    const uint32_t h = he_.find(a, c);
    if (h == HalfEdges::kNone) return false;
    if (!reexpress(p_in, HalfEdges::face(h), p) &&
        (he_.opp[h] == HalfEdges::kNone || !reexpress(p_in, HalfEdges::face(he_.opp[h]), p)))
      return false;
  }
  const Face& F = base_.faces[p.face];
  const double h = 0.5 * std::sqrt(3.0);
  int ia = -1, ic = -1;
  for (int j = 0; j < 3; ++j) {
    if (F[j] == a) ia = j;
    if (F[j] == c) ic = j;
  }
  if (ia < 0 || ic < 0) return false;
  const int io = 3 - ia - ic;
  // F1 = (a, c, b) when c follows a in the face's order, else F2 = (c, a, d).
  // Unfolded isometrically (scaled so |ac| = 1): the faces keep their shape,
  // as in the z^a charts, so the chart is close to the MAPS map there.
  const bool f1 = (ia + 1) % 3 == ic;
  const Vec3 A = base_.points[a], ac = base_.points[c] - A, ao = base_.points[F[io]] - A;
  const double l2 = squared_norm(ac);
  P2 apex{0.5, f1 ? h : -h};
  if (l2 > 0) {
    const double x = dot(ao, ac) / l2, y = norm(cross(ac, ao)) / l2;
    if (y > 0) apex = P2{x, f1 ? y : -y};
  }
  out = p.b[ic] * P2{1, 0} + p.b[io] * apex;
  return true;
}

void Unfolding::build(const TriMesh& base, const HalfEdges& he, uint32_t root, int first, double scale,
                      const std::vector<uint32_t>& targets, int max_depth) {
  placed.clear();
  auto index_of = [&](uint32_t f) -> int {
    for (size_t i = 0; i < placed.size(); ++i)
      if (placed[i].first == f) return int(i);
    return -1;
  };
  // Root: corner `first` at the origin, the next one on +x.
  const Face& R = base.faces[root];
  const Vec3 p0 = base.points[R[first]], p1 = base.points[R[(first + 1) % 3]], p2 = base.points[R[(first + 2) % 3]];
  const double l01 = norm(p1 - p0);
  if (!(l01 > 0)) return;
  const double x2 = dot(p2 - p0, p1 - p0) / l01, y2 = norm(cross(p1 - p0, p2 - p0)) / l01;
  std::array<P2, 3> rp;
  rp[first] = P2{0, 0};
  rp[(first + 1) % 3] = P2{scale * l01, 0};
  rp[(first + 2) % 3] = P2{scale * x2, scale * y2};
  placed.push_back({root, rp});
  auto done = [&]() {
    if (targets.empty()) return false;  // place everything up to max_depth
    for (uint32_t t : targets)
      if (index_of(t) < 0) return false;
    return true;
  };
  size_t level_begin = 0;
  for (int depth = 0; depth < max_depth && !done(); ++depth) {
    const size_t level_end = placed.size();
    for (size_t i = level_begin; i < level_end; ++i) {
      const uint32_t f = placed[i].first;
      for (int k = 0; k < 3; ++k) {
        const uint32_t h = 3 * f + k, o = he.opp[h];
        if (o == HalfEdges::kNone) continue;
        const uint32_t g = HalfEdges::face(o);
        if (index_of(g) >= 0) continue;
        // Edge u→v of f is v→u of g; g's third corner w goes to the other side.
        const std::array<P2, 3> fp = placed[i].second;
        const P2 U = fp[k], V = fp[(k + 1) % 3];
        const Face& G = base.faces[g];
        const int gv = int(o % 3), gu = (gv + 1) % 3, gw = (gv + 2) % 3;  // o runs v→u
        const Vec3 pu = base.points[G[gu]], pv = base.points[G[gv]], pw = base.points[G[gw]];
        const double l = norm(pu - pv);
        if (!(l > 0)) continue;
        // In g's own frame: v at 0, u on +x; w at (x, y) with y > 0 (g is CCW).
        const double x = dot(pw - pv, pu - pv) / l, y = norm(cross(pu - pv, pw - pv)) / l;
        const P2 ex = (1.0 / (scale * l)) * (U - V);  // unit along v→u
        const P2 ey{-ex.y, ex.x};                      // left of v→u
        std::array<P2, 3> gp;
        gp[gu] = U;
        gp[gv] = V;
        gp[gw] = V + (scale * x) * ex + (scale * y) * ey;
        placed.push_back({g, gp});
      }
    }
    level_begin = level_end;
  }
}

bool Unfolding::map(const BaryPoint& p, P2& out) const {
  for (const auto& fp : placed)
    if (fp.first == p.face) {
      out = p.b[0] * fp.second[0] + p.b[1] * fp.second[1] + p.b[2] * fp.second[2];
      return true;
    }
  return false;
}

}  // namespace maps

bool flatten_one_ring(const Vec3& centre, const std::vector<Vec3>& ring, std::vector<double>& xy,
                      std::vector<double>* scaled_angles) {
  std::vector<maps::P2> z;
  const bool ok = maps::flatten_ring(centre, ring, z, scaled_angles);
  xy.resize(2 * z.size());
  for (size_t k = 0; k < z.size(); ++k) {
    xy[2 * k] = z[k].x;
    xy[2 * k + 1] = z[k].y;
  }
  return ok;
}

}  // namespace nmc
