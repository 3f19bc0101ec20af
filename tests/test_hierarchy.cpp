// Semi-regular hierarchy, modified Butterfly predictor, edge normal and frame
// (spec/03-predictor-transform.md).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <set>
#include <string>
#include <utility>

#include "nmc/codec/hierarchy.h"
#include "shapes.h"

using namespace nmc;

namespace {

Hierarchy must_build(const TriMesh& m, int levels) {
  StatusOr<Hierarchy> h = build_hierarchy(m.faces, static_cast<uint32_t>(m.points.size()), levels);
  INFO(h.status().to_string());
  REQUIRE(h.is_ok());
  return std::move(h).value();
}

// Bipyramid over a K-gon equator: apexes of valence K, equator vertices of valence 4.
TriMesh bipyramid(int K) {
  TriMesh m;
  for (int i = 0; i < K; ++i) {
    const double t = 2 * M_PI * i / K;
    m.points.push_back({std::cos(t), std::sin(t), 0});
  }
  m.points.push_back({0, 0, 1});
  m.points.push_back({0, 0, -1});
  const uint32_t top = K, bottom = K + 1;
  for (uint32_t i = 0; i < static_cast<uint32_t>(K); ++i) {
    const uint32_t j = (i + 1) % K;
    m.faces.push_back({i, j, top});
    m.faces.push_back({j, i, bottom});
  }
  return m;
}

TriMesh tetrahedron() {
  TriMesh m;
  m.points = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.faces = {{0, 1, 2}, {0, 2, 3}, {0, 3, 1}, {1, 3, 2}};
  return m;
}

std::pair<uint32_t, uint32_t> key(uint32_t a, uint32_t b) { return {std::min(a, b), std::max(a, b)}; }

// Undirected edge → id for a level (test-side, map based).
std::map<std::pair<uint32_t, uint32_t>, uint32_t> edge_ids(const Level& l) {
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> ids;
  for (uint32_t e = 0; e < l.edge_count(); ++e) ids[key(l.edges[e].a, l.edges[e].c)] = e;
  return ids;
}

// Checks every cross reference of a level against its face list.
void check_level_consistency(const Level& l) {
  REQUIRE(l.edges.size() * 2 == l.faces.size() * 3);
  REQUIRE(l.edge_faces.size() == l.edges.size());
  REQUIRE(l.edge_opposite.size() == l.edges.size());
  REQUIRE(l.face_edges.size() == l.faces.size());
  REQUIRE(l.ring_offset.size() == l.vertex_count + 1);
  std::set<std::pair<uint32_t, uint32_t>> directed;
  for (const Face& f : l.faces)
    for (int k = 0; k < 3; ++k) directed.insert({f[k], f[(k + 1) % 3]});
  REQUIRE(directed.size() == l.faces.size() * 3);  // every directed edge once
  std::set<std::pair<uint32_t, uint32_t>> undirected;
  for (uint32_t e = 0; e < l.edge_count(); ++e) {
    const Edge ed = l.edges[e];
    undirected.insert(key(ed.a, ed.c));
    const Face& L = l.faces[l.edge_faces[e][0]];
    const Face& R = l.faces[l.edge_faces[e][1]];
    bool left_ok = false, right_ok = false;
    for (int k = 0; k < 3; ++k) {
      if (L[k] == ed.a && L[(k + 1) % 3] == ed.c) left_ok = L[(k + 2) % 3] == l.edge_opposite[e][0];
      if (R[k] == ed.c && R[(k + 1) % 3] == ed.a) right_ok = R[(k + 2) % 3] == l.edge_opposite[e][1];
    }
    REQUIRE(left_ok);
    REQUIRE(right_ok);
    // Ring positions.
    REQUIRE(l.ring_of(ed.a)[l.edge_ring_pos[e][0]] == ed.c);
    REQUIRE(l.ring_of(ed.c)[l.edge_ring_pos[e][1]] == ed.a);
  }
  REQUIRE(undirected.size() == l.edges.size());  // each undirected edge exactly once
  for (uint32_t f = 0; f < l.face_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Edge ed = l.edges[l.face_edges[f][k]];
      REQUIRE(key(ed.a, ed.c) == key(l.faces[f][k], l.faces[f][(k + 1) % 3]));
    }
  // Rings: (v, r_k, r_{k+1}) is a face, counter-clockwise.
  for (uint32_t v = 0; v < l.vertex_count; ++v) {
    const uint32_t K = l.valence(v);
    REQUIRE(K >= 3);
    for (uint32_t k = 0; k < K; ++k) {
      const uint32_t r0 = l.ring_of(v)[k], r1 = l.ring_of(v)[(k + 1) % K];
      REQUIRE(directed.count({v, r0}) == 1);
      REQUIRE(directed.count({r0, r1}) == 1);
      REQUIRE(directed.count({r1, v}) == 1);
    }
  }
}

// Level-0 edge numbering recomputed by the rule of the spec, independently.
std::vector<Edge> face_scan_edges(const std::vector<Face>& faces) {
  std::vector<Edge> edges;
  std::set<std::pair<uint32_t, uint32_t>> seen;
  for (const Face& f : faces)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = f[k], c = f[(k + 1) % 3];
      if (seen.insert(key(a, c)).second) edges.push_back({a, c});
    }
  return edges;
}

}  // namespace

