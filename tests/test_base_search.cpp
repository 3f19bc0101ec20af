// The encoder's automatic base size by measurement (encode_mesh.h,
// BaseSearchOptions): the rate–distortion window score it ranks bases by,
// and the search's bookkeeping on a small remesh.
#include <catch2/catch.hpp>

#include <cmath>

#include "nmc/remesh.h"
#include "shapes.h"

using namespace nmc;

namespace {
using Table = std::vector<std::pair<uint64_t, double>>;
// 1000 input vertices: 125 bytes are 1 bit per vertex.
constexpr uint64_t kV = 1000;

// The finer-try tests' search: a small bumpy sphere at 3 levels that never
// reaches the search's stopping PSNR, without the capped retry.
EncodeMeshOptions finer_try_options() {
  EncodeMeshOptions options;
  options.rd_table = false;
  options.levels = 3;
  options.base_search.enough_psnr = 1000;
  options.base_search.retry_area_cap = 0;
  return options;
}

// The dome of test_base_domain: an icosphere whose lower half is squashed flat,
// so its base faces carry unequal shares of the surface and its chord error.
TriMesh flat_bottomed_dome() {
  TriMesh dome = test::icosphere(4);
  for (Vec3& p : dome.points)
    if (p.z < 0) p.z *= 0.05;
  return dome;
}

// The two retry tests' search: every try made, no other retry.
EncodeMeshOptions retry_options() {
  EncodeMeshOptions options;
  options.rd_table = false;
  options.levels = 2;
  options.base_search.enough_psnr = 1000;  // always search
  options.base_search.retry_area_cap = 0;
  return options;
}
}  // namespace

TEST_CASE("rd_window_score: a curve with fewer bytes at every PSNR scores higher", "[base_search]") {
  const Table a = {{250, 40}, {500, 50}, {1000, 60}, {2000, 70}};
  Table cheaper = a;
  for (auto& p : cheaper) p.first = p.first * 3 / 4;
  const double sa = rd_window_score(a, kV, 2, 16), sc = rd_window_score(cheaper, kV, 2, 16);
  CHECK(sc > sa);
  // Higher PSNR at every rate: higher score too.
  Table better = a;
  for (auto& p : better) p.second += 3;
  CHECK(rd_window_score(better, kV, 2, 16) == Approx(sa + 3));
}

TEST_CASE("rd_window_score: 0 dB below the first plane, the last plane held after it", "[base_search]") {
  // One plane at 4 bpv (500 bytes), 60 dB: 0 over [2, 4), 60 over [4, 16]
  // in log rate, so 60 * log(16/4) / log(16/2) = 40.
  CHECK(rd_window_score({{500, 60}}, kV, 2, 16) == Approx(40).epsilon(0.01));
  // Entirely beyond the window: nothing is decodable inside it.
  CHECK(rd_window_score({{4000, 80}}, kV, 2, 16) == 0);
  // A plane that lowers the PSNR is not part of the frontier.
  CHECK(rd_window_score({{250, 50}, {500, 40}}, kV, 2, 16) == Approx(50));
  CHECK(rd_window_score({}, kV, 2, 16) == 0);
}

