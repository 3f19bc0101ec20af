// Stage 1 of Guskov, Vidimče, Sweldens, Schröder, "Normal Meshes" (SIGGRAPH
// 2000, §3): Garland–Heckbert half-edge simplification (OpenMesh
// ModQuadricT) with MAPS bookkeeping (ModMapsT, maps_module.hh) in levels of
// independent sets, as MAPS removes one maximal independent set per level
// (Lee et al., "MAPS", SIGGRAPH 1998). Each connected component is
// simplified on its own; the results are merged into one base domain.
// OpenMesh's VectorT leaves its elements uninitialised by design, which GCC
// flags when properties are default-constructed; not our code to fix.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModIndependentSetsT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include "maps_module.hh"
#pragma GCC diagnostic pop
#include <algorithm>
#include <array>
#include <chrono>
#include <functional>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <tuple>
#include "nmc/remesh/base_domain.h"
#include "nmc/remesh/base_flips.h"
#include "base_deviation.h"

namespace nmc {
namespace {

using maps::MapsMesh;
using maps::MapsState;
constexpr uint32_t kNone = 0xffffffffu;

struct Component {
  std::vector<uint32_t> verts;  // input vertex ids, increasing
  std::vector<uint32_t> faces;  // input face ids
  int euler = 0;
};

std::vector<Component> find_components(const TriMesh& mesh) {
  std::vector<uint32_t> parent(mesh.points.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto root = [&](uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const Face& f : mesh.faces)
    for (int k = 1; k < 3; ++k) parent[root(f[k])] = root(f[0]);
  std::vector<int> id(mesh.points.size(), -1);
  std::vector<Component> comps;
  for (uint32_t f = 0; f < mesh.faces.size(); ++f) {
    const uint32_t r = root(mesh.faces[f][0]);
    if (id[r] < 0) {
      id[r] = int(comps.size());
      comps.emplace_back();
    }
    comps[id[r]].faces.push_back(f);
  }
  for (uint32_t v = 0; v < mesh.points.size(); ++v)
    if (id[root(v)] >= 0) comps[id[root(v)]].verts.push_back(v);
  for (Component& c : comps) c.euler = int(c.verts.size()) - int(c.faces.size()) / 2;  // closed: E = 3F/2
  return comps;
}

// Fewest vertices a triangulation of genus g can have (Heawood; 4 for g = 0).
size_t min_vertices_for_genus(int genus) {
  if (genus <= 0) return 4;
  return size_t(std::ceil((7.0 + std::sqrt(1.0 + 48.0 * genus)) / 2.0));
}

// One component at one level: the level mesh and the map of the component's
// vertices onto it (indices local to the component).
struct LevelExtract {
  int pass = 0;                  // passes done when extracted
  std::vector<Face> faces;       // into verts
  std::vector<uint32_t> verts;   // input vertex ids
  std::vector<BaryPoint> param;  // per component vertex
};

LevelExtract extract_level(const MapsMesh& m, const MapsState& st, const std::vector<uint32_t>& to_input) {
  LevelExtract out;
  std::vector<uint32_t> vmap(m.n_vertices(), kNone);
  for (auto v : m.vertices())
    if (!m.status(v).deleted()) {
      vmap[v.idx()] = uint32_t(out.verts.size());
      out.verts.push_back(to_input[v.idx()]);
    }
  std::vector<uint32_t> fmap(m.n_faces(), kNone);
  for (auto f : m.faces()) {
    if (m.status(f).deleted()) continue;
    fmap[f.idx()] = uint32_t(out.faces.size());
    Face F{};
    int i = 0;
    for (auto v : m.fv_range(f)) F[i++] = vmap[v.idx()];
    out.faces.push_back(F);
  }
  out.param.resize(m.n_vertices());
  // By index: OpenMesh's vertices() range skips deleted (removed) vertices.
  for (size_t vi = 0; vi < m.n_vertices(); ++vi) {
    const MapsMesh::VertexHandle v{int(vi)};
    BaryPoint& p = out.param[v.idx()];
    const maps::Assignment& a = st.assign[v.idx()];
    if (a.face < 0) {  // still in the mesh: a corner of one of its faces
      for (auto f : m.vf_range(v)) {
        if (m.status(f).deleted()) continue;
        p.face = fmap[f.idx()];
        const Face& F = out.faces[p.face];
        for (int c = 0; c < 3; ++c) p.b[c] = F[c] == vmap[v.idx()] ? 1.0 : 0.0;
        break;
      }
      continue;
    }
    p.face = fmap[a.face];
    const Face& F = out.faces[p.face];
    p.b[0] = p.b[1] = p.b[2] = 0;
    for (int j = 0; j < 3; ++j)
      for (int c = 0; c < 3; ++c)
        if (F[c] == vmap[a.tri[j]]) p.b[c] += a.b[j];
  }
  return out;
}

// A level of a component's simplification as a base domain of the
// component (`local`: its mesh in its own vertex numbering, which is the
// MapsMesh's), without curves.
BaseDomain level_domain(const TriMesh& local, const LevelExtract& e) {
  BaseDomain d;
  for (uint32_t v : e.verts) d.base.points.push_back(local.points[v]);
  d.base.faces = e.faces;
  d.base_to_input = e.verts;
  d.input_to_base.assign(local.points.size(), BaseDomain::kNotBase);
  for (uint32_t b = 0; b < e.verts.size(); ++b) d.input_to_base[e.verts[b]] = b;
  d.input_param = e.param;
  return d;
}

// BaseDomainOptions::flip_after_stall: flips edges of the level mesh `m`
// with the remesher's base-flip pass (improve_base_shape) run on the level
// as a base domain of the component (`local`: the component's mesh in its
// own vertex numbering, which is m's), then replays the kept flips on m and
// re-assigns the points of the faces they changed. Returns the flips made.
template <class Module>
size_t flip_level(const TriMesh& local, MapsMesh& m, MapsState& st, Module& maps, double min_gain) {
  std::vector<uint32_t> identity(m.n_vertices());
  std::iota(identity.begin(), identity.end(), 0u);
  const LevelExtract e = extract_level(m, st, identity);
  BaseDomain d = level_domain(local, e);
  BaseFlipOptions fo;
  fo.min_gain = min_gain;
  BaseFlipStats fs;
  if (!improve_base_shape(local, d, fo, &fs).is_ok() || fs.kept.empty()) return 0;
  for (const auto& [a, c] : fs.kept) {
    const auto h = m.find_halfedge(MapsMesh::VertexHandle(int(e.verts[a])), MapsMesh::VertexHandle(int(e.verts[c])));
    if (!h.is_valid() || !m.is_flip_ok(m.edge_handle(h))) {
      ++st.inconsistent;
      return 0;
    }
    m.flip(m.edge_handle(h));
  }
  // The level faces whose corners changed, and their faces in m now.
  auto sorted = [&](const Face& F) {
    std::array<uint32_t, 3> t{e.verts[F[0]], e.verts[F[1]], e.verts[F[2]]};
    std::sort(t.begin(), t.end());
    return t;
  };
  std::vector<std::pair<std::array<uint32_t, 3>, int>> faces_now;
  for (auto f : m.faces()) {
    if (m.status(f).deleted()) continue;
    std::array<uint32_t, 3> t{};
    int i = 0;
    for (auto v : m.fv_range(f)) t[i++] = uint32_t(v.idx());
    std::sort(t.begin(), t.end());
    faces_now.push_back({t, f.idx()});
  }
  std::sort(faces_now.begin(), faces_now.end());
  std::vector<int> handle_of(e.faces.size(), -1);  // level face -> m's face, for the changed ones
  for (size_t f = 0; f < e.faces.size(); ++f) {
    if (sorted(e.faces[f]) == sorted(d.base.faces[f])) continue;
    const auto key = sorted(d.base.faces[f]);
    const auto it = std::lower_bound(faces_now.begin(), faces_now.end(), std::make_pair(key, -1));
    if (it == faces_now.end() || it->first != key) {
      ++st.inconsistent;
      return 0;
    }
    handle_of[f] = it->second;
    st.carried[size_t(it->second)].clear();
    st.face_mass[size_t(it->second)] = 0;
  }
  for (uint32_t v = 0; v < st.assign.size(); ++v) {
    maps::Assignment& a = st.assign[v];
    const BaryPoint& p = d.input_param[v];
    if (a.face < 0 || handle_of[p.face] < 0) continue;
    a.face = handle_of[p.face];
    for (int k = 0; k < 3; ++k) a.tri[k] = e.verts[d.base.faces[p.face][k]], a.b[k] = p.b[k];
    st.carried[size_t(a.face)].push_back(v);
    st.face_mass[size_t(a.face)] += st.mass[v];
  }
  if (m.has_face_normals())
    for (int f : handle_of)
      if (f >= 0) m.set_normal(MapsMesh::FaceHandle(f), m.calc_face_normal(MapsMesh::FaceHandle(f)));
  // Every ring around the flipped faces changed: as after a collapse.
  ++st.collapses;
  for (size_t f = 0; f < e.faces.size(); ++f)
    if (handle_of[f] >= 0)
      for (uint32_t c : d.base.faces[f]) st.changed[e.verts[c]] = st.collapses;
  maps.forget();
  return fs.kept.size();
}

struct ComponentResult {
  std::vector<LevelExtract> levels;  // after each pass; the last is the base
  int passes = 0;
  int max_relax = 0;  // most relaxed threshold step used
  size_t inconsistent = 0;
  bool stalled = false;                  // stopped above the target: no legal collapse left
  size_t stall_flips = 0;                // BaseDomainOptions::flip_after_stall
  std::array<size_t, 16> stall_refusals{};  // refusals by test in that last pass
  size_t target = 0;                     // what the run aimed at
  bool short_of_bound = false;           // grow_component found no size within its bound
};

// The component's mesh in its own vertex numbering (comp.verts[i] -> i),
// which is the MapsMesh's.
TriMesh component_mesh(const TriMesh& input, const Component& comp) {
  TriMesh out;
  std::vector<uint32_t> local(input.points.size(), kNone);
  for (uint32_t i = 0; i < comp.verts.size(); ++i) {
    local[comp.verts[i]] = i;
    out.points.push_back(input.points[comp.verts[i]]);
  }
  for (uint32_t f : comp.faces)
    out.faces.push_back({local[input.faces[f][0]], local[input.faces[f][1]], local[input.faces[f][2]]});
  return out;
}

// What a run stopped at some size returns, less the levels before its base:
// those are the first `earlier_levels` of the watched run's own levels.
struct ResultHere {
  ComponentResult result;  // levels: its base only, in the component's own numbering
  size_t earlier_levels = 0;
};

// Sees the simplification after every collapse that leaves at most `from`
// vertices (the automatic size's candidates): the MAPS state and, on demand,
// what a run to this size would return.
struct SizeWatch {
  size_t from = 0;
  std::function<void(size_t vertices, const MapsState& st, const std::function<ResultHere()>& here)> see;
};

// base_deviation of the level a MAPS state holds, without extracting it
// (`local`, `mass`: the component's mesh and vertex masses in its own
// numbering): a removed vertex is at its barycentrics on its face's corners,
// a vertex still in the level at distance 0.
double level_deviation(const MapsState& st, const TriMesh& local, const std::vector<double>& mass) {
  double sum = 0, weight = 0;
  for (size_t v = 0; v < local.points.size(); ++v) {
    const maps::Assignment& a = st.assign[v];
    if (a.face < 0) {
      weight += mass[v];
      continue;
    }
    double r = 0;
    if (!relative_distance(local.points[a.tri[0]], local.points[a.tri[1]], local.points[a.tri[2]], a.b.data(),
                           local.points[v], r))
      continue;
    sum += mass[v] * r * r;
    weight += mass[v];
  }
  return weight > 0 ? std::sqrt(sum / weight) : 0.0;
}

// stops: larger targets (descending); (*stop_results)[i] gets what a run to
// stops[i] would return (the simplification does not depend on the target
// when the area terms are off).
ComponentResult simplify_component(const TriMesh& input, const Component& comp, size_t target,
                                   const BaseDomainOptions& opt, const std::vector<size_t>& stops = {},
                                   std::vector<ComponentResult>* stop_results = nullptr,
                                   const SizeWatch* watch = nullptr) {
  MapsMesh m;
  std::vector<uint32_t> local(input.points.size(), kNone);
  std::vector<MapsMesh::VertexHandle> vh;
  vh.reserve(comp.verts.size());
  for (uint32_t i = 0; i < comp.verts.size(); ++i) {
    const Vec3& p = input.points[comp.verts[i]];
    local[comp.verts[i]] = i;
    vh.push_back(m.add_vertex(MapsMesh::Point(p.x, p.y, p.z)));
  }
  for (uint32_t f : comp.faces) {
    const Face& F = input.faces[f];
    if (!m.add_face(vh[local[F[0]]], vh[local[F[1]]], vh[local[F[2]]]).is_valid())
      throw std::runtime_error("build_base_domain: input is not a closed oriented manifold");
  }
  // Status flags outlive the decimater (it releases the ones it requested).
  m.request_vertex_status();
  m.request_edge_status();
  m.request_face_status();
  MapsState st;
  // Lumped surface area per vertex and the area a base face should carry.
  st.mass.assign(m.n_vertices(), 0.0);
  double area = 0;
  for (uint32_t f : comp.faces) {
    const Face& F = input.faces[f];
    const double a = 0.5 * norm(cross(input.points[F[1]] - input.points[F[0]], input.points[F[2]] - input.points[F[0]]));
    area += a;
    for (uint32_t v : F) st.mass[local[v]] += a / 3;
  }
  st.init(m.n_vertices(), m.n_faces());
  const double base_faces = std::max(4.0, 2.0 * double(target) - 2.0 * double(comp.euler));
  st.area_target = area / base_faces;
  st.area_weight = opt.area_weight;
  st.area_power = opt.area_power;
  st.min_quality = opt.min_triangle_quality;
  st.min_dot = opt.min_normal_dot;
  st.fan_epsilon = opt.fan_area_epsilon;
  st.repair_rounds = opt.flip_repair_rounds;
  st.id_ties = opt.id_ties;
  st.wide_check = opt.wide_flip_check;
  st.patch_check = opt.refuse_base_flips && opt.refuse_flips;
  st.pass_unchartable = false;  // from the first stall on (pass_unchartable)
  st.retry_charts = 0;  // from the first stall on (retry_charts)
  st.chart_memo = opt.chart_memo;
  st.lag_relax = opt.lag_relax;
  st.fan_chart = false;  // from the first stall on (fan_chart_after_stall)
  st.harmonic_fan_chart = st.weighted_chart = false;  // likewise
  st.max_lag_relax = opt.max_relax_steps;
  st.quality0 = opt.min_triangle_quality;
  st.dot0 = opt.min_normal_dot;
  // The component's triangles, for the per-collapse flip check.
  if (opt.refuse_flips) {
    st.tri_begin.assign(comp.verts.size() + 1, 0);
    for (uint32_t f : comp.faces) {
      const Face& F = input.faces[f];
      st.tris.push_back({local[F[0]], local[F[1]], local[F[2]]});
      st.degenerate.push_back(!(norm(cross(input.points[F[1]] - input.points[F[0]],
                                           input.points[F[2]] - input.points[F[0]])) > 0));
      for (uint32_t v : F) ++st.tri_begin[local[v] + 1];
    }
    for (size_t i = 0; i < comp.verts.size(); ++i) st.tri_begin[i + 1] += st.tri_begin[i];
    st.tri_list.resize(st.tri_begin.back());
    std::vector<uint32_t> fill(st.tri_begin.begin(), st.tri_begin.end() - 1);
    for (uint32_t t = 0; t < st.tris.size(); ++t)
      for (uint32_t v : st.tris[t]) st.tri_list[fill[v]++] = t;
  }

  // BaseDomainOptions::keep_spike_deficit_deg: the spike tips, locked in every pass.
  std::vector<uint32_t> spikes;
  if (opt.keep_spike_deficit_deg > 0) {
    const std::vector<double> deficit = angle_deficits(input);
    for (uint32_t i = 0; i < comp.verts.size(); ++i)
      if (deficit[comp.verts[i]] > opt.keep_spike_deficit_deg * M_PI / 180) spikes.push_back(i);
  }

  ComponentResult res;
  res.target = target;
  // MapsDecimater runs OpenMesh's DecimaterT passes (asking again before
  // each collapse with BaseDomainOptions::recheck).
  auto simplify = [&](auto& dec) {
    maps::ModAreaQuadricT<MapsMesh>::Handle hq;
    OpenMesh::Decimater::ModIndependentSetsT<MapsMesh>::Handle hi;
    maps::ModMapsT<MapsMesh>::Handle hm;
    dec.add(hm);
    dec.add(hi);
    dec.add(hq);
    dec.module(hq).unset_max_err();
    dec.module(hq).set_state(&st);
    dec.module(hm).set_state(&st);
    dec.module(hm).set_priority_module(&dec.module(hq));
    dec.set_parallel(&dec.module(hm), opt.threads);
    if (!dec.initialize()) throw std::runtime_error("build_base_domain: decimater did not initialise");
    size_t nv = m.n_vertices(), last_kept = nv;
    // One pass = one MAPS level: ModIndependentSetsT locks v1 and its ring
    // after each collapse, so the removed vertices form an independent set.
    // When a pass finds no legal collapse, the shape thresholds relax one
    // step (thin parts: a few-sided tube cannot keep adjacent normals within
    // 78°); after a pass that collapsed something they return towards the
    // strict values step by step, so relaxed collapses are only taken where nothing
    // better exists.
    int relax = 0, area_relax = 0;
    static const bool debug = std::getenv("NMC_MAPS_DEBUG") != nullptr;
    // A stop reached: the run to it would end here, its last pass counted.
    size_t next_stop = 0;
    // What a run to `stop_target` ending here returns; the earlier levels
    // only with `earlier`, the base in `to_input`'s numbering.
    auto result_here = [&](int passes_done, size_t stop_target, bool earlier, const std::vector<uint32_t>& to_input) {
      ComponentResult r;
      if (earlier) r.levels = res.levels;
      r.passes = passes_done;
      r.max_relax = std::max(res.max_relax, relax);
      r.inconsistent = st.inconsistent;
      r.stalled = res.stalled;
      r.stall_flips = res.stall_flips;
      r.stall_refusals = res.stall_refusals;
      r.target = stop_target;
      r.levels.push_back(extract_level(m, st, to_input));
      r.levels.back().pass = passes_done;
      return r;
    };
    auto stop_here = [&](int passes_done) {
      (*stop_results)[next_stop] = result_here(passes_done, stops[next_stop], true, comp.verts);
      ++next_stop;
    };
    if (stop_results) {
      stop_results->assign(stops.size(), ComponentResult{});
      while (next_stop < stops.size() && stops[next_stop] >= nv) stop_here(0);
    }
    size_t pass_start = nv;
    TriMesh local_mesh;  // flip_after_stall: the component in m's numbering, built at the first stall
    size_t nv_at_flips = SIZE_MAX;
    std::vector<uint32_t> identity;
    if (watch) {
      identity.resize(comp.verts.size());
      std::iota(identity.begin(), identity.end(), 0u);
    }
    dec.after_collapse = [&](size_t n) {
      while (stop_results && next_stop < stops.size() && pass_start - n == stops[next_stop]) stop_here(res.passes + 1);
      if (watch && pass_start - n <= watch->from)
        watch->see(pass_start - n, st, [&] {
          return ResultHere{result_here(res.passes + 1, pass_start - n, false, identity), res.levels.size()};
        });
    };
    while (nv > target) {
      pass_start = nv;
      for (auto v : m.vertices()) m.status(v).set_locked(false);
      // A locked vertex is never v0 (OpenMesh's is_collapse_legal, maps::legal).
      for (uint32_t v : spikes) m.status(vh[v]).set_locked(true);
      std::fill(std::begin(st.refused), std::end(st.refused), 0);
      std::fill(std::begin(st.flip_kind), std::end(st.flip_kind), 0);
      st.relaxed_thresholds(relax, st.min_quality, st.min_dot);
      st.patch_check = opt.refuse_base_flips && opt.refuse_flips;
      // Beyond the loosest step (BaseDomainOptions::relax_folds_after_stall):
      // no normal-dot test, the base-flip test instead.
      if (relax > opt.max_relax_steps) st.min_dot = -2, st.patch_check = opt.refuse_flips;
      st.area_cap = opt.area_cap * std::pow(opt.area_cap_relax, area_relax);
      st.relax = relax;
      if (st.lag_relax > 1) {
        double sum = 0;
        size_t nf = 0;
        for (auto f : m.faces()) {
          if (m.status(f).deleted()) continue;
          auto fv = m.fv_iter(f);
          const Vec3 a = maps::to_vec(m.point(*fv)), b = maps::to_vec(m.point(*++fv)), c = maps::to_vec(m.point(*++fv));
          sum += 0.5 * norm(cross(b - a, c - a));
          ++nf;
        }
        st.mean_face_area = nf ? sum / double(nf) : 0;
      }
      const size_t n = dec.decimate(nv - target);
      if (n == 0) {
        if (debug) {
          std::fprintf(stderr, "stuck at %zu (target %zu, relax %d, area %d):", nv, target, relax, area_relax);
          for (size_t r : st.refused) std::fprintf(stderr, " %zu", r);
          std::fprintf(stderr, " | flips: flipped still %zu moved %zu, no chart still %zu moved %zu", st.flip_kind[0],
                       st.flip_kind[1], st.flip_kind[2], st.flip_kind[3]);
          std::fprintf(stderr, " | other charts %zu untangled %zu\n", st.other_charts, st.untangled);
        }
        // The area cap gives way first (it is a preference; shape is not).
        if (st.area_cap > 0 && st.refused[15] > 0 && area_relax < opt.max_area_relax_steps) {
          ++area_relax;
          continue;
        }
        // Stalled at the loosest thresholds: other charts for collapses
        // whose z^a chart flips input triangles (BaseDomainOptions::retry_charts).
        if (relax >= opt.max_relax_steps && opt.retry_charts > 0 && st.retry_charts == 0 && st.refused[14] > 0) {
          st.retry_charts = opt.retry_charts;
          continue;
        }
        // Stalled there with param_flip refusals: such a collapse also tries
        // the new fan unfolded isometrically as its chart
        // (BaseDomainOptions::fan_chart_after_stall).
        if (relax >= opt.max_relax_steps && opt.fan_chart_after_stall && !st.fan_chart && st.refused[14] > 0) {
          st.fan_chart = true;
          continue;
        }
        if (relax >= opt.max_relax_steps && opt.harmonic_fan_chart_after_stall && !st.harmonic_fan_chart &&
            st.refused[14] > 0) {
          st.harmonic_fan_chart = true;
          continue;
        }
        if (relax >= opt.max_relax_steps && opt.weighted_chart_after_stall && !st.weighted_chart && st.refused[14] > 0) {
          st.weighted_chart = true;
          continue;
        }
        // Stalled there with param_flip refusals: triangles that had no chart
        // before a collapse no longer refuse it (BaseDomainOptions::pass_unchartable).
        if (relax >= opt.max_relax_steps && opt.pass_unchartable && !st.pass_unchartable && st.refused[14] > 0) {
          st.pass_unchartable = true;
          continue;
        }
        // Still stalled there with param_flip refusals: collapses whose
        // carried points flip get them re-placed by a convex-combination
        // solve (BaseDomainOptions::untangle_after_stall).
        if (relax >= opt.max_relax_steps && opt.untangle_after_stall && !st.untangle && st.refused[14] > 0) {
          st.untangle = true;
          continue;
        }
        // Still stalled there: one more step, only for collapses whose new
        // faces do not oppose the input they carry
        // (BaseDomainOptions::relax_folds_after_stall).
        if (relax == opt.max_relax_steps && opt.relax_folds_after_stall && opt.refuse_flips) {
          ++relax;
          continue;
        }
        // Stalled for good: flip base edges and resume, while the last
        // flips let some collapse through (BaseDomainOptions::flip_after_stall).
        if (relax >= opt.max_relax_steps && opt.flip_after_stall && nv < nv_at_flips) {
          if (local_mesh.faces.empty()) local_mesh = component_mesh(input, comp);
          nv_at_flips = nv;
          const size_t flips = flip_level(local_mesh, m, st, dec.module(hm), opt.stall_flip_min_gain);
          if (debug) std::fprintf(stderr, "stall flips at %zu: %zu\n", nv, flips);
          res.stall_flips += flips;
          if (flips) continue;
        }
        if (relax >= opt.max_relax_steps) {
          std::copy(std::begin(st.refused), std::end(st.refused), res.stall_refusals.begin());
          res.stalled = true;
          break;
        }
        ++relax;
        continue;
      }
      if (debug && relax) std::fprintf(stderr, "relax %d: %zu collapses at %zu\n", relax, n, nv);
      res.max_relax = std::max(res.max_relax, relax);
      relax = std::max(0, relax - 1);  // one step stricter: a stuck pass costs a full heap build
      area_relax = std::max(0, area_relax - 1);
      nv -= n;
      ++res.passes;
      if (opt.keep_snapshots && nv > target && double(nv) <= opt.snapshot_shrink * double(last_kept)) {
        res.levels.push_back(extract_level(m, st, comp.verts));
        res.levels.back().pass = res.passes;
        last_kept = nv;
      }
    }
    for (auto v : m.vertices()) m.status(v).set_locked(false);
    dec.after_collapse = nullptr;
  };
  maps::MapsDecimater dec(m, opt.recheck, opt.lazy_legality);
  simplify(dec);
  res.levels.push_back(extract_level(m, st, comp.verts));  // the base
  res.levels.back().pass = res.passes;
  res.inconsistent = st.inconsistent;
  // Stops not reached: the run stalled above them, as a run to them would.
  if (stop_results)
    for (size_t k = 0; k < stop_results->size(); ++k)
      if ((*stop_results)[k].levels.empty()) {
        (*stop_results)[k] = res;
        (*stop_results)[k].target = stops[k];
      }
  return res;
}

// Targets per component for a request (BaseDomainOptions::base_vertices):
// proportional to size, never below the genus' need (automatic: also never
// below automatic_min_per_genus).
std::vector<size_t> component_targets(const std::vector<Component>& comps, size_t request,
                                      const BaseDomainOptions& opt) {
  size_t used = 0;
  for (const Component& c : comps) used += c.verts.size();
  const size_t total = request ? request : std::max<size_t>(opt.automatic_min, size_t(std::lround(used / 250.0)));
  std::vector<size_t> out;
  for (const Component& c : comps) {
    const int genus = (2 - c.euler) / 2;
    size_t t = size_t(std::lround(double(total) * double(c.verts.size()) / double(used)));
    size_t need = min_vertices_for_genus(genus);
    if (!request) need = std::max(need, std::max<size_t>(4, opt.automatic_min_per_genus * size_t(genus)));
    out.push_back(std::min(c.verts.size(), std::max(t, need)));
  }
  return out;
}

// Whether the base of a level (in the component's own numbering) passes
// check_parameterization: no flipped triangle, no crossing curves, no vertex
// outside, every curve traced.
bool passes_check(const TriMesh& local, const LevelExtract& e) {
  BaseDomain d = level_domain(local, e);
  compute_curves(local, d);
  const ParamCheck c = check_parameterization(local, d);
  return !(c.flipped_triangles || c.crossing_curves || c.vertices_outside || d.curve_failures);
}

// What a run whose levels are run.levels returns when it stops at the size
// `at` saw (at.result holds that base, in the component's numbering).
ComponentResult with_base(const ComponentResult& run, const Component& comp, ResultHere at) {
  ComponentResult out = std::move(at.result);
  LevelExtract base = std::move(out.levels.back());
  for (uint32_t& v : base.verts) v = comp.verts[v];  // to input numbering
  out.levels.assign(run.levels.begin(), run.levels.begin() + std::ptrdiff_t(at.earlier_levels));
  out.levels.push_back(std::move(base));
  return out;
}

// BaseDomainOptions::automatic_max_deviation: grows the automatic size of
// one component from `target` to at most `cap` vertices. The run to `target`
// keeps, on its way down, what a run to each size within the bound would
// return; unless its own base is within the bound, the smallest of those
// whose parameterization passes check_parameterization (no flipped
// triangle, no crossing curves) is taken. None: the run's own base.
ComponentResult grow_component(const TriMesh& input, const Component& comp, size_t target, size_t cap,
                               const BaseDomainOptions& opt) {
  const TriMesh local = component_mesh(input, comp);
  const std::vector<double> mass = vertex_masses(local);
  // As many as 64 MiB of bases hold, the smallest kept (homer has 119 sizes
  // within the bound, the 45 smallest with a transient flip).
  const size_t keep = std::max<size_t>(8, (size_t(64) << 20) / (sizeof(BaryPoint) * comp.verts.size() + 1));
  std::vector<ResultHere> within;  // decreasing size
  const SizeWatch watch{cap, [&](size_t, const MapsState& st, const std::function<ResultHere()>& here) {
                          if (!(level_deviation(st, local, mass) <= opt.automatic_max_deviation)) return;
                          if (within.size() == keep) within.erase(within.begin());
                          within.push_back(here());
                        }};
  ComponentResult run = simplify_component(input, comp, target, opt, {}, nullptr, &watch);
  if (!within.empty() && within.back().result.target == run.levels.back().verts.size()) return run;
  for (auto it = within.rbegin(); it != within.rend(); ++it)
    if (passes_check(local, it->result.levels.back())) return with_base(run, comp, std::move(*it));
  run.short_of_bound = true;
  return run;
}

// BaseDomainOptions::clean_fallback: what a run of comp's simplification
// (options `opt`) to the smallest of the next clean_fallback sizes larger
// than r's base whose base passes check_parameterization would return (the
// same run again, watched: the sizes it passes through do not depend on its
// target; `local`: comp's mesh in its own numbering). None passes: `r`.
ComponentResult nearest_clean(const TriMesh& input, const TriMesh& local, const Component& comp, ComponentResult r,
                              const BaseDomainOptions& opt) {
  const size_t s = r.levels.back().verts.size();
  std::vector<ResultHere> larger;  // decreasing size
  const SizeWatch watch{s + opt.clean_fallback, [&](size_t n, const MapsState&, const std::function<ResultHere()>& here) {
                          if (n > s) larger.push_back(here());
                        }};
  ComponentResult run = simplify_component(input, comp, s, opt, {}, nullptr, &watch);
  for (auto it = larger.rbegin(); it != larger.rend(); ++it)
    if (passes_check(local, it->result.levels.back())) return with_base(run, comp, std::move(*it));
  return r;
}

// A component's result `first`, built by `build` with `opt`, checked. Lazy
// legality (BaseDomainOptions::lazy_legality) answers every question
// afresh, so a run can stall where the eager heap's stale answers let a few
// more collapses through, or miss a size within the automatic bound that
// the eager run passes. A lazy result that stalled, fell short of that
// bound or fails check_parameterization is built again eagerly, and the
// better is kept: one that passes the check over one that does not, then
// one within the bound over one short of it, then the smaller (the lazy on
// ties). A base that still fails is replaced by the nearest larger size
// that passes (clean_fallback).
ComponentResult settled_component(const TriMesh& input, const Component& comp, ComponentResult first,
                                  const std::function<ComponentResult(const BaseDomainOptions&)>& build,
                                  const BaseDomainOptions& opt) {
  if (opt.clean_fallback == 0 || first.levels.empty()) return first;
  // The component in its own numbering, once for every check below.
  const TriMesh local = component_mesh(input, comp);
  std::vector<uint32_t> to_local(input.points.size(), kNone);
  for (uint32_t i = 0; i < comp.verts.size(); ++i) to_local[comp.verts[i]] = i;
  const auto base_passes = [&](const ComponentResult& r) {
    LevelExtract base = r.levels.back();
    for (uint32_t& v : base.verts) v = to_local[v];
    return passes_check(local, base);
  };
  const bool passes = base_passes(first);
  if (passes && !(opt.lazy_legality && (first.stalled || first.short_of_bound))) return first;
  BaseDomainOptions o = opt;
  if (o.lazy_legality) {
    o.lazy_legality = false;
    ComponentResult eager = build(o);
    const bool eager_passes = base_passes(eager);
    const auto rank = [](bool clean, const ComponentResult& r) {
      return std::make_tuple(!clean, r.short_of_bound, r.levels.back().verts.size());
    };
    if (eager_passes && rank(true, eager) < rank(passes, first)) return eager;
    if (passes) return first;
    first = std::move(eager);  // neither passes: the eager run's sizes are searched
  }
  return nearest_clean(input, local, comp, std::move(first), o);
}

StatusOr<BaseDomain> assemble(const TriMesh& input, const std::vector<Component>& comps,
                              const std::vector<ComponentResult>& results, const BaseDomainOptions& opt,
                              double simplify_seconds) {
  using Clock = std::chrono::steady_clock;
  const auto t1 = Clock::now();
  BaseDomain d;
  size_t inconsistent = 0;
  int levels = 0;
  for (const ComponentResult& r : results) {
    levels = std::max(levels, int(r.levels.size()));
    d.levels = std::max(d.levels, r.passes);
    inconsistent += r.inconsistent;
    d.stall_flips += r.stall_flips;
    if (r.stalled) {
      d.stall_refusals.resize(r.stall_refusals.size());
      for (size_t i = 0; i < r.stall_refusals.size(); ++i) d.stall_refusals[i] += r.stall_refusals[i];
    }
  }
  if (inconsistent)
    return NMC_FAILURE(kCorrupt, "base domain: %zu MAPS bookkeeping mismatches", inconsistent);

  // Merge the components level by level (a component with fewer levels
  // repeats its coarsest one).
  auto merge = [&](int level, BaseDomain::Snapshot& s, std::vector<uint32_t>* face_comp) {
    s.level = 0;
    s.input_param.assign(input.points.size(), BaryPoint{});
    for (size_t ci = 0; ci < comps.size(); ++ci) {
      const LevelExtract& e = results[ci].levels[std::min<size_t>(level, results[ci].levels.size() - 1)];
      s.level = std::max(s.level, e.pass);
      const uint32_t voff = uint32_t(s.to_input.size()), foff = uint32_t(s.mesh.faces.size());
      for (uint32_t v : e.verts) {
        s.to_input.push_back(v);
        s.mesh.points.push_back(input.points[v]);
      }
      for (const Face& F : e.faces) {
        s.mesh.faces.push_back({F[0] + voff, F[1] + voff, F[2] + voff});
        if (face_comp) face_comp->push_back(uint32_t(ci));
      }
      for (size_t i = 0; i < comps[ci].verts.size(); ++i) {
        BaryPoint p = e.param[i];
        p.face += foff;
        s.input_param[comps[ci].verts[i]] = p;
      }
    }
  };
  if (opt.keep_snapshots)
    for (int l = 0; l + 1 < levels; ++l) {
      d.snapshots.emplace_back();
      merge(l, d.snapshots.back(), nullptr);
    }
  BaseDomain::Snapshot last;
  merge(std::max(0, levels - 1), last, &d.base_face_component);
  d.base = last.mesh;
  d.base_to_input = last.to_input;
  d.input_param = last.input_param;
  if (opt.keep_snapshots) d.snapshots.push_back(std::move(last));
  d.input_to_base.assign(input.points.size(), BaseDomain::kNotBase);
  for (uint32_t b = 0; b < d.base_to_input.size(); ++b) d.input_to_base[d.base_to_input[b]] = b;

  // Genus is checked, not assumed.
  for (size_t ci = 0; ci < comps.size(); ++ci) {
    const LevelExtract& e = results[ci].levels.back();
    const int euler = int(e.verts.size()) - int(e.faces.size()) / 2;
    if (euler != comps[ci].euler || e.faces.size() % 2)
      return NMC_FAILURE(kCorrupt, "base domain: component %zu has Euler characteristic %d, input %d", ci, euler,
                         comps[ci].euler);
  }
  for (const ComponentResult& r : results) d.target_vertices += r.target;
  d.deviation = base_deviation(input, d);
  const auto t2 = Clock::now();
  compute_curves(input, d);
  const auto t3 = Clock::now();
  auto secs = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
  d.stage_seconds = {{"simplify", simplify_seconds}, {"assemble", secs(t1, t2)}, {"curves", secs(t2, t3)}};
  return d;
}

// Per component: one run to the smallest of targets[k][ci] over k, stopping
// at the others; results[k][ci] is what a run to targets[k][ci] gives.
std::vector<std::vector<ComponentResult>> simplify_to_targets(const TriMesh& input, const std::vector<Component>& comps,
                                                              const std::vector<std::vector<size_t>>& targets,
                                                              const BaseDomainOptions& opt) {
  std::vector<std::vector<ComponentResult>> results(targets.size(), std::vector<ComponentResult>(comps.size()));
  for (size_t ci = 0; ci < comps.size(); ++ci) {
    std::vector<size_t> stops;
    for (const auto& t : targets) stops.push_back(t[ci]);
    std::sort(stops.begin(), stops.end(), std::greater<size_t>());
    stops.erase(std::unique(stops.begin(), stops.end()), stops.end());
    const size_t target = stops.back();
    stops.pop_back();
    std::vector<ComponentResult> at_stops;
    ComponentResult last = simplify_component(input, comps[ci], target, opt, stops, &at_stops);
    for (size_t k = 0; k < targets.size(); ++k) {
      const size_t t = targets[k][ci];
      results[k][ci] = t == target ? last : at_stops[size_t(std::find(stops.begin(), stops.end(), t) - stops.begin())];
    }
  }
  return results;
}

}  // namespace

std::vector<double> angle_deficits(const TriMesh& mesh) {
  std::vector<double> deficit(mesh.points.size(), 2 * M_PI);
  for (const Face& f : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const Vec3 u = mesh.points[f[(k + 1) % 3]] - mesh.points[f[k]], w = mesh.points[f[(k + 2) % 3]] - mesh.points[f[k]];
      deficit[f[k]] -= std::atan2(norm(cross(u, w)), dot(u, w));
    }
  return deficit;
}

StatusOr<BaseDomain> build_base_domain(const TriMesh& input, const BaseDomainOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (input.faces.empty()) return NMC_FAILURE(kInvalidArgument, "base domain: mesh is empty");
  const std::vector<Component> comps = find_components(input);
  const std::vector<size_t> targets = component_targets(comps, opt.base_vertices, opt);
  // The automatic size may grow (automatic_max_deviation), each component up
  // to its share of min(automatic_max, V / automatic_min_input_per_base); not
  // with the area terms, which make the simplification depend on its target.
  const bool grow = opt.base_vertices == 0 && opt.automatic_max_deviation > 0 && opt.area_weight == 0 &&
                    opt.area_cap == 0;
  size_t used = 0;
  for (const Component& c : comps) used += c.verts.size();
  const size_t cap = std::min(opt.automatic_max, used / std::max<size_t>(1, opt.automatic_min_input_per_base));
  const std::vector<size_t> caps = grow && cap > 0 ? component_targets(comps, cap, opt) : targets;
  std::vector<ComponentResult> results;
  for (size_t ci = 0; ci < comps.size(); ++ci) {
    auto build = [&](const BaseDomainOptions& o) {
      return caps[ci] > targets[ci] ? grow_component(input, comps[ci], targets[ci], caps[ci], o)
                                    : simplify_component(input, comps[ci], targets[ci], o);
    };
    results.push_back(settled_component(input, comps[ci], build(opt), build, opt));
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return assemble(input, comps, results, opt, secs);
}

StatusOr<std::vector<BaseDomain>> build_base_domains(const TriMesh& input, const std::vector<size_t>& requests,
                                                     const BaseDomainOptions& opt) {
  std::vector<BaseDomain> out;
  if (requests.empty()) return out;
  // The area terms make the priorities and the cap depend on the request;
  // an automatic request that grows (automatic_max_deviation) picks among
  // stops of its own run.
  const bool grows = std::find(requests.begin(), requests.end(), size_t(0)) != requests.end() &&
                     opt.automatic_max_deviation > 0;
  if (opt.area_weight > 0 || opt.area_cap > 0 || grows) {
    for (size_t r : requests) {
      BaseDomainOptions o = opt;
      o.base_vertices = r;
      NMC_ASSIGN_OR_RETURN(BaseDomain d, build_base_domain(input, o));
      out.push_back(std::move(d));
    }
    return out;
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (input.faces.empty()) return NMC_FAILURE(kInvalidArgument, "base domain: mesh is empty");
  const std::vector<Component> comps = find_components(input);
  std::vector<std::vector<size_t>> targets;  // per request, per component
  for (size_t r : requests) targets.push_back(component_targets(comps, r, opt));
  std::vector<std::vector<ComponentResult>> results = simplify_to_targets(input, comps, targets, opt);
  // Each checked as build_base_domain checks a run of its own.
  for (size_t k = 0; k < requests.size(); ++k)
    for (size_t ci = 0; ci < comps.size(); ++ci)
      results[k][ci] = settled_component(
          input, comps[ci], std::move(results[k][ci]),
          [&](const BaseDomainOptions& o) { return simplify_component(input, comps[ci], targets[k][ci], o); }, opt);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (size_t k = 0; k < requests.size(); ++k) {
    NMC_ASSIGN_OR_RETURN(BaseDomain d, assemble(input, comps, results[k], opt, secs));
    out.push_back(std::move(d));
  }
  return out;
}

std::vector<double> base_face_surface_areas(const TriMesh& input, const BaseDomain& domain) {
  const std::vector<double> mass = vertex_masses(input);
  std::vector<double> out(domain.base.faces.size(), 0.0);
  std::vector<uint32_t> valence(domain.base.points.size(), 0);
  for (const Face& F : domain.base.faces)
    for (uint32_t b : F) ++valence[b];
  for (uint32_t v = 0; v < input.points.size() && v < domain.input_param.size(); ++v) {
    const uint32_t b = v < domain.input_to_base.size() ? domain.input_to_base[v] : BaseDomain::kNotBase;
    if (b == BaseDomain::kNotBase) {
      if (domain.input_param[v].face < out.size()) out[domain.input_param[v].face] += mass[v];
      continue;
    }
    if (valence[b] == 0) continue;
    for (size_t f = 0; f < domain.base.faces.size(); ++f)  // base vertices are few
      for (uint32_t c : domain.base.faces[f])
        if (c == b) out[f] += mass[v] / valence[b];
  }
  return out;
}

}  // namespace nmc