TEST_CASE("hierarchy: counts, Euler characteristic, closed manifold levels", "[hierarchy]") {
  struct Case {
    const char* name;
    TriMesh mesh;
    int genus;
    int levels;
  };
  std::vector<Case> cases = {{"tetrahedron", tetrahedron(), 0, 3},
                             {"icosahedron", test::icosahedron(), 0, 3},
                             {"bipyramid7", bipyramid(7), 0, 3},
                             {"torus", test::torus(8, 6), 1, 2},
                             {"genus2", test::genus_slab(2, 0, 2), 2, 2}};
  for (const Case& c : cases) {
    SECTION(c.name) {
      const Hierarchy h = must_build(c.mesh, c.levels);
      REQUIRE(h.depth() == c.levels);
      const Level& b = h.base();
      const uint64_t V0 = b.vertex_count, E0 = b.edge_count(), F0 = b.face_count();
      REQUIRE(E0 == static_cast<uint64_t>(3 * (static_cast<int64_t>(V0) - 2 + 2 * c.genus)));
      const int64_t chi = static_cast<int64_t>(V0) - static_cast<int64_t>(E0) + static_cast<int64_t>(F0);
      REQUIRE(chi == 2 - 2 * c.genus);
      for (int L = 0; L <= c.levels; ++L) {
        const Level& l = h.levels[L];
        const uint64_t p = uint64_t{1} << (2 * L);  // 4^L
        REQUIRE(l.vertex_count == V0 + E0 * (p - 1) / 3);
        REQUIRE(l.face_count() == p * F0);
        REQUIRE(l.edge_count() == p * E0);
        REQUIRE(static_cast<int64_t>(l.vertex_count) - l.edge_count() + l.face_count() == chi);
        check_level_consistency(l);
        // A level is itself a valid base mesh (closed, manifold, oriented).
        StatusOr<Hierarchy> again = build_hierarchy(l.faces, l.vertex_count, 0);
        INFO(again.status().to_string());
        REQUIRE(again.is_ok());
        if (L > 0) {
          // Old vertices keep their valence, every new vertex has valence 6.
          const Level& prev = h.levels[L - 1];
          for (uint32_t v = 0; v < prev.vertex_count; ++v) REQUIRE(l.valence(v) == prev.valence(v));
          for (uint32_t v = prev.vertex_count; v < l.vertex_count; ++v) REQUIRE(l.valence(v) == 6);
        }
      }
    }
  }
}

TEST_CASE("hierarchy: base edges follow the face scan", "[hierarchy]") {
  for (const TriMesh& m : {test::icosahedron(), bipyramid(5), test::torus(5, 4)}) {
    const Hierarchy h = must_build(m, 0);
    const std::vector<Edge> expect = face_scan_edges(m.faces);
    REQUIRE(expect.size() == h.base().edges.size());
    for (size_t e = 0; e < expect.size(); ++e) {
      REQUIRE(h.base().edges[e].a == expect[e].a);
      REQUIRE(h.base().edges[e].c == expect[e].c);
      // The face that lists a→c first is the left face: the scan meets it first.
      REQUIRE(h.base().edge_faces[e][0] < h.base().edge_faces[e][1]);
    }
  }
}