TEST_CASE("the base search keeps the best-scoring base and reports every try", "[base_search]") {
  const TriMesh input = test::bumpy_sphere(3, 0.08, 4.0);  // 642 vertices: bases of 40 and 80 fit V/8
  REQUIRE(validate_closed_manifold(input).is_ok());
  EncodeMeshOptions options;
  options.rd_table = false;
  options.levels = 3;
  options.base_search.enough_psnr = 1000;  // always search
  options.base_search.retry_area_cap = 0;  // its capped retry: the test below
  StatusOr<EncodeMeshResult> r = encode_mesh(input, options);
  REQUIRE(r.is_ok());
  REQUIRE(r->base_candidates.size() >= 2);
  CHECK(r->base_candidates[0].requested == 0);
  double best = -1;
  size_t best_base = 0;
  int best_levels = 0;
  for (const BaseCandidate& c : r->base_candidates) {
    if (c.requested > 0) CHECK(static_cast<double>(c.requested) <= input.points.size() / options.base_search.min_input_per_base);
    if (c.ok && c.score > best) best = c.score, best_base = c.base_vertices, best_levels = c.levels;
  }
  CHECK(r->base_vertices == best_base);
  CHECK(r->levels == best_levels);
  // Exactly one candidate is marked as the one written, and it is the best.
  size_t kept = 0;
  for (const BaseCandidate& c : r->base_candidates)
    if (c.kept) {
      ++kept;
      CHECK(c.score == best);
    }
  CHECK(kept == 1);
  // Then one level finer: at half the best base of the others, and at that
  // base itself (unless the half's simplification stalled there).
  size_t coarse = 0;
  while (coarse < r->base_candidates.size() && r->base_candidates[coarse].levels == options.levels) ++coarse;
  REQUIRE(coarse >= 1);
  REQUIRE(coarse < r->base_candidates.size());
  size_t best_coarse = 0;
  for (size_t k = 1; k < coarse; ++k)
    if (r->base_candidates[k].ok && r->base_candidates[k].score > r->base_candidates[best_coarse].score) best_coarse = k;
  const BaseCandidate& level_best = r->base_candidates[best_coarse];
  const BaseCandidate& half = r->base_candidates[coarse];
  CHECK(half.levels == options.levels + 1);
  CHECK(half.requested == level_best.base_vertices / 2);
  if (half.base_vertices == level_best.base_vertices) {
    CHECK(r->base_candidates.size() == coarse + 1);
  } else {
    REQUIRE(r->base_candidates.size() == coarse + 2);
    const BaseCandidate& same = r->base_candidates[coarse + 1];
    CHECK(same.levels == options.levels + 1);
    CHECK(same.requested == level_best.requested);
    CHECK(same.base_vertices == level_best.base_vertices);
    // One level finer over the same base: about four times the output, and
    // the full stream comes closer to the input.
    CHECK(same.full_psnr > level_best.full_psnr);
  }
  // The kept stream is the one that was scored.
  CHECK(rd_window_score(r->plane_psnr, input.points.size(), options.base_search.score_min_bpv,
                        options.base_search.score_max_bpv) == Approx(best).margin(0.5));

  // An explicit base size, or steps = 0, means one remesh and no search.
  options.base_search.steps = 0;
  StatusOr<EncodeMeshResult> fixed = encode_mesh(input, options);
  REQUIRE(fixed.is_ok());
  CHECK(fixed->base_candidates.empty());
  CHECK(fixed->base_vertices == r->base_candidates[0].base_vertices);
}

TEST_CASE("finer_at_best_base off: one finer-level try, at half the best base", "[base_search]") {
  const TriMesh input = test::bumpy_sphere(3, 0.08, 4.0);
  EncodeMeshOptions options = finer_try_options();
  StatusOr<EncodeMeshResult> with = encode_mesh(input, options);
  options.base_search.finer_at_best_base = false;
  StatusOr<EncodeMeshResult> without = encode_mesh(input, options);
  REQUIRE(with.is_ok());
  REQUIRE(without.is_ok());
  auto finer_tries = [&](const EncodeMeshResult& r) {
    size_t n = 0;
    for (const BaseCandidate& c : r.base_candidates) n += c.levels == options.levels + 1;
    return n;
  };
  CHECK(finer_tries(*without) == 1);
  CHECK(finer_tries(*with) == 2);  // the fixture's half does not stall at the best base
  // The tries both make are the same remeshes.
  for (size_t k = 0; k < without->base_candidates.size(); ++k) {
    CHECK(with->base_candidates[k].base_vertices == without->base_candidates[k].base_vertices);
    CHECK(with->base_candidates[k].score == without->base_candidates[k].score);
  }
}

