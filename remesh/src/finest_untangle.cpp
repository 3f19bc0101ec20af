// The finest-level untangling pass after stage 7 (finest_untangle.h). Guskov,
// Vidimče, Sweldens, Schröder, "Normal Meshes" (SIGGRAPH 2000), §3, relax
// normality where needed ("we relax the definition of normal meshes some and
// allow a small number of cases where the new points do not lie in the normal
// direction"); which vertices give it up here and where they go — tangential
// Laplacian smoothing projected onto the input, singly and by clusters, the
// parametric midpoint, the Butterfly point's and the edge midpoint's closest
// points, kept only where fewer faces flip and no intersecting pair is new —
// is ours. The planar re-placement of a cluster is Tutte's barycentric
// embedding (Tutte, "How to draw a graph", 1963) in a plane tangent to the
// input, with the cluster's ring fixed. The second round's normal-line moves
// (FinestUntangleOptions::normal_bound) keep the paper's normality instead:
// a vertex at its Butterfly point or elsewhere on its normal line is a normal
// vertex whose detail is one scalar (§3), bounded off the surface.
#include "finest_untangle.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <utility>

#include "nmc/remesh/self_intersections.h"
#include "parallel_for.h"

namespace nmc::detail {

bool faces_against_input(const TriMesh& input, const InputTree& tree, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = cross(b - a, c - a);
  if (!(squared_norm(n) > 0)) return false;
  const Face& g = input.faces[tree.closest_face((a + b + c) / 3.0)];
  const Vec3 &p = input.points[g[0]], &q = input.points[g[1]], &r = input.points[g[2]];
  return dot(n, cross(q - p, r - p)) < 0;
}

namespace {

using FacePairs = std::vector<std::pair<uint32_t, uint32_t>>;

constexpr uint32_t kNoCluster = UINT32_MAX;

// The surface points a vertex tries: the closest to its 1-ring's centroid, the
// parametric midpoint's, the closest to the Butterfly point and (as
// repair_flips in normal_remesh.cpp) the closest to its parent edge's midpoint.
// Measured at 4 levels (flipped faces, intersections off): the fourth takes
// armadillo 45 -> 44, femur 132 -> 131; the centroid itself (off the surface)
// as a fifth femur 131 -> 119, armadillo 43, not taken (the repair_flips
// comment: off-surface points cost RMS and Hausdorff elsewhere).
constexpr int kCandidates = 4;

// With FinestUntangleOptions::line_hits: at most this many other hits of the
// vertex's normal line (nearest the Butterfly point first).
constexpr int kLineHits = 4;

// PairsNear indexes the faces within this many cells (two mean edges each)
// of the faces around the first targets; a test reaching past them tests the
// whole level (correct, slow).
constexpr int kFocusMargin = 3;

// Gauss–Seidel sweeps of the planar convex-combination solve (it stops
// earlier once no point moves more than 1e-6 of the cluster's mean edge).
constexpr int kPlanarSweeps = 200;

bool same_point(const Vec3& p, const Vec3& q) { return p.x == q.x && p.y == q.y && p.z == q.z; }

// Marks the new vertices (index - Vj) of the faces of `next` facing against
// the input, grown by `rings` - 1 rings of new vertices.
std::vector<uint8_t> new_vertices_near_against(const Level& next, uint32_t Vj, uint32_t E,
                                               const std::vector<uint8_t>& against, int rings) {
  std::vector<uint8_t> mark(E, 0);
  for (uint32_t f = 0; f < next.face_count(); ++f)
    if (against[f])
      for (uint32_t u : next.faces[f])
        if (u >= Vj) mark[u - Vj] = 1;
  for (int r = 1; r < rings; ++r) {
    std::vector<uint8_t> grown = mark;
    for (uint32_t e = 0; e < E; ++e)
      if (mark[e])
        for (uint32_t k = 0; k < next.valence(Vj + e); ++k) {
          const uint32_t u = next.ring_of(Vj + e)[k];
          if (u >= Vj) grown[u - Vj] = 1;
        }
    mark = std::move(grown);
  }
  return mark;
}

// The connected clusters (through edges of `next`) of the marked new
// vertices, each from its lowest index, in index order.
std::vector<std::vector<uint32_t>> marked_clusters(const Level& next, uint32_t Vj, uint32_t E,
                                                   const std::vector<uint8_t>& mark) {
  std::vector<std::vector<uint32_t>> clusters;
  std::vector<uint8_t> done(E, 0);
  for (uint32_t e0 = 0; e0 < E; ++e0) {
    if (!mark[e0] || done[e0]) continue;
    clusters.emplace_back(1, e0);
    std::vector<uint32_t>& members = clusters.back();
    done[e0] = 1;
    for (size_t i = 0; i < members.size(); ++i) {
      const uint32_t u = Vj + members[i];
      for (uint32_t k = 0; k < next.valence(u); ++k) {
        const uint32_t w = next.ring_of(u)[k];
        if (w < Vj || !mark[w - Vj] || done[w - Vj]) continue;
        done[w - Vj] = 1;
        members.push_back(w - Vj);
      }
    }
  }
  return clusters;
}

// FinestUntangleOptions::normal_bound: the points of a vertex's normal line
// s + t·n it tries alone, besides the Butterfly point s (t = 0): half its
// present offset and the line's point nearest the input (alternating
// projections from its present point).
constexpr int kNormalCandidates = 3;

// The fractions of its present offset along its normal line each vertex of a
// zero-detail cluster takes, tried in order (0: the Butterfly points).
constexpr double kClusterFractions[] = {0.0, 0.5};

}  // namespace

FinestUntangleStats untangle_level(const TriMesh& input, const InputTree& tree, const Level& lev,
                                   const Level& next, const std::vector<Vec3>& points,
                                   std::vector<PierceResult>& pr, const NewVertexFaces& around,
                                   std::vector<uint8_t>& normal, std::vector<Vec3>& place,
                                   std::vector<uint8_t> against, const FinestUntangleOptions& options, int threads) {
  FinestUntangleStats st;
  const bool normal_moves = options.normal_bound > 0;
  const bool normalize_rest = normal_moves && options.normalize_rest;
  const uint32_t Vj = lev.vertex_count, E = lev.edge_count(), nF = next.face_count();
  TriMesh mesh{std::vector<Vec3>(next.vertex_count), next.faces};
  for (uint32_t v = 0; v < next.vertex_count; ++v)
    mesh.points[v] = v < Vj ? points[v] : normal[v - Vj] ? pr[v - Vj].q : place[v - Vj];
  const std::vector<Vec3> original = mesh.points;
  auto face_against = [&](uint32_t f) {
    const Face& F = mesh.faces[f];
    return faces_against_input(input, tree, mesh.points[F[0]], mesh.points[F[1]], mesh.points[F[2]]);
  };
  for (uint32_t f = 0; f < nF; ++f) {
    if (!against[f]) continue;
    ++st.against_before;
    const Face& P = lev.faces[f >> 2];
    st.against_parent_against += faces_against_input(input, tree, points[P[0]], points[P[1]], points[P[2]]);
  }
  // pair_count[f]: the intersecting pairs face f is in.
  std::vector<uint32_t> pair_count(nF, 0);
  if (options.intersections) {
    const FacePairs all = self_intersecting_face_pairs(mesh, threads);
    st.pairs_before = st.pairs_after = all.size();
    for (const auto& [f, g] : all) ++pair_count[f], ++pair_count[g];
  }
  const std::vector<uint32_t>& start = around.start;  // the faces around finest vertex Vj + e:
  const std::vector<uint32_t>& items = around.items;  // items[start[e]] .. items[start[e + 1] - 1]
  // Cells twice the mean edge: a face box meets at most 8 of them.
  double edge_sum = 0;
  for (const Face& F : mesh.faces) edge_sum += norm(mesh.points[F[1]] - mesh.points[F[0]]);
  std::vector<uint32_t> focus;  // the faces around the vertices the sweeps may move first
  {
    std::vector<uint8_t> in(nF, 0);
    for (uint32_t f = 0; f < nF; ++f)
      if (against[f] || pair_count[f] > 0)
        for (uint32_t v : next.faces[f])
          if (v >= Vj)
            for (uint32_t i = start[v - Vj]; i < start[v - Vj + 1]; ++i) in[items[i]] = 1;
    if (normalize_rest)
      for (uint32_t e = 0; e < E; ++e)
        if (!normal[e])
          for (uint32_t i = start[e]; i < start[e + 1]; ++i) in[items[i]] = 1;
    for (uint32_t f = 0; f < nF; ++f)
      if (in[f]) focus.push_back(f);
  }
  if (focus.empty()) {
    st.against_after = st.against_before;
    return st;
  }
  PairsNear near(mesh, 2 * edge_sum / double(std::max<uint32_t>(nF, 1)), focus, kFocusMargin);
  // The farthest centroid of `faces` from the input.
  auto deviation = [&](const std::vector<uint32_t>& faces) {
    double worst = 0;
    for (uint32_t f : faces) {
      const Face& F = mesh.faces[f];
      const Vec3 c = (mesh.points[F[0]] + mesh.points[F[1]] + mesh.points[F[2]]) / 3.0;
      worst = std::max(worst, norm(tree.closest_point(c) - c));
    }
    return worst;
  };
  auto count_against = [&](const std::vector<uint32_t>& faces) {
    int n = 0;
    for (uint32_t f : faces) n += face_against(f);
    return n;
  };
  // tried[e]: the vertex found no move and nothing around it moved since.
  std::vector<uint8_t> on_line(E, 0);  // the vertex's last single move took a hit of its normal line
  std::vector<uint8_t> tried(E, 0), cluster_tried(E, 0), planar_tried(E, 0);  // the same for the cluster moves
  // zero_tried[r]: the same for the zero-detail clusters grown by r rings.
  std::vector<std::vector<uint8_t>> zero_tried(size_t(std::max(options.zero_detail_rings, 0) + 1), std::vector<uint8_t>(E, 0));
  std::vector<uint8_t> normal_tried(E, 0);  // tried[e], for the normal-line points (normal_bound)
  auto edge_length = [&](uint32_t e) { return norm(points[lev.edges[e].a] - points[lev.edges[e].c]); };
  // FinestUntangleOptions::normal_bound: x within normal_bound·|a − c| of the input.
  auto within_bound = [&](uint32_t e, const Vec3& x) {
    return norm(tree.closest_point(x) - x) <= options.normal_bound * edge_length(e);
  };
  // Whether vertex e may take a normal-line point: not where the aperture
  // rejected its hit (as NormalRemeshOptions::finest_line_tolerance: κ asked
  // for a point of the parameterization there).
  auto may_go_normal = [&](uint32_t e) { return !(pr[e].hit && !pr[e].accepted); };
  // The point of vertex e's normal line nearest the input, from `from`.
  auto nearest_on_line = [&](uint32_t e, const Vec3& from) {
    Vec3 x = pr[e].s + pr[e].n * dot(from - pr[e].s, pr[e].n);
    for (int it = 0; it < 4; ++it) x = pr[e].s + pr[e].n * dot(tree.closest_point(x) - pr[e].s, pr[e].n);
    return x;
  };
  // A move of the vertices around `faces` from `was` is kept only if it adds
  // no intersecting pair; then the records follow it.
  auto keep = [&](const std::vector<uint32_t>& faces, const FacePairs& was, const FacePairs& now) {
    for (const auto& [f, g] : was) --pair_count[f], --pair_count[g];
    for (const auto& [f, g] : now) ++pair_count[f], ++pair_count[g];
    st.pairs_after = st.pairs_after + now.size() - was.size();
    for (uint32_t f : faces) {
      against[f] = face_against(f);
      near.moved(f);
      for (uint32_t u : next.faces[f])
        if (u >= Vj) {
          tried[u - Vj] = cluster_tried[u - Vj] = planar_tried[u - Vj] = normal_tried[u - Vj] = 0;
          for (std::vector<uint8_t>& zt : zero_tried) zt[u - Vj] = 0;
        }
    }
  };
  // Whether one of `members` is not marked in `flags` (tried, nothing moved
  // around it since); marks them all.
  auto first_try = [](const std::vector<uint32_t>& members, std::vector<uint8_t>& flags) {
    bool fresh = false;
    for (uint32_t e : members) {
      fresh = fresh || !flags[e];
      flags[e] = 1;
    }
    return fresh;
  };
  // The faces around the new vertices `members` (each once).
  std::vector<uint8_t> seen(nF, 0);
  auto faces_around = [&](const std::vector<uint32_t>& members, std::vector<uint32_t>& faces) {
    faces.clear();
    for (uint32_t e : members)
      for (uint32_t i = start[e]; i < start[e + 1]; ++i)
        if (!seen[items[i]]) seen[items[i]] = 1, faces.push_back(items[i]);
    for (uint32_t f : faces) seen[f] = 0;
  };
  // A joint move of `members` (already in mesh.points) is kept if fewer of
  // `faces` face against the input than old_count, none ends past dev_limit
  // (with max_deviation) and no intersecting pair is new; the caller puts the
  // points back if not.
  auto keep_joint_move = [&](const std::vector<uint32_t>& members, const std::vector<uint32_t>& faces, int old_count,
                             double dev_limit, const FacePairs& was_pairs) {
    if (!(count_against(faces) < old_count && (options.max_deviation <= 0 || deviation(faces) <= dev_limit)))
      return false;
    const FacePairs p = near.pairs(faces);
    if (!std::includes(was_pairs.begin(), was_pairs.end(), p.begin(), p.end())) return false;
    keep(faces, was_pairs, p);
    for (uint32_t e : members) on_line[e] = 0;
    return true;
  };
  std::vector<uint32_t> ring;
  // With normal_bound, the sweeps run twice: first as without it, then
  // again with the normal-line moves too (what found nothing in the first
  // round and saw nothing move around it since tries only those). Every kept
  // move lowers the faces against the input around it or, as many, the
  // pairs, and adds no pair: the second round ends with no more of either
  // than the first (run alone, the normal moves first took other paths:
  // elephant 4 levels 38 -> 39 flips).
  for (int pass = 0; pass < (normal_moves ? 2 : 1); ++pass) {
    const bool normal_now = pass == 1;
    for (int sweep = 0; sweep < options.sweeps; ++sweep) {
      bool any_move = false;
      // FinestUntangleOptions::normal_bound: each connected cluster of the new
      // vertices of the faces facing against the input (grown by 0, 1, ...,
      // zero_detail_rings rings, in turn) jointly to its Butterfly points, else to half
      // its offsets along the normal lines; a vertex whose point would lie
      // farther than the bound from the input stays. Kept if fewer faces around
      // the cluster face against the input and no pair is new; the moved
      // vertices are normal.
      if (normal_now) {
        std::vector<uint32_t> faces;
        std::vector<Vec3> before;
        std::vector<uint8_t> moved_here;
        for (int rings = 0; rings <= options.zero_detail_rings; ++rings)
        for (const std::vector<uint32_t>& members :
             marked_clusters(next, Vj, E, new_vertices_near_against(next, Vj, E, against, 1 + rings))) {
          if (!first_try(members, zero_tried[size_t(rings)])) continue;
          faces_around(members, faces);
          int old_count = 0;
          for (uint32_t f : faces) old_count += against[f];
          if (old_count == 0) continue;
          const FacePairs was_pairs = near.pairs(faces);
          before.resize(members.size());
          moved_here.assign(members.size(), 0);
          for (size_t i = 0; i < members.size(); ++i) before[i] = mesh.points[Vj + members[i]];
          bool kept = false;
          for (double fraction : kClusterFractions) {
            bool any = false;
            for (size_t i = 0; i < members.size(); ++i) {
              const uint32_t e = members[i];
              const Vec3 x = pr[e].s + pr[e].n * (fraction * dot(before[i] - pr[e].s, pr[e].n));
              moved_here[i] = may_go_normal(e) && !same_point(x, before[i]) && within_bound(e, x);
              mesh.points[Vj + e] = moved_here[i] ? x : before[i];
              any |= moved_here[i] != 0;
            }
            if (any && count_against(faces) < old_count) {
              const FacePairs p = near.pairs(faces);
              if (std::includes(was_pairs.begin(), was_pairs.end(), p.begin(), p.end())) {
                keep(faces, was_pairs, p);
                for (size_t i = 0; i < members.size(); ++i)
                  if (moved_here[i]) on_line[members[i]] = 1;
                kept = true;
                break;
              }
            }
            for (size_t i = 0; i < members.size(); ++i) mesh.points[Vj + members[i]] = before[i];
          }
          if (kept) ++st.zero_detail_moves, any_move = true;
        }
      }
      // One vertex at a time, in index order.
      for (uint32_t e = 0; e < E; ++e) {
        ring.assign(items.begin() + start[e], items.begin() + start[e + 1]);
        bool target = false;
        for (uint32_t f : ring) target |= against[f] || pair_count[f] > 0;
        // In the second round a vertex whose points of the input found
        // nothing, with nothing moved around it since, tries only its
        // normal-line points.
        if (!target || (tried[e] && (!normal_now || normal_tried[e]))) continue;
        const bool surface_too = !tried[e];
        tried[e] = 1;
        if (normal_now) normal_tried[e] = 1;
        const uint32_t v = Vj + e;
        const int now = count_against(ring);
        bool beside_pair = false;
        for (uint32_t f : ring) beside_pair |= pair_count[f] > 0;
        if (now == 0 && !beside_pair) continue;
        FacePairs was_pairs;
        bool was_known = false;
        Vec3 centroid(0, 0, 0);
        for (uint32_t k = 0; k < next.valence(v); ++k) centroid += mesh.points[next.ring_of(v)[k]];
        const Vec3 was = mesh.points[v];
        // kind[k]: 0 a surface point, 1 another hit of the normal line, 2 a
        // normal-line point off the surface (normal_bound; first, so that it
        // wins a tie).
        Vec3 cands[kNormalCandidates + kCandidates + kLineHits];
        uint8_t kind[kNormalCandidates + kCandidates + kLineHits];
        int n_cands = 0;
        if (normal_now && may_go_normal(e)) {
          const Vec3 offs[kNormalCandidates] = {pr[e].s, pr[e].s + pr[e].n * (0.5 * dot(was - pr[e].s, pr[e].n)),
                                                nearest_on_line(e, was)};
          for (const Vec3& x : offs) cands[n_cands] = x, kind[n_cands++] = 2;
        }
        if (surface_too) {
          const Vec3 surface[kCandidates] = {
              tree.closest_point(centroid / double(next.valence(v))), pr[e].mid, tree.closest_point(pr[e].s),
              tree.closest_point((points[lev.edges[e].a] + points[lev.edges[e].c]) * 0.5)};
          for (const Vec3& x : surface) cands[n_cands] = x, kind[n_cands++] = 0;
        }
        if (options.line_hits && surface_too) {
          // The other hits of the vertex's own normal line, nearest its Butterfly point first.
          std::vector<double> ts = tree.line_hits(pr[e].s, pr[e].n);
          std::sort(ts.begin(), ts.end(), [](double x, double y) { return std::fabs(x) < std::fabs(y) || (std::fabs(x) == std::fabs(y) && x < y); });
          int hits = 0;
          for (double t : ts) {
            if (hits++ == kLineHits) break;
            cands[n_cands] = pr[e].s + pr[e].n * t, kind[n_cands++] = 1;
          }
        }
        int best = now, pick = -1;
        size_t best_pairs = SIZE_MAX;  // the pairs now once known
        FacePairs pick_pairs;
        const double len = edge_length(e);
        const double reach = options.max_shift * len;
        double dev_limit = -1;  // once known
        for (int k = 0; k < n_cands; ++k) {
          if (same_point(cands[k], was)) continue;
          if (kind[k] == 2 ? !within_bound(e, cands[k])
                           : options.max_shift > 0 && !(norm(cands[k] - original[v]) <= reach))
            continue;
          mesh.points[v] = cands[k];
          const int n = count_against(ring);
          if (n > best || (n == best && !beside_pair)) continue;
          if (options.max_deviation > 0 && kind[k] != 2) {
            if (dev_limit < 0) {
              const Vec3 trial = mesh.points[v];
              mesh.points[v] = was;
              dev_limit = std::max(deviation(ring), options.max_deviation * len);
              mesh.points[v] = trial;
            }
            if (!(deviation(ring) <= dev_limit)) continue;
          }
          if (!was_known) {
            mesh.points[v] = was;
            was_pairs = near.pairs(ring);
            mesh.points[v] = cands[k];
            was_known = true;
          }
          FacePairs p = near.pairs(ring);
          if (!std::includes(was_pairs.begin(), was_pairs.end(), p.begin(), p.end())) continue;  // a new pair
          if (best_pairs == SIZE_MAX) best_pairs = was_pairs.size();
          if (n < best || p.size() < best_pairs) best = n, best_pairs = p.size(), pick = k, pick_pairs = std::move(p);
        }
        mesh.points[v] = pick < 0 ? was : cands[pick];
        if (pick < 0) continue;
        on_line[e] = kind[pick] != 0;
        st.normal_line_moves += kind[pick] == 2;
        keep(ring, was_pairs, pick_pairs);
        any_move = true;
      }
      // Where faces still face against the input, the finest vertices around
      // them and their finest neighbours are smoothed jointly (Jacobi rounds of
      // the tangential Laplacian step above): a fold needs its vertices moved
      // together, no single move lowers its count. Each connected cluster, in
      // order, keeps the result if fewer of the faces around it then face
      // against the input and no intersecting pair is added.
      if (options.cluster_rounds > 0) {
        const std::vector<std::vector<uint32_t>> clusters =
            marked_clusters(next, Vj, E, new_vertices_near_against(next, Vj, E, against, 2));
        std::vector<uint32_t> S;  // the clusters' vertices one after another
        for (const std::vector<uint32_t>& members : clusters) S.insert(S.end(), members.begin(), members.end());
        std::vector<Vec3> work = mesh.points, smoothed(S.size());
        for (int round = 0; round < options.cluster_rounds; ++round) {
          parallel_for(S.size(), threads, [&](size_t i) {
            const uint32_t u = Vj + S[i];
            Vec3 c(0, 0, 0);
            for (uint32_t k = 0; k < next.valence(u); ++k) c += work[next.ring_of(u)[k]];
            smoothed[i] = tree.closest_point(c / double(next.valence(u)));
          });
          for (size_t i = 0; i < S.size(); ++i) work[Vj + S[i]] = smoothed[i];
        }
        std::vector<uint32_t> faces;
        for (const std::vector<uint32_t>& members : clusters) {
          if (!first_try(members, cluster_tried)) continue;
          faces_around(members, faces);
          int old_count = 0;
          for (uint32_t f : faces) old_count += against[f];
          const FacePairs was_pairs = near.pairs(faces);
          double dev_limit = 0;  // from the faces as they are, before the smoothed points go in
          if (options.max_deviation > 0) {
            double edge = 0;
            for (uint32_t e : members) edge += edge_length(e);
            dev_limit = std::max(deviation(faces), options.max_deviation * edge / double(members.size()));
          }
          for (uint32_t e : members) std::swap(mesh.points[Vj + e], work[Vj + e]);
          if (!keep_joint_move(members, faces, old_count, dev_limit, was_pairs)) {
            for (uint32_t e : members) std::swap(mesh.points[Vj + e], work[Vj + e]);
            continue;
          }
          any_move = true;
        }
      }
      // Where faces still face against the input, the new vertices within
      // options.planar_rings rings of them are re-placed by a convex-combination
      // solve (Tutte's barycentric embedding) in the plane normal to the input
      // there, every other vertex fixed at its projection, then lifted back
      // along that normal onto the input (the hit nearest each vertex's old
      // height, else the closest point). Kept as the clusters above.
      if (options.planar_rings > 0) {
        std::vector<uint32_t> slot(next.vertex_count, kNoCluster);  // index in the current cluster
        std::vector<uint32_t> faces;
        for (const std::vector<uint32_t>& members :
             marked_clusters(next, Vj, E, new_vertices_near_against(next, Vj, E, against, options.planar_rings))) {
          if (!first_try(members, planar_tried)) continue;
          faces_around(members, faces);
          int old_count = 0;
          for (uint32_t f : faces) old_count += against[f];
          if (old_count == 0) continue;
          // The plane: normal the mean of the input's unit normals at the members.
          Vec3 n(0, 0, 0), o(0, 0, 0);
          double edge = 0;
          for (uint32_t e : members) {
            const Vec3& x = mesh.points[Vj + e];
            const Face& g = input.faces[tree.closest_face(x)];
            const Vec3 gn = cross(input.points[g[1]] - input.points[g[0]], input.points[g[2]] - input.points[g[0]]);
            if (squared_norm(gn) > 0) n += gn / norm(gn);
            o += x;
            edge += edge_length(e);
          }
          if (!(squared_norm(n) > 0)) continue;
          n = n / norm(n);
          o = o / double(members.size());
          edge /= double(members.size());
          const Vec3 t1 = std::fabs(n.x) < 0.9 ? cross(n, Vec3(1, 0, 0)) : cross(n, Vec3(0, 1, 0));
          const Vec3 a1 = t1 / norm(t1), a2 = cross(n, a1);
          for (size_t i = 0; i < members.size(); ++i) slot[Vj + members[i]] = uint32_t(i);
          std::vector<double> zx(members.size()), zy(members.size());
          for (size_t i = 0; i < members.size(); ++i) {
            const Vec3 d = mesh.points[Vj + members[i]] - o;
            zx[i] = dot(d, a1), zy[i] = dot(d, a2);
          }
          for (int it = 0; it < kPlanarSweeps; ++it) {
            double step = 0;
            for (size_t i = 0; i < members.size(); ++i) {
              const uint32_t u = Vj + members[i];
              double sx = 0, sy = 0;
              for (uint32_t k = 0; k < next.valence(u); ++k) {
                const uint32_t w = next.ring_of(u)[k];
                if (slot[w] != kNoCluster) {
                  sx += zx[slot[w]], sy += zy[slot[w]];
                } else {
                  const Vec3 d = mesh.points[w] - o;
                  sx += dot(d, a1), sy += dot(d, a2);
                }
              }
              sx /= double(next.valence(u)), sy /= double(next.valence(u));
              step = std::max(step, std::fabs(sx - zx[i]) + std::fabs(sy - zy[i]));
              zx[i] = sx, zy[i] = sy;
            }
            if (step <= 1e-6 * edge) break;
          }
          const double dev_limit = options.max_deviation > 0
                                       ? std::max(deviation(faces), options.max_deviation * edge)
                                       : 0;
          const FacePairs was_pairs = near.pairs(faces);
          std::vector<Vec3> before(members.size());
          for (size_t i = 0; i < members.size(); ++i) {
            const uint32_t u = Vj + members[i];
            before[i] = mesh.points[u];
            const double h = dot(before[i] - o, n);
            const Vec3 p = o + a1 * zx[i] + a2 * zy[i];
            double best = INFINITY;
            for (double t : tree.line_hits(p, n))
              if (std::fabs(t - h) < std::fabs(best - h) || (std::fabs(t - h) == std::fabs(best - h) && t < best)) best = t;
            mesh.points[u] = std::isfinite(best) ? p + n * best : tree.closest_point(p + n * h);
          }
          for (uint32_t e : members) slot[Vj + e] = kNoCluster;
          if (!keep_joint_move(members, faces, old_count, dev_limit, was_pairs)) {
            for (size_t i = 0; i < members.size(); ++i) mesh.points[Vj + members[i]] = before[i];
            continue;
          }
          ++st.planar_moves;
          any_move = true;
        }
      }
      if (!any_move) break;
    }
  }
  // FinestUntangleOptions::normalize_rest: each vertex still non-normal and
  // beside no face facing against the input tries its normal line's point
  // nearest the input, then its Butterfly point, within the bound; it takes
  // the first that turns no face around it against the input and adds no pair.
  if (normalize_rest)
    for (uint32_t e = 0; e < E; ++e) {
      const uint32_t v = Vj + e;
      if ((same_point(mesh.points[v], original[v]) ? normal[e] != 0 : on_line[e] != 0) || !may_go_normal(e)) continue;
      ring.assign(items.begin() + start[e], items.begin() + start[e + 1]);
      if (count_against(ring) > 0) continue;
      const Vec3 was = mesh.points[v];
      const Vec3 cands[2] = {nearest_on_line(e, was), pr[e].s};
      FacePairs was_pairs;
      bool was_known = false, took = false;
      for (const Vec3& x : cands) {
        if (same_point(x, was) || !within_bound(e, x)) continue;
        mesh.points[v] = x;
        if (count_against(ring) > 0) continue;
        if (!was_known) {
          mesh.points[v] = was;
          was_pairs = near.pairs(ring);
          mesh.points[v] = x;
          was_known = true;
        }
        const FacePairs p = near.pairs(ring);
        if (!std::includes(was_pairs.begin(), was_pairs.end(), p.begin(), p.end())) continue;
        keep(ring, was_pairs, p);
        on_line[e] = 1;
        ++st.normalized;
        took = true;
        break;
      }
      if (!took) mesh.points[v] = was;
    }
  for (uint32_t e = 0; e < E; ++e) {
    const uint32_t v = Vj + e;
    if (same_point(mesh.points[v], original[v])) continue;
    ++st.moved;
    const Vec3 d = mesh.points[v] - pr[e].s;
    if (on_line[e]) {
      // Still on its normal line: a normal vertex at another hit.
      normal[e] = 1;
      pr[e].q = mesh.points[v];
      pr[e].q_offset = dot(d, pr[e].n);
      ++st.line_moves;
      continue;
    }
    normal[e] = 0;
    place[e] = mesh.points[v];
  }
  for (uint8_t x : against) st.against_after += x;
  return st;
}

}  // namespace nmc::detail
