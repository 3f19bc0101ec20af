// The untangling pass after stage 7 (remesh/src/finest_untangle.h; Guskov,
// Vidimče, Sweldens, Schröder, "Normal Meshes", SIGGRAPH 2000, §3: the pass
// relaxes normality where the mesh would fold), tested directly on a
// constructed level: the planar Tutte re-placement of a cluster
// (FinestUntangleOptions::planar_rings) against a fold no other step of the
// pass undoes.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "../remesh/src/finest_untangle.h"
#include "../remesh/src/input_tree.h"
#include "nmc/codec/hierarchy.h"
#include "nmc/remesh/normal_remesh.h"
#include "nmc/remesh/self_intersections.h"

using namespace nmc;
using namespace nmc::detail;

namespace {

constexpr int kLevels = 4;

// An octahedron's hierarchy, every level's points by midpoint subdivision (all
// on the octahedron's flat faces); the input is the finest level's mesh.
struct Octahedron {
  Hierarchy h;
  std::vector<std::vector<Vec3>> points;  // per level
  TriMesh input;
};

// With `sphere`, every new point is pushed onto the unit sphere: the input is
// then curved and a finest Butterfly point (here the coarse edge's midpoint)
// lies off it, inside.
Octahedron octahedron_levels(bool sphere = false) {
  Octahedron t;
  const std::vector<Vec3> corners = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const std::vector<Face> faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                   {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  auto h = build_hierarchy(faces, 6, kLevels);
  REQUIRE(h.is_ok());
  t.h = std::move(*h);
  t.points.push_back(corners);
  for (int j = 0; j < kLevels; ++j) {
    std::vector<Vec3> p = t.points[j];
    for (const Edge& e : t.h.levels[j].edges) {
      const Vec3 m = (t.points[j][e.a] + t.points[j][e.c]) * 0.5;
      p.push_back(sphere ? m / norm(m) : m);
    }
    t.points.push_back(std::move(p));
  }
  t.input = TriMesh{t.points[kLevels], t.h.levels[kLevels].faces};
  return t;
}

// What stage 7 leaves: every finest vertex normal, at its hit q; the Butterfly
// point and the parametric midpoint at the edge midpoint (the flat face's).
struct Finest {
  std::vector<PierceResult> pr;
  std::vector<uint8_t> normal;
  std::vector<Vec3> place;
};

// The finest vertices within `radius` level-(L−1) edges of the centre of the
// octahedron's face (+x, +y, +z) moved in that face's plane by up to
// `amplitude` edges in random directions (a fixed generator and `seed`): the
// hits of a stage 7 gone wrong there, tangled.
// (`centre`: the face's centre, (1, 1, 1)/√3 on the sphere.)
Finest tangled(const Octahedron& t, uint32_t seed, double radius, double amplitude,
               const Vec3& centre = Vec3(1, 1, 1) / 3.0) {
  const Level& lev = t.h.levels[kLevels - 1];
  const std::vector<Vec3>& points = t.points[kLevels - 1];
  const uint32_t Vj = lev.vertex_count, E = lev.edge_count();
  const Vec3 n = Vec3(1, 1, 1) / std::sqrt(3.0), a1 = Vec3(1, -1, 0) / std::sqrt(2.0), a2 = cross(n, a1);
  const double h = norm(points[lev.edges[0].a] - points[lev.edges[0].c]);
  uint64_t state = uint64_t(uint32_t(seed * 2654435761u)) + 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) / double(uint64_t{1} << 53);
  };
  Finest r{std::vector<PierceResult>(E), std::vector<uint8_t>(E, 1), std::vector<Vec3>(E)};
  for (uint32_t e = 0; e < E; ++e) {
    const Vec3 m = t.points[kLevels][Vj + e];
    Vec3 q = m;
    if (norm(m - centre) < radius * h) {
      const double angle = 6.283185307179586 * uniform(), d = amplitude * h * std::sqrt(uniform());
      q = m + a1 * (d * std::cos(angle)) + a2 * (d * std::sin(angle));
    }
    r.pr[e].s = r.pr[e].mid = m;
    r.pr[e].n = n;
    r.pr[e].q = r.place[e] = q;
  }
  return r;
}

std::vector<Vec3> finest_points(const Octahedron& t, const Finest& f) {
  std::vector<Vec3> p = t.points[kLevels - 1];
  for (uint32_t e = 0; e < f.normal.size(); ++e) p.push_back(f.normal[e] ? f.pr[e].q : f.place[e]);
  return p;
}