TEST_CASE("hierarchy: numbering of new vertices, faces and child edges", "[hierarchy]") {
  const Hierarchy h = must_build(bipyramid(5), 3);
  for (int j = 0; j < h.depth(); ++j) {
    const Level& p = h.levels[j];
    const Level& l = h.levels[j + 1];
    const auto pid = edge_ids(p);
    auto mid = [&](uint32_t x, uint32_t y) { return p.vertex_count + pid.at(key(x, y)); };
    for (uint32_t f = 0; f < p.face_count(); ++f) {
      const Face& v = p.faces[f];
      const uint32_t m01 = mid(v[0], v[1]), m12 = mid(v[1], v[2]), m20 = mid(v[2], v[0]);
      REQUIRE(l.faces[4 * f + 0] == Face{v[0], m01, m20});
      REQUIRE(l.faces[4 * f + 1] == Face{v[1], m12, m01});
      REQUIRE(l.faces[4 * f + 2] == Face{v[2], m20, m12});
      REQUIRE(l.faces[4 * f + 3] == Face{m01, m12, m20});
    }
    for (uint32_t e = 0; e < p.edge_count(); ++e) {
      const uint32_t a = p.edges[e].a, c = p.edges[e].c;
      const uint32_t b = p.edge_opposite[e][0], d = p.edge_opposite[e][1];
      const uint32_t m = midpoint_vertex(p, e);
      REQUIRE(m == p.vertex_count + e);
      const Edge e0 = l.edges[child_edge(e, 0)], e1 = l.edges[child_edge(e, 1)];
      const Edge e2 = l.edges[child_edge(e, 2)], e3 = l.edges[child_edge(e, 3)];
      CHECK((e0.a == a && e0.c == m));
      CHECK((e1.a == m && e1.c == c));
      CHECK((e2.a == mid(a, b) && e2.c == mid(c, b)));
      CHECK((e3.a == mid(a, d) && e3.c == mid(c, d)));
      for (int k = 0; k < 4; ++k) REQUIRE(parent_edge(child_edge(e, k)) == e);
    }
  }
}

TEST_CASE("hierarchy: extend_hierarchy and quadrisect_faces equal a full build", "[hierarchy]") {
  for (const TriMesh& base : {bipyramid(5), test::icosahedron(), test::torus(6, 5)}) {
    const Hierarchy full = must_build(base, 3);
    Hierarchy grown = must_build(base, 0);
    for (int l = 1; l <= 3; ++l) {
      std::vector<Face> faces;
      quadrisect_faces(grown.levels[l - 1], faces);
      REQUIRE(faces == full.levels[l].faces);
      REQUIRE(extend_hierarchy(grown, l).is_ok());
      REQUIRE(grown.depth() == l);
      const Level& a = grown.levels[l];
      const Level& b = full.levels[l];
      REQUIRE(a.vertex_count == b.vertex_count);
      REQUIRE(a.faces == b.faces);
      REQUIRE(a.face_edges == b.face_edges);
      REQUIRE(a.edge_faces == b.edge_faces);
      REQUIRE(a.edge_opposite == b.edge_opposite);
      REQUIRE(a.ring_offset == b.ring_offset);
      REQUIRE(a.ring == b.ring);
      REQUIRE(a.edge_ring_pos == b.edge_ring_pos);
      for (uint32_t e = 0; e < b.edge_count(); ++e) REQUIRE((a.edges[e].a == b.edges[e].a && a.edges[e].c == b.edges[e].c));
    }
    REQUIRE(extend_hierarchy(grown, 2).is_ok());  // already deeper: no-op
    REQUIRE(grown.depth() == 3);
    CHECK(extend_hierarchy(grown, kMaxLevels + 1).code() == StatusCode::kLimitExceeded);
  }
}

