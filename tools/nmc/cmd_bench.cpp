// nmc bench — rate–distortion benchmark of nmc against Draco and
// meshoptimizer (issue 7). For each mesh of the corpus: every codec's points
// (bench/peers.h, and the nmc curve from bench/nmc_curve.h), each measured
// against the original with metro both ways (nmc/remesh/metro.h); writes
// points.tsv, one SVG plot per mesh, summary.json with BD-rates against Draco
// at compression level 7 (bench/bdrate.h), and optionally a Markdown page.
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/bdrate.h"
#include "bench/nmc_curve.h"
#include "bench/peers.h"
#include "bench/plot_svg.h"
#include "cli.h"
#include "pipeline.h"
#include "nmc/remesh.h"

namespace nmc::cli {
namespace {

namespace fs = std::filesystem;
using bench::CodecPoint;
using bench::RdPoint;
// Keys keep insertion order, so codecs appear in kCodecOrder in the summary and page.
using Json = nlohmann::ordered_json;

const char* const kReference = "draco-cl7";
const double kPsnrTargets[] = {50, 55, 60, 65, 70, 75};
// Codecs in plot and table order; any other codec name follows these.
const char* const kCodecOrder[] = {"nmc", "draco-cl7", "draco-cl10", "meshopt", "meshopt+zstd"};

struct BenchArgs {
  std::string corpus = "corpus";
  std::string out = "bench-out";
  std::string doc;
  std::vector<std::string> meshes = {"bunny00", "armadillo", "fandisk", "knot1", "camel", "homer", "femur", "elephant"};
  MetroOptions metro;
  bench::PeerOptions peers;
  bool no_meshopt = false;
  bool no_nmc = false;
  bench::NmcCurveOptions nmc;
};

struct Row {
  std::string mesh, codec, setting;
  size_t bytes = 0;
  double bpv = 0, psnr = 0, rms_rel = 0, hausdorff_rel = 0, encode_s = 0, decode_s = 0;
  bool past_max = false;  // an nmc prefix past NmcCurveOptions::max_bpv (not in the BD figures)
};

struct MeshResult {
  std::string name, file;
  size_t vertices = 0, faces = 0;
  std::vector<Row> rows;
  std::optional<double> floor_psnr;
  size_t nmc_base_vertices = 0;  // the nmc encode's base and levels
  int nmc_levels = 0;
  double nmc_encode_cpu_s = 0;   // process CPU seconds of the one nmc encode
  std::vector<BaseCandidate> nmc_candidates;  // the encoder's base search
};

// Progress on stderr: a redrawn bar on a terminal, otherwise one line per step.
class Progress {
 public:
  Progress() : tty_(::isatty(2) != 0), start_(std::chrono::steady_clock::now()) {}
  ~Progress() { finish(); }
  void add(size_t steps) { total_ += steps; }
  void remove(size_t steps) { total_ -= std::min(steps, total_ - done_); }
  void step(const std::string& what) {
    ++done_;
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (!tty_) {
      std::fprintf(stderr, "nmc bench: [%zu/%zu %6.1fs] %s\n", done_, total_, t, what.c_str());
      return;
    }
    const int width = 30;
    const int filled = total_ ? static_cast<int>(width * std::min(done_, total_) / total_) : 0;
    std::fprintf(stderr, "\r\033[K[%s%s] %zu/%zu %6.1fs %s", std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done_, total_, t, what.c_str());
    std::fflush(stderr);
    drawn_ = true;
  }
  void finish() {
    if (tty_ && drawn_) std::fprintf(stderr, "\n");
    drawn_ = false;
  }