struct Run {
  Finest f;
  FinestUntangleStats st;
};

Run untangle(const Octahedron& t, const InputTree& tree, Finest f, const FinestUntangleOptions& options, int threads) {
  const Level& lev = t.h.levels[kLevels - 1];
  const Level& next = t.h.levels[kLevels];
  const std::vector<Vec3> p = finest_points(t, f);
  std::vector<uint8_t> against(next.face_count());
  for (uint32_t cf = 0; cf < next.face_count(); ++cf) {
    const Face& F = next.faces[cf];
    against[cf] = faces_against_input(t.input, tree, p[F[0]], p[F[1]], p[F[2]]);
  }
  const NewVertexFaces around = new_vertex_faces(next, lev.vertex_count, lev.edge_count());
  Run r;
  r.st = untangle_level(t.input, tree, lev, next, t.points[kLevels - 1], f.pr, around, f.normal, f.place,
                        std::move(against), options, threads);
  r.f = std::move(f);
  return r;
}

size_t count_against(const Octahedron& t, const InputTree& tree, const std::vector<Vec3>& p) {
  size_t n = 0;
  for (const Face& F : t.h.levels[kLevels].faces) n += faces_against_input(t.input, tree, p[F[0]], p[F[1]], p[F[2]]);
  return n;
}

}  // namespace

TEST_CASE("finest_untangle's planar re-placement undoes a fold no single move or cluster smoothing does",
          "[finest_untangle]") {
  // 24 finest vertices within 1.5 level-(L−1) edges of the centre of a flat
  // face moved up to 0.8 edges in random directions in its plane: 17 faces
  // face against the input, 74 face pairs intersect. (Seed 9; of 360 such
  // configurations scanned — radius 0.8, 1.5, 2.5 edges, amplitude 0.3, 0.5,
  // 0.8, seeds 0-39 — the planar step lowered what the rest of the pass left
  // on 3, and here the rest leaves every flip.) The single moves' points of
  // the input (the ring centroid's closest point, the parametric midpoint,
  // the Butterfly point's and the edge midpoint's closest points, within
  // max_shift) lower no vertex's flip count (3 vertices move for the pairs,
  // 74 -> 60) and the clusters' three Jacobi rounds of smoothing lower no
  // cluster's: without the planar step all 17 stay. The Tutte solve of the
  // flipped faces' new vertices, the vertices around them fixed, puts them
  // back in order: none stays. Every moved vertex is on the input and
  // non-normal at its place, no intersecting face pair is new, and 1 and 2
  // threads give the same result.
  const Octahedron t = octahedron_levels();
  const InputTree tree(t.input);
  const Finest start = tangled(t, 9, 1.5, 0.8);
  const std::vector<Vec3> p0 = finest_points(t, start);
  const TriMesh mesh0{p0, t.h.levels[kLevels].faces};
  const auto pairs0 = self_intersecting_face_pairs(mesh0);
  const size_t against0 = count_against(t, tree, p0);
  size_t displaced = 0;
  for (const PierceResult& r : start.pr) displaced += !(r.q == r.s);
  CHECK(displaced == 24);
  REQUIRE(against0 == 17);

  FinestUntangleOptions without;
  without.planar_rings = 0;
  without.normal_bound = 0;  // the on-surface moves only (the zero-detail clusters undo this fold too)
  const Run r0 = untangle(t, tree, start, without, 1);
  FinestUntangleOptions with;  // the defaults, on-surface moves only
  with.normal_bound = 0;
  REQUIRE(with.planar_rings == 1);
  const Run r1 = untangle(t, tree, start, with, 1);
  WARN("facing against the input " << against0 << ": without the planar step " << r0.st.against_after
                                   << " (moved " << r0.st.moved << "), with it " << r1.st.against_after
                                   << " (moved " << r1.st.moved << ", planar moves " << r1.st.planar_moves
                                   << "); pairs " << pairs0.size() << " -> " << r0.st.pairs_after << ", "
                                   << r1.st.pairs_after);
  CHECK(r0.st.against_before == against0);
  CHECK(r0.st.pairs_before == pairs0.size());
  CHECK(r0.st.against_after == against0);  // nothing else lowers it
  CHECK(r1.st.against_before == against0);
  CHECK(r1.st.planar_moves > 0);
  CHECK(r1.st.against_after == 0);

  const std::vector<Vec3> p1 = finest_points(t, r1.f);
  CHECK(count_against(t, tree, p1) == r1.st.against_after);
  const uint32_t Vj = t.h.levels[kLevels - 1].vertex_count;
  size_t moved = 0;
  double far = 0;
  for (uint32_t e = 0; e < start.normal.size(); ++e) {
    if (p1[Vj + e] == p0[Vj + e]) continue;
    ++moved;
    CHECK(r1.f.normal[e] == 0);
    far = std::max(far, norm(tree.closest_point(p1[Vj + e]) - p1[Vj + e]));
  }
  CHECK(moved == r1.st.moved);
  CHECK(moved > 0);
  CHECK(far < 1e-12);
  const auto pairs1 = self_intersecting_face_pairs(TriMesh{p1, t.h.levels[kLevels].faces});
  CHECK(pairs1.size() == r1.st.pairs_after);
  CHECK(std::includes(pairs0.begin(), pairs0.end(), pairs1.begin(), pairs1.end()));

  const Run r2 = untangle(t, tree, start, with, 2);
  CHECK(finest_points(t, r2.f) == p1);
  CHECK(r2.f.normal == r1.f.normal);
  CHECK(r2.st.moved == r1.st.moved);
  CHECK(r2.st.planar_moves == r1.st.planar_moves);
  CHECK(r2.st.against_after == r1.st.against_after);
  CHECK(r2.st.pairs_after == r1.st.pairs_after);
}