TEST_CASE("max_finer_output_vertices: no finer-level try above the cap", "[base_search]") {
  const TriMesh input = test::bumpy_sphere(3, 0.08, 4.0);
  EncodeMeshOptions options = finer_try_options();
  options.base_search.max_finer_output_vertices = 0;  // no cap
  StatusOr<EncodeMeshResult> uncapped = encode_mesh(input, options);
  REQUIRE(uncapped.is_ok());
  // The two finer tries: half the best base, then the best base (as above).
  std::vector<size_t> finer;
  for (const BaseCandidate& c : uncapped->base_candidates)
    if (c.levels == options.levels + 1) finer.push_back(c.base_vertices);
  REQUIRE(finer.size() == 2);
  const size_t best_base = finer[1];
  // A closed genus-0 base of B vertices has 3B − 6 edges; L levels add E0·(4^L − 1)/3
  // vertices. A cap one below the best base's finer count leaves only the half.
  auto output = [](size_t b, int levels) { return b + (3 * b - 6) * ((size_t{1} << (2 * levels)) - 1) / 3; };
  options.base_search.max_finer_output_vertices = output(best_base, options.levels + 1) - 1;
  StatusOr<EncodeMeshResult> capped = encode_mesh(input, options);
  REQUIRE(capped.is_ok());
  size_t capped_finer = 0;
  for (const BaseCandidate& c : capped->base_candidates)
    if (c.levels == options.levels + 1) {
      ++capped_finer;
      CHECK(c.base_vertices == finer[0]);
    }
  CHECK(capped_finer == 1);
  // A cap below both: no finer try at all, and the coarse tries are the same.
  options.base_search.max_finer_output_vertices = 1;
  StatusOr<EncodeMeshResult> none = encode_mesh(input, options);
  REQUIRE(none.is_ok());
  for (const BaseCandidate& c : none->base_candidates) CHECK(c.levels == options.levels);
  REQUIRE(none->base_candidates.size() + 2 == uncapped->base_candidates.size());
  for (size_t k = 0; k < none->base_candidates.size(); ++k)
    CHECK(none->base_candidates[k].score == uncapped->base_candidates[k].score);
}

TEST_CASE("the area cap reaches the encoder's base simplification", "[base_search]") {
  // The dome of test_base_domain: without a cap the flat disc ends up in a
  // few huge base faces, with cap 2 it does not, so the two bases differ.
  const TriMesh dome = flat_bottomed_dome();
  BaseDomainOptions capped;
  capped.base_vertices = 60;
  capped.area_cap = 2;
  BaseDomainOptions uncapped = capped;
  uncapped.area_cap = 0;
  StatusOr<BaseDomain> expect_capped = build_base_domain(dome, capped), expect_uncapped = build_base_domain(dome, uncapped);
  REQUIRE(expect_capped.is_ok());
  REQUIRE(expect_uncapped.is_ok());
  EncodeMeshOptions options;
  options.rd_table = false;
  options.trim_planes = false;
  options.levels = 2;
  auto base_of = [&](const BaseDomainOptions& domain) {
    options.domain = domain;
    StatusOr<EncodeMeshResult> r = encode_mesh(dome, options);
    REQUIRE(r.is_ok());
    return std::vector<Vec3>(r->normal_mesh.points.begin(), r->normal_mesh.points.begin() + r->base_vertices);
  };
  // Base vertices start as input vertices; the remesher's net stage may move
  // a few, and the coder snaps them to its grid. So each encode's base
  // shares more of its points with its own simplification's base than with
  // the other one's.
  const double tolerance = 1e-3 * bounding_box(dome.points).diagonal();
  auto shared = [&](const std::vector<Vec3>& base, const BaseDomain& d) {
    size_t n = 0;
    for (const Vec3& p : base)
      for (const Vec3& q : d.base.points)
        if (norm(p - q) <= tolerance) {
          ++n;
          break;
        }
    return n;
  };
  const std::vector<Vec3> with_cap = base_of(capped), without_cap = base_of(uncapped);
  const size_t cc = shared(with_cap, *expect_capped), cu = shared(with_cap, *expect_uncapped);
  const size_t uu = shared(without_cap, *expect_uncapped), uc = shared(without_cap, *expect_capped);
  INFO("capped encode: " << cc << " / " << cu << " shared; uncapped encode: " << uu << " / " << uc);
  CHECK(cc > cu);
  CHECK(uu > uc);
  CHECK(cc >= with_cap.size() * 3 / 4);
  CHECK(uu >= without_cap.size() * 3 / 4);
}