 private:
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  size_t total_ = 0, done_ = 0;
  bool drawn_ = false;
};

std::string find_mesh(const std::string& dir, const std::string& name) {
  for (const char* ext : {"", ".off", ".obj", ".ply", ".stl", ".OFF", ".OBJ", ".PLY", ".STL"}) {
    const fs::path p = fs::path(dir) / (name + ext);
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  return "";
}

std::string fmt(double v, const char* f = "%.6g") {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

Json opt_json(const std::optional<double>& v) {
  return v && std::isfinite(*v) ? Json(*v) : Json(nullptr);
}

std::vector<std::string> codec_order(const std::vector<Row>& rows) {
  std::vector<std::string> order;
  for (const char* c : kCodecOrder)
    if (std::any_of(rows.begin(), rows.end(), [&](const Row& r) { return r.codec == c; })) order.push_back(c);
  for (const Row& r : rows)
    if (std::find(order.begin(), order.end(), r.codec) == order.end()) order.push_back(r.codec);
  return order;
}

// within_max: without the nmc prefixes past max_bpv. The BD figures use the
// issue's range (prefixes from 0.25 to 16 bpv); the rates at given PSNRs, the
// 50–75 dB comparison and the plots use every point.
std::vector<RdPoint> curve_of(const std::vector<Row>& rows, const std::string& codec, bool within_max = false) {
  std::vector<RdPoint> c;
  for (const Row& r : rows)
    if (r.codec == codec && !(within_max && r.past_max)) c.push_back({r.bpv, r.psnr});
  return c;
}

// Issue 7's third target: smaller than the reference at every PSNR from 50 to 75 dB.
Json dominance_json(const bench::Dominance& d) {
  Json ranges = Json::array();
  for (const bench::PsnrInterval& r : d.not_smaller) ranges.push_back({r.from, r.to});
  return {{"holds", d.holds()}, {"comparable", d.comparable}, {"compared_from", d.compared.from},
          {"compared_to", d.compared.to}, {"not_smaller", ranges}, {"max_psnr", d.test_max_psnr}};
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Per-codec summary of one mesh against the reference codec.
Json codec_summary(const std::vector<Row>& rows, const std::string& codec) {
  const std::vector<RdPoint> ref = curve_of(rows, kReference), cur = curve_of(rows, codec),
                             cur_within = curve_of(rows, codec, true);
  Json j;
  std::vector<double> enc, dec;
  for (const Row& r : rows)
    if (r.codec == codec) enc.push_back(r.encode_s), dec.push_back(r.decode_s);
  j["points"] = cur.size();
  j["encode_s_median"] = opt_json(median(enc));
  j["decode_s_median"] = opt_json(median(dec));
  Json at = Json::object();
  for (double p : kPsnrTargets) at[fmt(p, "%g")] = opt_json(bench::rate_at_psnr(cur, p));
  j["bpv_at_psnr"] = at;
  if (codec != kReference) {
    bench::BdOptions window;
    window.min_psnr = 50;
    window.max_psnr = 75;
    j["bd_rate"] = opt_json(bench::bd_rate(ref, cur_within));
    j["bd_psnr"] = opt_json(bench::bd_psnr(ref, cur_within));
    j["bd_rate_50_75"] = opt_json(bench::bd_rate(ref, cur_within, window));
    j["bd_rate_all_points"] = opt_json(bench::bd_rate(ref, cur));  // with the prefixes past max_bpv
    j["smaller_50_75"] = dominance_json(bench::smaller_everywhere(ref, cur, 50, 75));
  }
  return j;
}

// The encoder's base search as the benchmark sees it: each candidate's BD-rate
// against the reference over its own per-plane curve (the encoder's coarser
// rd-table metro, so close to but not the benchmark's distortion), to judge
// the search's score (BaseSearchOptions) against the benchmark's measure.
Json base_search_json(const MeshResult& m) {
  Json list = Json::array();
  const std::vector<RdPoint> ref = curve_of(m.rows, kReference);
  for (const BaseCandidate& c : m.nmc_candidates) {
    std::vector<RdPoint> cur;
    for (const auto& [bytes, psnr] : c.plane_psnr)
      cur.push_back({8.0 * static_cast<double>(bytes) / static_cast<double>(std::max<size_t>(1, m.vertices)), psnr});
    Json at = Json::object();
    for (double p : kPsnrTargets) at[fmt(p, "%g")] = opt_json(bench::rate_at_psnr(cur, p));
    list.push_back({{"requested", c.requested}, {"levels", c.levels}, {"base_vertices", c.base_vertices},
                    {"area_cap", c.area_cap}, {"base_split", c.base_split}, {"ok", c.ok}, {"full_psnr", c.full_psnr}, {"score", c.score}, {"seconds", c.seconds},
                    {"kept", c.kept},
                    {"bd_rate", opt_json(bench::bd_rate(ref, cur))}, {"bpv_at_psnr", at}});
  }
  return list;
}

void write_text_atomic(const std::string& path, const std::string& text) {
  write_file_atomic(path, std::vector<uint8_t>(text.begin(), text.end()));
}

std::string machine_description() {
  std::string cpu = "unknown CPU";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  struct utsname u {};
  ::uname(&u);
  std::ostringstream s;
  s << cpu << ", " << std::thread::hardware_concurrency() << " hardware threads, " << u.sysname << " " << u.release
    << " " << u.machine << ", compiler " << __VERSION__;
  return s.str();
}

std::string command_line(const BenchArgs& a) {
  std::ostringstream s;
  s << "nmc bench --corpus " << a.corpus << " --out " << a.out << " --meshes ";
  for (size_t i = 0; i < a.meshes.size(); ++i) s << (i ? "," : "") << a.meshes[i];
  if (a.metro.min_samples != MetroOptions{}.min_samples) s << " --min-samples " << a.metro.min_samples;
  if (a.metro.samples_per_face != MetroOptions{}.samples_per_face) s << " --samples-per-face " << a.metro.samples_per_face;
  if (a.no_meshopt) s << " --no-meshopt";
  if (a.peers.draco_levels != bench::PeerOptions().draco_levels) {
    s << " --draco-levels ";
    for (size_t i = 0; i < a.peers.draco_levels.size(); ++i) s << (i ? "," : "") << a.peers.draco_levels[i];
  }
  if (a.no_nmc) s << " --no-nmc";
  const bench::NmcCurveOptions nmc_defaults;
  if (a.nmc.levels != nmc_defaults.levels) s << " --levels " << a.nmc.levels;
  if (a.nmc.base_vertices != nmc_defaults.base_vertices) s << " --base-vertices " << a.nmc.base_vertices;
  if (a.nmc.base_search_steps != nmc_defaults.base_search_steps) s << " --base-search-steps " << a.nmc.base_search_steps;
  if (a.nmc.area_cap != nmc_defaults.area_cap) s << " --area-cap " << a.nmc.area_cap;
  if (a.nmc.retry_area_cap != nmc_defaults.retry_area_cap) s << " --area-cap-retry " << a.nmc.retry_area_cap;
  if (a.nmc.retry_base_split != nmc_defaults.retry_base_split)
    s << (a.nmc.retry_base_split ? " --base-split-retry" : " --no-base-split-retry");
  if (a.nmc.prefixes != nmc_defaults.prefixes) s << " --prefixes " << a.nmc.prefixes;
  if (a.nmc.past_max_prefixes != nmc_defaults.past_max_prefixes) s << " --past-max-prefixes " << a.nmc.past_max_prefixes;
  if (a.nmc.gamma_eighths != nmc_defaults.gamma_eighths) s << " --gamma " << a.nmc.gamma_eighths / 8.0;
  if (!a.nmc.tangential) s << " --no-tangential";
  if (a.nmc.tangential_eighths != nmc_defaults.tangential_eighths)
    s << " --tangential-weight " << a.nmc.tangential_eighths / 8.0;
  if (a.nmc.tangential_slope_eighths != nmc_defaults.tangential_slope_eighths)
    s << " --tangential-slope " << a.nmc.tangential_slope_eighths / 8.0;
  if (a.nmc.tolerance != nmc_defaults.tolerance) s << " --tolerance " << a.nmc.tolerance;
  if (a.nmc.base_split.enabled != nmc_defaults.base_split.enabled && a.nmc.base_split.enabled)
    s << " --base-split" << (a.nmc.base_split.measure == BaseSplitOptions::Measure::kChord ? " --base-split-measure chord" : "");
  if (a.nmc.finest_fit.enabled != nmc_defaults.finest_fit.enabled)
    s << (a.nmc.finest_fit.enabled ? " --finest-fit" : " --no-finest-fit");
  const FinestFitOptions& fit = a.nmc.finest_fit;
  const FinestFitOptions& fit0 = nmc_defaults.finest_fit;
  if (fit.lambda != fit0.lambda) s << " --fit-lambda " << fit.lambda;
  if (fit.outer_iterations != fit0.outer_iterations) s << " --fit-iterations " << fit.outer_iterations;
  if (fit.levels != fit0.levels) s << " --fit-levels " << fit.levels;
  if (fit.coarser_lambda != fit0.coarser_lambda) s << " --fit-coarser-lambda " << fit.coarser_lambda;
  if (fit.joint_max_levels != fit0.joint_max_levels) s << " --fit-joint-max-levels " << fit.joint_max_levels;
  if (fit.input_weight != fit0.input_weight) s << " --fit-input-weight " << fit.input_weight;
  if (!a.doc.empty()) s << " --doc " << a.doc;
  return s.str();
}

// The Markdown results page (issue 7 item 4).
std::string markdown(const BenchArgs& args, const std::vector<MeshResult>& results, const Json& summary,
                     const std::string& when) {
  std::ostringstream md;
  md << "# Rate–distortion benchmark\n\n"
     << "Generated by `" << command_line(args) << "` on " << when << ".\n\n"
     << "Machine: " << machine_description() << ".\n\n"
     << "Distortion: `nmc metro` against the original, both directions (area-uniform samples, at least "
     << args.metro.samples_per_face << " per face and " << args.metro.min_samples << " per side, plus vertices, seed "
     << args.metro.seed << "); PSNR = 20·log10(diag(original) / max(RMS A→B, RMS B→A)). Rate: whole file in bits "
     << "per vertex of the original. BD-rate and BD-PSNR against " << kReference
     << " (piecewise-cubic Bjøntegaard over the overlapping PSNR range; negative BD-rate = fewer bits); "
     << "the 50–75 column restricts the range to 50–75 dB. The nmc curve is " << args.nmc.prefixes
     << " prefixes, spaced geometrically from "
     << fmt(args.nmc.min_bpv, "%g") << " to " << fmt(args.nmc.max_bpv, "%g")
     << " bpv of one file (the BD figures use these) and, where the file is longer, up to "
     << args.nmc.past_max_prefixes << " more up to the whole file, so the rates at given PSNRs, the plots and the "
     << "50–75 dB comparison reach the stream's own floor. \"Smaller from 50 to 75 dB\" compares the rates "
     << "every 0.05 dB from 50 dB (or " << kReference << "'s lowest PSNR) to 75 dB; a PSNR nmc does not reach "
     << "counts against it. Times: median over a codec's points of the best of "
     << args.peers.timing_repeats << " runs, wall clock.\n\n";

  const Json& avg = summary["average"];
  md << "## Average over meshes\n\n| codec | BD-rate | BD-rate 50–75 dB | BD-PSNR |";
  for (double p : kPsnrTargets) md << " bpv @" << p << " dB |";
  md << "\n|---|---:|---:|---:|";
  for (size_t i = 0; i < std::size(kPsnrTargets); ++i) md << "---:|";
  md << "\n";
  auto cell = [](const Json& v, const char* f, const char* suffix = "") {
    return v.is_number() ? fmt(v.get<double>(), f) + suffix : std::string("—");
  };
  for (auto it = avg.begin(); it != avg.end(); ++it) {
    const Json& c = it.value();
    md << "| " << it.key() << " | " << cell(c.value("bd_rate", Json()), "%+.1f", " %") << " | "
       << cell(c.value("bd_rate_50_75", Json()), "%+.1f", " %") << " | "
       << cell(c.value("bd_psnr", Json()), "%+.2f", " dB") << " |";
    for (double p : kPsnrTargets) md << " " << cell(c["bpv_at_psnr"][fmt(p, "%g")], "%.2f") << " |";
    md << "\n";
  }
  md << "\nAverages of a column are over the meshes where the value exists.\n";
  for (auto it = avg.begin(); it != avg.end(); ++it) {
    const Json& c = it.value();
    if (!c.contains("meshes_compared_50_75") || c["meshes_compared_50_75"].get<double>() == 0) continue;
    md << "\n" << it.key() << " smaller than " << kReference << " at every PSNR from 50 to 75 dB: "
       << fmt(c["meshes_smaller_50_75"].get<double>(), "%g") << " of " << fmt(c["meshes_compared_50_75"].get<double>(), "%g")
       << " meshes";
    if (c["bd_rate_all_points"].is_number())
      md << "; BD-rate with the points past " << fmt(args.nmc.max_bpv, "%g") << " bpv "
         << cell(c["bd_rate_all_points"], "%+.1f", " %");
    md << ".\n";
  }

  for (const MeshResult& m : results) {
    const Json& s = summary["meshes"][m.name];
    md << "\n## " << m.name << "\n\n" << m.vertices << " vertices, " << m.faces << " faces";
    if (m.floor_psnr) md << "; remesher floor (full normal mesh) " << fmt(*m.floor_psnr, "%.2f") << " dB";
    if (m.nmc_levels > 0)
      md << "; nmc: " << m.nmc_base_vertices << " base vertices, " << m.nmc_levels << " levels, encode "
         << fmt(m.nmc_encode_cpu_s, "%.1f") << " CPU s";
    md << ".\n\n";
    for (auto it = s["codecs"].begin(); it != s["codecs"].end(); ++it) {
      const Json& c = it.value();
      if (it.key() != "nmc" || !c.contains("smaller_50_75") || !c["smaller_50_75"]["comparable"].get<bool>()) continue;
      const Json& d = c["smaller_50_75"];
      md << "nmc against " << kReference << " from " << fmt(d["compared_from"].get<double>(), "%.1f") << " to "
         << fmt(d["compared_to"].get<double>(), "%.0f") << " dB: ";
      if (d["holds"].get<bool>()) {
        md << "smaller at every PSNR";
      } else {
        md << "not smaller at";
        for (size_t i = 0; i < d["not_smaller"].size(); ++i)
          md << (i ? "," : "") << " " << fmt(d["not_smaller"][i][0].get<double>(), "%.1f") << "–"
             << fmt(d["not_smaller"][i][1].get<double>(), "%.1f") << " dB";
        if (d["max_psnr"].get<double>() < d["compared_to"].get<double>())
          md << " (its whole file reaches " << fmt(d["max_psnr"].get<double>(), "%.1f") << " dB)";
      }
      md << ".\n\n";
    }
    const fs::path svg = fs::path(args.out) / (m.name + ".svg");
    std::error_code ec;
    const fs::path doc_dir = fs::absolute(args.doc).parent_path();
    const fs::path rel = fs::relative(fs::absolute(svg), doc_dir, ec);
    md << "![" << m.name << "](" << (ec ? svg.string() : rel.string()) << ")\n\n";
    md << "| codec | BD-rate | BD-rate 50–75 dB | BD-PSNR |";
    for (double p : kPsnrTargets) md << " bpv @" << p << " dB |";
    md << " encode s | decode s |\n|---|---:|---:|---:|";
    for (size_t i = 0; i < std::size(kPsnrTargets); ++i) md << "---:|";
    md << "---:|---:|\n";
    for (auto it = s["codecs"].begin(); it != s["codecs"].end(); ++it) {
      const Json& c = it.value();
      md << "| " << it.key() << " | " << cell(c.value("bd_rate", Json()), "%+.1f", " %") << " | "
         << cell(c.value("bd_rate_50_75", Json()), "%+.1f", " %") << " | "
         << cell(c.value("bd_psnr", Json()), "%+.2f", " dB") << " |";
      for (double p : kPsnrTargets) md << " " << cell(c["bpv_at_psnr"][fmt(p, "%g")], "%.2f") << " |";
      md << " " << cell(c["encode_s_median"], "%.4f") << " | " << cell(c["decode_s_median"], "%.4f") << " |\n";
    }
  }
  md << "\nEvery point is in `" << (fs::path(args.out) / "points.tsv").string() << "`, the summary in `"
     << (fs::path(args.out) / "summary.json").string() << "`.\n";
  return md.str();
}

int run_bench(BenchArgs args) {
  if (args.no_meshopt) args.peers.meshopt_raw = args.peers.meshopt_zstd = false;
  std::vector<std::pair<std::string, std::string>> inputs;
  for (const std::string& name : args.meshes) {
    const std::string file = find_mesh(args.corpus, name);
    if (file.empty()) warn("mesh " + name + " not found in " + args.corpus + " (skipped)");
    else inputs.emplace_back(name, file);
  }
  if (inputs.empty()) throw InputError("no mesh found in " + args.corpus + " (fetch it with tools/get-corpus.sh DIR)");
  std::error_code ec;
  fs::create_directories(args.out, ec);
  if (ec) throw InputError("cannot create " + args.out + ": " + ec.message());

  const std::vector<bench::PeerJob> jobs = bench::peer_jobs(args.peers);
  Progress progress;
  progress.add(inputs.size() * (1 + jobs.size() + (args.no_nmc ? 0 : 1)));
  std::vector<MeshResult> results;
  for (const auto& [name, file] : inputs) {
    MeshResult m;
    m.name = name;
    m.file = file;
    StatusOr<TriMesh> loaded = read_mesh(file);
    if (!loaded.is_ok()) {  // one bad file must not cost the whole run
      progress.finish();
      warn(file + ": " + loaded.status().to_string() + " (skipped)");
      progress.step(name + ": skipped");
      progress.remove(jobs.size() + (args.no_nmc ? 0 : 1));
      continue;
    }
    const TriMesh original = std::move(loaded).value();
    m.vertices = original.points.size();
    m.faces = original.faces.size();
    const SurfaceDistance tree(original);
    const std::vector<Vec3> samples = sample_surface(original, args.metro);
    progress.step(name + ": loaded, " + std::to_string(m.vertices) + " vertices");

    auto measure = [&](const CodecPoint& p) {
      if (p.decoded.faces.empty()) throw std::runtime_error("decoded mesh has no faces");
      const MetroResult d = metro(original, tree, samples, p.decoded, args.metro);
      Row r;
      r.mesh = name, r.codec = p.codec, r.setting = p.setting, r.bytes = p.bytes;
      r.bpv = 8.0 * static_cast<double>(p.bytes) / static_cast<double>(m.vertices);
      r.psnr = d.psnr, r.rms_rel = d.rms / d.diagonal_a, r.hausdorff_rel = d.hausdorff / d.diagonal_a;
      r.encode_s = p.encode_s, r.decode_s = p.decode_s;
      r.past_max = p.setting.size() >= std::strlen(bench::kPastMaxMark) &&
                   p.setting.compare(p.setting.size() - std::strlen(bench::kPastMaxMark), std::string::npos,
                                     bench::kPastMaxMark) == 0;
      m.rows.push_back(r);
    };
    for (const bench::PeerJob& job : jobs) {
      const std::string what = name + " " + job.codec + " " + job.setting;
      try {
        measure(job.run(original));
      } catch (const std::exception& e) {
        progress.finish();
        warn(what + ": " + e.what());
      }
      progress.step(what);
    }
    if (!args.no_nmc) {
      try {
        bench::NmcCurve curve = bench::nmc_curve(original, args.nmc);
        m.nmc_encode_cpu_s = curve.encode_cpu_s;
        m.nmc_base_vertices = curve.base_vertices;
        m.nmc_levels = curve.levels;
        m.nmc_candidates = curve.candidates;
        progress.step(name + " nmc: " + std::to_string(curve.points.size()) + " prefixes");
        progress.add(curve.points.size() + (curve.remesh_floor ? 1 : 0));
        if (curve.remesh_floor) {
          m.floor_psnr = metro(original, tree, samples, *curve.remesh_floor, args.metro).psnr;
          progress.step(name + " nmc remesher floor");
        }
        for (CodecPoint& p : curve.points) {
          const std::string what = name + " " + p.codec + " " + p.setting;
          try {
            measure(p);
          } catch (const std::exception& e) {
            progress.finish();
            warn(what + ": " + e.what());
          }
          p.decoded = {};  // free the mesh as soon as it is measured
          progress.step(what);
        }
      } catch (const std::exception& e) {
        progress.finish();
        warn(name + " nmc: " + e.what());
        progress.step(name + " nmc: failed");
      }
    }

    // The plot of this mesh.
    std::vector<bench::PlotSeries> series;
    for (const std::string& codec : codec_order(m.rows)) series.push_back({codec, curve_of(m.rows, codec)});
    bench::PlotOptions plot;
    plot.title = name + " (" + std::to_string(m.vertices) + " vertices)";
    write_text_atomic((fs::path(args.out) / (name + ".svg")).string(), bench::plot_svg(series, plot));
    results.push_back(std::move(m));
  }
  progress.finish();
  if (results.empty()) throw InputError("none of the meshes could be read");

  // points.tsv
  std::ostringstream tsv;
  tsv << "mesh\tcodec\tsetting\tbytes\tbpv\tpsnr\trms_rel\thausdorff_rel\tencode_s\tdecode_s\n";
  for (const MeshResult& m : results)
    for (const Row& r : m.rows)
      tsv << r.mesh << "\t" << r.codec << "\t" << r.setting << "\t" << r.bytes << "\t" << fmt(r.bpv, "%.6f") << "\t"
          << fmt(r.psnr, "%.4f") << "\t" << fmt(r.rms_rel, "%.6e") << "\t" << fmt(r.hausdorff_rel, "%.6e") << "\t"
          << fmt(r.encode_s, "%.6f") << "\t" << fmt(r.decode_s, "%.6f") << "\n";
  write_text_atomic((fs::path(args.out) / "points.tsv").string(), tsv.str());

  // summary.json: per mesh and averaged over meshes.
  const std::time_t now = std::time(nullptr);
  char when[64];
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  Json summary;
  summary["command"] = command_line(args);
  summary["date"] = when;
  summary["machine"] = machine_description();
  summary["reference"] = kReference;
  summary["metro"] = {{"samples_per_face", args.metro.samples_per_face},
                      {"min_samples", args.metro.min_samples},
                      {"seed", args.metro.seed}};
  summary["bd_method"] = "piecewise cubic (PCHIP) Bjontegaard, log10(bpv) vs PSNR, frontier points";
  std::map<std::string, std::map<std::string, std::vector<double>>> sums;  // codec → field → values
  std::vector<std::string> all_codecs;
  for (const MeshResult& m : results) {
    Json mj = {{"file", m.file}, {"vertices", m.vertices}, {"faces", m.faces},
                         {"remesh_floor_psnr", opt_json(m.floor_psnr)},
                         {"nmc_base_vertices", m.nmc_base_vertices},
                         {"nmc_levels", m.nmc_levels},
                         {"nmc_encode_cpu_s", m.nmc_encode_cpu_s}};
    for (const std::string& codec : codec_order(m.rows)) {
      if (std::find(all_codecs.begin(), all_codecs.end(), codec) == all_codecs.end()) all_codecs.push_back(codec);
      const Json c = codec_summary(m.rows, codec);
      mj["codecs"][codec] = c;
      if (c.contains("smaller_50_75") && c["smaller_50_75"]["comparable"].get<bool>())
        sums[codec]["smaller_50_75"].push_back(c["smaller_50_75"]["holds"].get<bool>() ? 1.0 : 0.0);
      for (const char* field : {"bd_rate", "bd_psnr", "bd_rate_50_75", "bd_rate_all_points"})
        if (c.contains(field) && c[field].is_number()) sums[codec][field].push_back(c[field].get<double>());
      for (double p : kPsnrTargets) {
        const Json& v = c["bpv_at_psnr"][fmt(p, "%g")];
        if (v.is_number()) sums[codec]["bpv@" + fmt(p, "%g")].push_back(v.get<double>());
      }
    }
    mj["nmc_base_search"] = base_search_json(m);
    summary["meshes"][m.name] = mj;
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? Json(nullptr) : Json(s / static_cast<double>(v.size()));
  };
  summary["average"] = Json::object();
  for (const std::string& codec : all_codecs) {
    Json a;
    auto& f = sums[codec];
    if (codec != kReference) {
      a["bd_rate"] = mean(f["bd_rate"]);
      a["bd_psnr"] = mean(f["bd_psnr"]);
      a["bd_rate_50_75"] = mean(f["bd_rate_50_75"]);
      a["bd_rate_all_points"] = mean(f["bd_rate_all_points"]);
      a["meshes_with_bd_rate"] = f["bd_rate"].size();
      double holds = 0;
      for (double x : f["smaller_50_75"]) holds += x;
      a["meshes_smaller_50_75"] = holds;
      a["meshes_compared_50_75"] = f["smaller_50_75"].size();
    }
    for (double p : kPsnrTargets) a["bpv_at_psnr"][fmt(p, "%g")] = mean(f["bpv@" + fmt(p, "%g")]);
    summary["average"][codec] = a;
  }
  write_text_atomic((fs::path(args.out) / "summary.json").string(), summary.dump(2) + "\n");
  if (!args.doc.empty()) write_text_atomic(args.doc, markdown(args, results, summary, when));

  // A short table on stdout.
  std::printf("%-12s %-13s %9s %9s %9s %9s %9s\n", "mesh", "codec", "BD-rate", "bpv@55", "bpv@60", "bpv@70", "bpv@75");
  auto show = [](const Json& v, const char* f) { return v.is_number() ? fmt(v.get<double>(), f) : "-"; };
  for (const MeshResult& m : results) {
    for (auto it = summary["meshes"][m.name]["codecs"].begin(); it != summary["meshes"][m.name]["codecs"].end(); ++it) {
      const Json& c = it.value();
      std::printf("%-12s %-13s %9s %9s %9s %9s %9s\n", m.name.c_str(), it.key().c_str(),
                  show(c.value("bd_rate", Json()), "%+.1f%%").c_str(), show(c["bpv_at_psnr"]["55"], "%.2f").c_str(),
                  show(c["bpv_at_psnr"]["60"], "%.2f").c_str(), show(c["bpv_at_psnr"]["70"], "%.2f").c_str(),
                  show(c["bpv_at_psnr"]["75"], "%.2f").c_str());
    }
  }
  for (auto it = summary["average"].begin(); it != summary["average"].end(); ++it) {
    const Json& c = it.value();
    std::printf("%-12s %-13s %9s %9s %9s %9s %9s\n", "average", it.key().c_str(),
                show(c.value("bd_rate", Json()), "%+.1f%%").c_str(), show(c["bpv_at_psnr"]["55"], "%.2f").c_str(),
                show(c["bpv_at_psnr"]["60"], "%.2f").c_str(), show(c["bpv_at_psnr"]["70"], "%.2f").c_str(),
                show(c["bpv_at_psnr"]["75"], "%.2f").c_str());
  }
  std::printf("wrote %s/{points.tsv,summary.json,<mesh>.svg}%s\n", args.out.c_str(),
              args.doc.empty() ? "" : (" and " + args.doc).c_str());
  return kExitOk;
}

}  // namespace

void add_bench_command(CLI::App& root, Commands& commands) {
  CLI::App* app = root.add_subcommand("bench", "rate-distortion benchmark against Draco and meshoptimizer");
  auto args = std::make_shared<BenchArgs>();
  app->add_option("--corpus", args->corpus, "directory holding the meshes (tools/get-corpus.sh DIR)")
      ->capture_default_str();
  app->add_option("--out", args->out, "output directory: points.tsv, summary.json, one SVG per mesh")
      ->capture_default_str();
  app->add_option("--meshes", args->meshes, "comma-separated mesh names (file stem in the corpus)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--doc", args->doc, "also write the Markdown results page to FILE (e.g. docs/benchmark.md)");
  app->add_option("--samples-per-face", args->metro.samples_per_face, "metro: area samples per face, at least")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app->add_option("--min-samples", args->metro.min_samples, "metro: area samples per side, at least")
      ->capture_default_str();
  app->add_option("--draco-levels", args->peers.draco_levels, "Draco compression levels, comma separated (7 is the reference)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--timing-repeats", args->peers.timing_repeats, "peer times are the best of N runs")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app->add_flag("--no-meshopt", args->no_meshopt, "skip the meshoptimizer peers");
  app->add_flag("--no-nmc", args->no_nmc, "skip the nmc curve");
  app->add_option("--levels", args->nmc.levels, "nmc: quadrisection levels")->capture_default_str();
  app->add_option("--tolerance", args->nmc.tolerance,
                  "nmc: adaptive refinement tolerance relative to the diagonal (0: uniform; default: the encoder's)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--base-search-steps", args->nmc.base_search_steps,
                  "nmc: with an automatic base, at most N larger bases tried (0: the remesher's automatic base only)")
      ->capture_default_str();
  app->add_option("--base-vertices", args->nmc.base_vertices, "nmc: base mesh size (0: automatic)")
      ->capture_default_str();
  app->add_option("--prefixes", args->nmc.prefixes,
                  "nmc: decoded prefixes from 0.25 to 16 bpv, spaced geometrically (the BD figures use these)")
      ->capture_default_str()
      ->check(CLI::Range(12, 256));
  app->add_option("--past-max-prefixes", args->nmc.past_max_prefixes,
                  "nmc: prefixes past 16 bpv up to the whole file (the last), for the rates at given PSNRs and the "
                  "50-75 dB comparison; not in the BD figures (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  app->add_option_function<double>(
         "--gamma", [args](double g) { args->nmc.gamma_eighths = static_cast<int>(std::lround(8 * g)); },
         "nmc: level weight exponent (level j weighted 2^(-gamma*j)), rounded to eighths (default 0.5)")
      ->check(CLI::Range(0.0, 4.0));
  app->add_flag_function(
      "--no-tangential", [args](int64_t) { args->nmc.tangential = false; },
      "nmc: drop the tangential components of non-normal vertices");
  app->add_option_function<double>(
         "--tangential-weight", [args](double w) { args->nmc.tangential_eighths = static_cast<int>(std::lround(8 * w)); },
         "nmc: tangential steps 2^(W + S*j) times the normal one at level j: W, rounded to eighths (default: the encoder's)")
      ->check(CLI::Range(0.0, 8.0));
  app->add_option_function<double>(
         "--tangential-slope",
         [args](double w) { args->nmc.tangential_slope_eighths = static_cast<int>(std::lround(8 * w)); },
         "nmc: S of --tangential-weight, rounded to eighths (default: the encoder's)")
      ->check(CLI::Range(0.0, 4.0));
  add_finest_fit_options(app, args->nmc.finest_fit);
  add_area_cap_option(app, args->nmc.area_cap);
  add_area_cap_retry_option(app, args->nmc.retry_area_cap);
  add_base_split_retry_option(app, args->nmc.retry_base_split);
  add_base_split_options(app, args->nmc.base_split);
  commands.push_back({app, [args] { return run_bench(*args); }});
}

}  // namespace nmc::cli