TEST_CASE("hierarchy: edge_faces and edge_opposite agree with the faces on every level", "[hierarchy]") {
  // quadrisect writes them from the parent edge, not by a face scan: check
  // them against the faces (left face lists a→c, right face c→a).
  const Hierarchy h = must_build(bipyramid(7), 3);
  for (const Level& l : h.levels)
    for (uint32_t e = 0; e < l.edge_count(); ++e) {
      const Edge ed = l.edges[e];
      for (int side = 0; side < 2; ++side) {
        const Face& f = l.faces[l.edge_faces[e][side]];
        const uint32_t from = side == 0 ? ed.a : ed.c, to = side == 0 ? ed.c : ed.a;
        int k = 0;
        while (k < 3 && f[k] != from) ++k;
        REQUIRE(k < 3);
        REQUIRE(f[(k + 1) % 3] == to);
        REQUIRE(f[(k + 2) % 3] == l.edge_opposite[e][side]);
      }
    }
}

TEST_CASE("hierarchy: level >= 1 edge order is parent-derived, not a face scan", "[hierarchy]") {
  // The spec makes the parent-derived order normative on levels >= 1. Record
  // here that it really differs from what a face scan would give (so nobody
  // re-derives it from faces), while describing the same edge set.
  const Hierarchy h = must_build(test::icosahedron(), 1);
  const std::vector<Edge> scan = face_scan_edges(h.levels[1].faces);
  REQUIRE(scan.size() == h.levels[1].edges.size());
  bool same_order = true;
  for (size_t e = 0; e < scan.size(); ++e)
    same_order = same_order && key(scan[e].a, scan[e].c) == key(h.levels[1].edges[e].a, h.levels[1].edges[e].c);
  REQUIRE_FALSE(same_order);
}

TEST_CASE("hierarchy: base validation names the problem", "[hierarchy]") {
  auto fails_with = [](const TriMesh& m, const std::string& needle, StatusCode code = StatusCode::kCorrupt) {
    StatusOr<Hierarchy> h = build_hierarchy(m.faces, static_cast<uint32_t>(m.points.size()), 1);
    REQUIRE_FALSE(h.is_ok());
    INFO(h.status().to_string());
    CHECK(h.status().code() == code);
    CHECK(h.status().message().find(needle) != std::string::npos);
  };
  const TriMesh ico = test::icosahedron();
  SECTION("open") {
    TriMesh m = ico;
    m.faces.pop_back();
    fails_with(m, "not closed");
  }
  SECTION("non-manifold edge") {
    TriMesh m = ico;
    m.points.push_back({2, 2, 2});
    const Face f = m.faces[3];
    m.faces.push_back({f[0], f[1], 12});  // a third face on edge f[0]f[1]
    fails_with(m, "non-manifold edge");
  }
  SECTION("non-manifold vertex") {
    // Two icosahedra glued at one vertex.
    TriMesh m = ico;
    const uint32_t n = static_cast<uint32_t>(ico.points.size());
    for (uint32_t v = 1; v < n; ++v) m.points.push_back(ico.points[v] + Vec3(3, 0, 0));
    for (Face f : ico.faces) {
      for (uint32_t& v : f) v = v == 0 ? 0 : v + n - 1;
      m.faces.push_back(f);
    }
    fails_with(m, "non-manifold vertex");
  }
  SECTION("mis-oriented") {
    TriMesh m = ico;
    std::swap(m.faces[5][1], m.faces[5][2]);
    fails_with(m, "inconsistently oriented");
  }
  SECTION("valence above the maximum") { fails_with(bipyramid(kMaxValence + 1), "valence 33"); }
  SECTION("valence below 3") {
    TriMesh m;
    m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    m.faces = {{0, 1, 2}, {0, 2, 1}};
    fails_with(m, "less than 3");
  }
  SECTION("index out of range") {
    TriMesh m = ico;
    m.faces[2][1] = 99;
    fails_with(m, "refers to vertex 99");
  }
  SECTION("degenerate face") {
    TriMesh m = ico;
    m.faces[2][1] = m.faces[2][0];
    fails_with(m, "repeats a vertex");
  }
  SECTION("unused vertex") {
    TriMesh m = ico;
    m.points.push_back({5, 5, 5});
    fails_with(m, "not used");
  }
  SECTION("empty") { fails_with(TriMesh{}, "no faces"); }
  SECTION("level limits") {
    StatusOr<Hierarchy> h = build_hierarchy(ico.faces, 12, kMaxLevels + 1);
    REQUIRE(h.status().code() == StatusCode::kLimitExceeded);
    HierarchyLimits lim;
    lim.max_faces = 20 * 16 * 16 - 1;
    h = build_hierarchy(ico.faces, 12, 4, lim);
    REQUIRE(h.status().code() == StatusCode::kLimitExceeded);
    lim.max_faces = 20 * 16 * 16;
    h = build_hierarchy(ico.faces, 12, 4, lim);
    REQUIRE(h.is_ok());
    h = build_hierarchy(ico.faces, 12, -1);
    REQUIRE(h.status().code() == StatusCode::kInvalidArgument);
  }
  SECTION("the maximum valence itself is accepted") { must_build(bipyramid(kMaxValence), 1); }
}