TEST_CASE("retry_area_cap: the kept base and levels once more with the cap, kept if it scores better", "[base_search]") {
  const TriMesh dome = flat_bottomed_dome();  // the cap changes its base
  EncodeMeshOptions options = retry_options();
  options.base_search.retry_area_cap = 2;
  StatusOr<EncodeMeshResult> r = encode_mesh(dome, options);
  REQUIRE(r.is_ok());
  REQUIRE(r->base_candidates.size() >= 3);
  const BaseCandidate& retry = r->base_candidates.back();
  CHECK(retry.area_cap == 2);
  size_t best_before = 0;  // the best of the uncapped tries
  for (size_t k = 0; k + 1 < r->base_candidates.size(); ++k) {
    const BaseCandidate& c = r->base_candidates[k];
    CHECK(c.area_cap == 0);
    if (c.ok && c.score > r->base_candidates[best_before].score) best_before = k;
  }
  CHECK(retry.requested == r->base_candidates[best_before].requested);
  CHECK(retry.levels == r->base_candidates[best_before].levels);
  REQUIRE(retry.ok);
  // Kept: whichever of the two scores better, and the file is that one.
  const bool retry_wins = retry.score > r->base_candidates[best_before].score;
  CHECK(retry.kept == retry_wins);
  CHECK(r->base_candidates[best_before].kept == !retry_wins);
  CHECK(r->base_vertices == (retry_wins ? retry : r->base_candidates[best_before]).base_vertices);
  // Off: no capped try.
  options.base_search.retry_area_cap = 0;
  StatusOr<EncodeMeshResult> off = encode_mesh(dome, options);
  REQUIRE(off.is_ok());
  CHECK(off->base_candidates.size() + 1 == r->base_candidates.size());
  for (const BaseCandidate& c : off->base_candidates) CHECK(c.area_cap == 0);
}

TEST_CASE("retry_base_split: the kept base and levels once more with base splits, kept if it scores better", "[base_search]") {
  const TriMesh dome = flat_bottomed_dome();  // its flat bottom and round top carry unequal chord error
  EncodeMeshOptions options = retry_options();
  options.base_search.retry_base_split = true;
  StatusOr<EncodeMeshResult> r = encode_mesh(dome, options);
  REQUIRE(r.is_ok());
  REQUIRE(r->base_candidates.size() >= 3);
  const BaseCandidate& retry = r->base_candidates.back();
  CHECK(retry.base_split);
  size_t best_before = 0;  // the best of the tries without splits
  for (size_t k = 0; k + 1 < r->base_candidates.size(); ++k) {
    const BaseCandidate& c = r->base_candidates[k];
    CHECK_FALSE(c.base_split);
    if (c.ok && c.score > r->base_candidates[best_before].score) best_before = k;
  }
  const BaseCandidate& before = r->base_candidates[best_before];
  CHECK(retry.requested == before.requested);
  CHECK(retry.levels == before.levels);
  REQUIRE(retry.ok);
  CHECK(retry.base_vertices > before.base_vertices);  // the splits added base vertices
  // Kept: whichever of the two scores better, and the file is that one.
  const bool retry_wins = retry.score > before.score;
  CHECK(retry.kept == retry_wins);
  CHECK(before.kept == !retry_wins);
  CHECK(r->base_vertices == (retry_wins ? retry : before).base_vertices);
  // The same bytes on one thread.
  options.remesh.threads = 1;
  StatusOr<EncodeMeshResult> one = encode_mesh(dome, options);
  REQUIRE(one.is_ok());
  CHECK(one->file == r->file);
  // Off: no split try, and where the retry was not kept the same file.
  options.remesh.threads = 2;
  options.base_search.retry_base_split = false;
  StatusOr<EncodeMeshResult> off = encode_mesh(dome, options);
  REQUIRE(off.is_ok());
  CHECK(off->base_candidates.size() + 1 == r->base_candidates.size());
  for (const BaseCandidate& c : off->base_candidates) CHECK_FALSE(c.base_split);
  CHECK((off->file == r->file) == !retry_wins);
}