TEST_CASE("finest_untangle's zero-detail clusters undo a fold the on-surface moves do not, and stay normal",
          "[finest_untangle]") {
  // A fold as above on the octahedron pushed onto the unit sphere (seed 20:
  // the finest vertices within 2.5 level-(L−1) edges of a face's centre
  // moved up to 1 edge in that face's plane, then to the input's closest
  // point): 29 faces face against the input. Each vertex's Butterfly point
  // is its coarse edge's midpoint (inside the sphere, off the input), its
  // normal line radial. Without the planar step (planar_rings 0) the single
  // moves and the cluster smoothing (points of the input) leave 27; with
  // normal_bound 0.1 (their second round) the clusters of the flipped faces'
  // new vertices (grown by 0, 1, 2 rings in turn) go jointly to their
  // Butterfly points — the midpoint subdivision of the coarser level there —
  // and none is left.
  // (Scanned: radius 0.8, 1.5, 2.5 edges, amplitude 0.3, 0.5, 0.8, 1, seeds
  // 0-39; planar_rings 0: fewer left on 4 of 480, none on 3; with the planar
  // step, seed 35 at 2.5 and 1: 15 -> 1, by single normal-line moves.) Every
  // moved vertex is normal (on its normal line at offset q_offset) within
  // 0.1·|a − c| of the input, most of them off it, or (moved in the first
  // round) on the input; most are normal; no pair is new; 1 and 2 threads
  // agree.
  const Octahedron t = octahedron_levels(true);
  const InputTree tree(t.input);
  const Level& lev = t.h.levels[kLevels - 1];
  const std::vector<Vec3>& coarse = t.points[kLevels - 1];
  const uint32_t Vj = lev.vertex_count, E = lev.edge_count();
  Finest start = tangled(t, 20, 2.5, 1.0, Vec3(1, 1, 1) / std::sqrt(3.0));
  for (uint32_t e = 0; e < E; ++e) {
    const Vec3 s = (coarse[lev.edges[e].a] + coarse[lev.edges[e].c]) * 0.5;
    start.pr[e].s = s;
    start.pr[e].n = s / norm(s);
    start.pr[e].mid = t.points[kLevels][Vj + e];
    start.pr[e].q = start.place[e] = tree.closest_point(start.pr[e].q);
    start.pr[e].q_offset = dot(start.pr[e].q - s, start.pr[e].n);
  }
  const std::vector<Vec3> p0 = finest_points(t, start);
  const auto pairs0 = self_intersecting_face_pairs(TriMesh{p0, t.h.levels[kLevels].faces});
  const size_t against0 = count_against(t, tree, p0);
  REQUIRE(against0 == 29);

  FinestUntangleOptions without;
  without.planar_rings = 0;
  without.normal_bound = 0;
  FinestUntangleOptions with = without;
  with.normal_bound = 0.1;
  const Run r0 = untangle(t, tree, start, without, 1);
  const Run r1 = untangle(t, tree, start, with, 1);
  WARN("facing against the input " << against0 << ": on-surface moves only " << r0.st.against_after
                                   << ", with zero detail " << r1.st.against_after << " (cluster moves "
                                   << r1.st.zero_detail_moves << ", single " << r1.st.normal_line_moves
                                   << "); pairs " << pairs0.size() << " -> " << r0.st.pairs_after << ", "
                                   << r1.st.pairs_after);
  CHECK(r0.st.against_after == 27);
  CHECK(r1.st.zero_detail_moves > 0);
  CHECK(r1.st.against_after == 0);

  const std::vector<Vec3> p1 = finest_points(t, r1.f);
  CHECK(count_against(t, tree, p1) == 0);
  size_t moved = 0, normal = 0, off = 0;
  for (uint32_t e = 0; e < E; ++e) {
    if (p1[Vj + e] == p0[Vj + e]) continue;
    ++moved;
    const PierceResult& r = r1.f.pr[e];
    const double len = norm(coarse[lev.edges[e].a] - coarse[lev.edges[e].c]);
    if (!r1.f.normal[e]) {  // moved in the first round, onto the input
      CHECK(norm(tree.closest_point(r1.f.place[e]) - r1.f.place[e]) < 1e-12);
      continue;
    }
    ++normal;
    CHECK(norm(r.s + r.n * r.q_offset - r.q) < 1e-12);
    const double d = norm(tree.closest_point(r.q) - r.q);
    CHECK(d <= 0.1 * len);
    off += d > 1e-6 * len;
  }
  WARN("moved " << moved << ", of them normal " << normal << " (off the input " << off << ")");
  CHECK(moved == r1.st.moved);
  CHECK(normal > moved / 2);
  CHECK(off > 0);
  const auto pairs1 = self_intersecting_face_pairs(TriMesh{p1, t.h.levels[kLevels].faces});
  CHECK(pairs1.size() == r1.st.pairs_after);
  CHECK(std::includes(pairs0.begin(), pairs0.end(), pairs1.begin(), pairs1.end()));

  const Run r2 = untangle(t, tree, start, with, 2);
  CHECK(finest_points(t, r2.f) == p1);
  CHECK(r2.f.normal == r1.f.normal);
  CHECK(r2.st.zero_detail_moves == r1.st.zero_detail_moves);
  CHECK(r2.st.against_after == r1.st.against_after);
  CHECK(r2.st.pairs_after == r1.st.pairs_after);

  // normalize_rest: after the same sweeps, each vertex still off its normal
  // line and beside no flip tries its line: the sweeps' moves and flips stay,
  // every vertex it takes becomes normal within the bound, no pair is new;
  // 1 and 2 threads agree.
  FinestUntangleOptions rest = with;
  rest.normalize_rest = true;
  const Run r3 = untangle(t, tree, start, rest, 1);
  CHECK(r3.st.zero_detail_moves == r1.st.zero_detail_moves);
  CHECK(r3.st.against_after == r1.st.against_after);
  CHECK(r3.st.pairs_after <= r1.st.pairs_after);
  CHECK(r3.st.normalized > 0);
  size_t normal1 = 0, normal3 = 0;
  for (uint32_t e = 0; e < E; ++e) {
    normal1 += r1.f.normal[e], normal3 += r3.f.normal[e];
    if (!r3.f.normal[e] || r1.f.normal[e]) continue;
    const PierceResult& r = r3.f.pr[e];
    CHECK(norm(r.s + r.n * r.q_offset - r.q) < 1e-12);
    CHECK(norm(tree.closest_point(r.q) - r.q) <= 0.1 * norm(coarse[lev.edges[e].a] - coarse[lev.edges[e].c]));
  }
  WARN("normalize_rest: normal " << normal1 << " -> " << normal3 << " of " << E << " (normalized "
                                 << r3.st.normalized << ")");
  CHECK(normal3 == normal1 + r3.st.normalized);
  const std::vector<Vec3> p3 = finest_points(t, r3.f);
  CHECK(count_against(t, tree, p3) == r3.st.against_after);
  const auto pairs3 = self_intersecting_face_pairs(TriMesh{p3, t.h.levels[kLevels].faces});
  CHECK(pairs3.size() == r3.st.pairs_after);
  CHECK(std::includes(pairs0.begin(), pairs0.end(), pairs3.begin(), pairs3.end()));
  const Run r4 = untangle(t, tree, start, rest, 2);
  CHECK(finest_points(t, r4.f) == p3);
  CHECK(r4.f.normal == r3.f.normal);
}