TEST_CASE("butterfly: weights sum to one and match the cosine formula", "[butterfly]") {
  for (int K = 3; K <= kMaxValence; ++K) {
    double sum = 0.75;
    for (int j = 0; j < K; ++j) sum += butterfly_weight(K, j);
    INFO("K = " << K);
    CHECK(std::fabs(sum - 1.0) <= 1e-15);
    for (int j = 0; j < K; ++j) CHECK(butterfly_weight(K, j) == butterfly_weight(K, (K - j) % K));
    if (K >= 5) {
      for (int j = 0; j < K; ++j) {
        const double s = (0.25 + std::cos(2 * M_PI * j / K) + 0.5 * std::cos(4 * M_PI * j / K)) / K;
        CHECK(std::fabs(butterfly_weight(K, j) - s) <= 1e-15);
      }
    }
  }
  CHECK(butterfly_weight(3, 0) == 5.0 / 12);
  CHECK(butterfly_weight(3, 1) == -1.0 / 12);
  CHECK(butterfly_weight(4, 0) == 3.0 / 8);
  CHECK(butterfly_weight(4, 1) == 0.0);
  CHECK(butterfly_weight(4, 2) == -1.0 / 8);
  CHECK(butterfly_weight(kMaxValence + 1, 0) == 0.0);
}

namespace {
// An affine map of the plane into 3D space (a tilted plane).
Vec3 plane_point(double u, double v) {
  const Vec3 o(0.3, -1.2, 2.0), eu(0.8, 0.36, -0.48), ev(-0.1, 0.6, 0.7);
  return o + eu * u + ev * v;
}
}  // namespace

TEST_CASE("butterfly: linear precision on characteristic configurations", "[butterfly]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  SECTION("extraordinary end, every valence") {
    for (int K = 3; K <= kMaxValence; ++K) {
      if (K == 6) continue;  // regular: the 10-point stencil, tested below
      // On level 1 the apex (valence K) has only valence-6 neighbours.
      const Hierarchy h = must_build(bipyramid(K), 1);
      const Level& l = h.levels[1];
      const uint32_t apex = K;
      REQUIRE(l.valence(apex) == static_cast<uint32_t>(K));
      std::vector<Vec3> P(l.vertex_count);
      for (Vec3& p : P) p = Vec3(U(rng), U(rng), U(rng));  // unused by the stencil
      P[apex] = plane_point(0, 0);
      for (int k = 0; k < K; ++k)
        P[l.ring_of(apex)[k]] = plane_point(std::cos(2 * M_PI * k / K), std::sin(2 * M_PI * k / K));
      for (uint32_t e = 0; e < l.edge_count(); ++e) {
        const Edge ed = l.edges[e];
        if (ed.a != apex && ed.c != apex) continue;
        const uint32_t other = ed.a == apex ? ed.c : ed.a;
        REQUIRE(l.valence(other) == 6);
        const Vec3 s = butterfly_predict(l, P, e);
        const Vec3 expect = (P[apex] + P[other]) * 0.5;
        INFO("K = " << K);
        CHECK(norm(s - expect) <= 1e-14);
      }
    }
  }
  SECTION("regular edge on a triangular lattice") {
    const Hierarchy h = must_build(test::icosahedron(), 2);
    const Level& l = h.levels[2];
    int tested = 0;
    for (uint32_t e = 0; e < l.edge_count() && tested < 50; ++e) {
      const Edge ed = l.edges[e];
      if (l.valence(ed.a) != 6 || l.valence(ed.c) != 6) continue;
      std::vector<Vec3> P(l.vertex_count);
      for (Vec3& p : P) p = Vec3(U(rng), U(rng), U(rng));
      const uint32_t* ra = l.ring_of(ed.a);
      const uint32_t* rc = l.ring_of(ed.c);
      const uint32_t i = l.edge_ring_pos[e][0], k = l.edge_ring_pos[e][1];
      const double h3 = std::sqrt(3.0) / 2;
      for (int t = 0; t < 6; ++t) P[ra[(i + t) % 6]] = plane_point(std::cos(M_PI * t / 3), std::sin(M_PI * t / 3));
      P[ed.a] = plane_point(0, 0);
      // c = (1, 0); its ring from a: a, d, w_cd, (2,0), w_bc, b.
      P[rc[(k + 2) % 6]] = plane_point(1.5, -h3);
      P[rc[(k + 4) % 6]] = plane_point(1.5, h3);
      REQUIRE(P[ed.c] == plane_point(1, 0));
      const Vec3 s = butterfly_predict(l, P, e);
      CHECK(norm(s - plane_point(0.5, 0)) <= 1e-14);
      ++tested;
    }
    REQUIRE(tested > 0);
  }
}