TEST_CASE("the base search's shortcuts change nothing it decides", "[base_search]") {
  // Shortcuts: candidates measured only as far as their score reads, their
  // base domains from one shared simplification. The reference way measures
  // every plane and simplifies once per candidate.
  const TriMesh input = test::bumpy_sphere(3, 0.08, 4.0);
  EncodeMeshOptions options;
  options.levels = 3;
  options.base_search.enough_psnr = 1000;  // always search
  StatusOr<EncodeMeshResult> partial = encode_mesh(input, options);
  options.base_search.measure_all_planes = true;
  options.base_search.share_simplification = false;
  StatusOr<EncodeMeshResult> full = encode_mesh(input, options);
  REQUIRE(partial.is_ok());
  REQUIRE(full.is_ok());
  CHECK(partial->file == full->file);
  CHECK(partial->plane_psnr == full->plane_psnr);
  REQUIRE(partial->base_candidates.size() == full->base_candidates.size());
  const double upto = options.base_search.score_max_bpv * input.points.size() / 8.0;
  size_t skipped = 0;
  for (size_t k = 0; k < full->base_candidates.size(); ++k) {
    const BaseCandidate &p = partial->base_candidates[k], &f = full->base_candidates[k];
    CHECK(p.base_vertices == f.base_vertices);
    CHECK(p.score == f.score);
    CHECK(p.kept == f.kept);
    REQUIRE(!f.plane_psnr.empty());
    if (p.kept) {
      CHECK(p.plane_psnr == f.plane_psnr);
      continue;
    }
    // Every plane up to the first past the score window, and the last one.
    size_t i = 0;
    for (; i < f.plane_psnr.size() && (i == 0 || f.plane_psnr[i - 1].first <= upto); ++i) {
      REQUIRE(i < p.plane_psnr.size());
      CHECK(p.plane_psnr[i] == f.plane_psnr[i]);
    }
    CHECK(p.plane_psnr.back() == f.plane_psnr.back());
    CHECK(p.plane_psnr.size() <= std::min(f.plane_psnr.size(), i + 1));
    skipped += f.plane_psnr.size() - p.plane_psnr.size();
  }
  CHECK(skipped > 0);  // the fixture has planes past 16 bits per vertex to skip
}

TEST_CASE("encode_mesh --psnr: the cut file reaches the target, and is shorter than the whole stream", "[base_search]") {
  const TriMesh input = test::bumpy_sphere(3, 0.08, 4.0);
  EncodeMeshOptions options;
  options.levels = 3;
  options.base_search.steps = 0;
  StatusOr<EncodeMeshResult> whole = encode_mesh(input, options);
  REQUIRE(whole.is_ok());
  REQUIRE(whole->plane_psnr.size() >= 4);
  // A target between two middle plane ends: the cut lands inside a chunk.
  const size_t k = whole->plane_psnr.size() / 2;
  const double target = 0.5 * (whole->plane_psnr[k - 1].second + whole->plane_psnr[k].second);
  options.target_psnr = target;
  StatusOr<EncodeMeshResult> cut = encode_mesh(input, options);
  INFO(cut.status().to_string());
  REQUIRE(cut.is_ok());
  CHECK(cut->file.size() < whole->file.size());
  StatusOr<DecodeResult> d = decode_buffer(cut->file.data(), cut->file.size());
  REQUIRE(d.is_ok());
  const MeshReference ref(input, options.rd_metro);
  CHECK(ref.measure(d->mesh).psnr >= target);
  // No longer than plane k's chunk end (plus the search's 16-byte slack):
  // the cut is found inside plane k, from the file's own chunk offsets.
  CHECK(cut->file.size() <= whole->file.size() - (whole->plane_psnr.back().first - whole->plane_psnr[k].first) + 16);
}