TEST_CASE("butterfly: a plane is reproduced for every valence combination", "[butterfly]") {
  // All points on one plane: predictions stay on it (weights sum to one).
  for (const TriMesh& m : {test::icosahedron(), tetrahedron(), bipyramid(4), bipyramid(9), test::genus_slab(1, 0, 0)}) {
    const Hierarchy h = must_build(m, 2);
    for (int j = 0; j < 2; ++j) {
      const Level& l = h.levels[j];
      std::mt19937_64 rng(11 + j);
      std::uniform_real_distribution<double> U(-2, 2);
      std::vector<Vec3> P(l.vertex_count);
      for (Vec3& p : P) p = plane_point(U(rng), U(rng));
      const Vec3 pn = cross(Vec3(0.8, 0.36, -0.48), Vec3(-0.1, 0.6, 0.7));
      for (uint32_t e = 0; e < l.edge_count(); ++e) {
        const Vec3 s = butterfly_predict(l, P, e);
        CHECK(std::fabs(dot(s - plane_point(0, 0), pn)) <= 1e-13);
      }
    }
  }
}

TEST_CASE("butterfly: constant and symmetric", "[butterfly]") {
  // Constant field → constant prediction; an edge gives the same prediction
  // from either orientation's stencil data (symmetric weights, same mesh).
  const Hierarchy h = must_build(bipyramid(8), 1);
  for (int j = 0; j <= 1; ++j) {
    const Level& l = h.levels[j];
    std::vector<Vec3> P(l.vertex_count, Vec3(1.25, -3.5, 0.5));
    for (uint32_t e = 0; e < l.edge_count(); ++e) CHECK(norm(butterfly_predict(l, P, e) - P[0]) <= 1e-14);
  }
}

TEST_CASE("edge normal and frame", "[normal]") {
  SECTION("outward, unit, orthonormal right-handed frame on a sphere") {
    const TriMesh s = test::icosphere(1);
    const Hierarchy h = must_build(s, 0);
    const Level& l = h.base();
    for (uint32_t e = 0; e < l.edge_count(); ++e) {
      const Frame f = edge_frame(l, s.points, e);
      const Vec3 mid = (s.points[l.edges[e].a] + s.points[l.edges[e].c]) * 0.5;
      CHECK(dot(f.n, mid) > 0.9 * norm(mid));
      CHECK(std::fabs(norm(f.n) - 1) <= 1e-15);
      CHECK(std::fabs(norm(f.t1) - 1) <= 1e-15);
      CHECK(std::fabs(norm(f.t2) - 1) <= 1e-15);
      CHECK(std::fabs(dot(f.n, f.t1)) <= 1e-15);
      CHECK(std::fabs(dot(f.n, f.t2)) <= 1e-15);
      CHECK(std::fabs(dot(f.t1, f.t2)) <= 1e-15);
      CHECK(dot(f.t1, s.points[l.edges[e].c] - s.points[l.edges[e].a]) > 0);
      CHECK(norm(cross(f.n, f.t1) - f.t2) == 0.0);
      CHECK(edge_normal(l, s.points, e) == f.n);
    }
  }
  SECTION("area weighting: the larger face dominates") {
    const TriMesh t = tetrahedron();
    const Hierarchy h = must_build(t, 0);
    const Level& l = h.base();
    std::vector<Vec3> P(4);
    const uint32_t e = 0, a = l.edges[e].a, c = l.edges[e].c;
    const uint32_t b = l.edge_opposite[e][0], d = l.edge_opposite[e][1];
    P[a] = {0, 0, 0};
    P[c] = {1, 0, 0};
    P[b] = {0.5, 2, 0};    // left face in z = 0, normal +z, area 1
    P[d] = {0.5, 0, -1};   // right face in y = 0, normal −y, area 0.5
    const Vec3 n1 = cross(P[c] - P[a], P[b] - P[a]), n2 = cross(P[a] - P[c], P[d] - P[c]);
    const Vec3 expect = (n1 + n2) / norm(n1 + n2);
    CHECK(norm(edge_normal(l, P, e) - expect) <= 1e-15);
  }
  SECTION("fallbacks") {
    const Hierarchy h = must_build(tetrahedron(), 0);
    const Level& l = h.base();
    const uint32_t e = 0, a = l.edges[e].a, c = l.edges[e].c;
    const uint32_t b = l.edge_opposite[e][0], d = l.edge_opposite[e][1];
    std::vector<Vec3> P(4);
    // Folded flat: the right face is the left face mirrored onto it → left normal.
    P[a] = {0, 0, 0};
    P[c] = {1, 0, 0};
    P[b] = {0.3, 1, 0};
    P[d] = {0.3, 1, 0};
    CHECK(edge_normal(l, P, e) == Vec3(0, 0, 1));
    P[b] = {0.3, -1, 0};
    P[d] = {0.3, -1, 0};
    CHECK(edge_normal(l, P, e) == Vec3(0, 0, -1));
    // Left face degenerate: the right face's normal.
    P[b] = {0.5, 0, 0};
    P[d] = {0.3, 0, 1};
    CHECK(edge_normal(l, P, e) == Vec3(0, 1, 0));
    // Everything on the z axis: n = (0,0,1); c − a ∥ n → t1 = x axis.
    P[a] = {0, 0, 0};
    P[c] = {0, 0, 1};
    P[b] = {0, 0, 2};
    P[d] = {0, 0, 3};
    Frame f = edge_frame(l, P, e);
    CHECK(f.n == Vec3(0, 0, 1));
    CHECK(f.t1 == Vec3(1, 0, 0));
    CHECK(f.t2 == Vec3(0, 1, 0));
    // All coincident, and non-finite input: still a finite orthonormal frame.
    for (double x : {0.0, std::nan(""), HUGE_VAL}) {
      for (Vec3& p : P) p = Vec3(x, x, x);
      f = edge_frame(l, P, e);
      CHECK(f.n == Vec3(0, 0, 1));
      CHECK(f.t1 == Vec3(1, 0, 0));
      CHECK(f.t2 == Vec3(0, 1, 0));
    }
  }
}

TEST_CASE("hierarchy and predictor are deterministic", "[butterfly]") {
  const TriMesh m = test::bumpy_sphere(1);
  const Hierarchy h1 = must_build(m, 1), h2 = must_build(m, 1);
  REQUIRE(h1.levels[1].ring == h2.levels[1].ring);
  std::vector<Vec3> s1, s2;
  for (uint32_t e = 0; e < h1.base().edge_count(); ++e) {
    s1.push_back(butterfly_predict(h1.base(), m.points, e));
    s2.push_back(butterfly_predict(h2.base(), m.points, e));
  }
  REQUIRE(std::memcmp(s1.data(), s2.data(), s1.size() * sizeof(Vec3)) == 0);
}
