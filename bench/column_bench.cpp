// runout_bench: engine throughput on the paper's example column (examples/column-*.json: R_i/d = 5,
// alpha = 2, d = 2 mm, mu_p = mu_w = 0.4, e = 0.1). For each grain model it builds the column, releases it
// (the tube is deleted at t = 0, as in runColumn) and times a fixed number of steps, `repeat` times, each
// on a freshly built column. Reported per repeat and as the median: particle-steps/s (grains x steps /
// wall seconds of the stepping loop), wall, steps, grains, the solver's stage times
// (SolverStats::stage_s), list rebuilds, grain and feature pairs (listed, and evaluated per step), and
// memory per grain.
//
// It drives engine::Solver directly rather than runScene: the window is then exactly `steps` steps (no
// stop rule, no t_max rounding) and the wall time excludes building the column, which for Voronoi grains
// (CGAL) costs more than a short window of steps.
//
// The first force evaluation (the first list build) happens before the timed window, so the window
// measures the steady stepping; list rebuilds inside it are timed as the "broad" stage. The first force
// evaluation is timed on its own (prime_s, of it the list build first_build_s), and `--warmup W` steps
// after it run outside the window too (warmup_s): the first steps after the build still run on a cold
// cache and, under feature_sum, on clear bounds that restart at the build (docs/patch-contacts.md 5b).
// The window's two halves are timed apart (window_halves_s): when they agree the window is steady.
//
// Usage: runout_bench [--model sphere|voronoi|both] [--steps N] [--repeat R] [--config FILE] [--json]
//                     [--threads T] [--grains N | --sweep [--sizes N1,N2,...]] [--packed]
//                     [--contact-model feature_sum|patch] [--warmup W]
//   --steps   steps per repeat (default 20000 for spheres, 3000 for Voronoi grains; with --grains or
//             --sweep: a budget of 2e7 sphere / 2e6 Voronoi particle-steps per repeat, at least 20 steps)
//   --repeat  repeats per model (default 3)
//   --config  a column config (docs/config.md) instead of the built-in example scene; the model is the
//             config's grain_model and --model is ignored
//   --json    one JSON object on stdout instead of the human lines
//   --threads threads of the step (SolverParams::threads; default 1, 0 = every core)
//   --grains  the example column (alpha = 2) scaled to about N grains
//   --sweep   a size sweep: N = 1e3, 1e4, 1e5 (and 1e6 for spheres), or the --sizes list
//   --packed  keep the tube (the packed column at rest inside it) instead of releasing it
//   --warmup  steps after the first force evaluation and before the timed window (default 0): e.g.
//             `--warmup 8000 --steps 1000` is about 0.050-0.056 s after the release of the example column
//             at dt_safety 0.15. Under `valgrind --tool=callgrind --instr-atstart=no` the instrumentation
//             starts at the window (CALLGRIND_START_INSTRUMENTATION), so the warm-up runs uninstrumented.
//   --pause-before-window  stop the process (SIGSTOP) before each timed window; it goes on at SIGCONT. For
//             a quiet window after a build and warm-up under load: bench/size_sweep.sh --quiet CMD
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "engine/scene/column.h"
#include "engine/world/solver.h"
#include "pipeline/column_job.h"
#include "proto/column_config.h"

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_START_INSTRUMENTATION
#endif

namespace {

using runout::engine::ColumnDef;
using runout::engine::ContactModel;
using runout::engine::GrainShape;
using runout::engine::SolverStats;
using Clock = std::chrono::steady_clock;

constexpr const char* kStageNames[SolverStats::kStageCount] = {"external", "broad",     "contacts",
                                                               "walls",    "integrate", "checks"};

/// Resident and peak resident set size of this process [bytes], from /proc/self/status.
struct Rss {
  long rss_bytes = 0;  ///< VmRSS
  long hwm_bytes = 0;  ///< VmHWM (peak)
};

Rss readRss() {
  Rss r;
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    long kb = 0;
    if (std::sscanf(line.c_str(), "VmRSS: %ld kB", &kb) == 1) r.rss_bytes = kb * 1024;
    if (std::sscanf(line.c_str(), "VmHWM: %ld kB", &kb) == 1) r.hwm_bytes = kb * 1024;
  }
  return r;
}

/// CPU time of this process [s] (CLOCK_PROCESS_CPUTIME_ID): on a loaded machine the wall time of a
/// one-thread window counts the time other processes held the core, its CPU time does not (shared caches
/// still slow it).
double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

template <class T>
std::size_t bytesOf(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

/// Heap bytes held by the World's arrays and shape table (capacities, not sizes): the exact footprint of
/// the state, next to the RSS numbers that also see allocator slack and pages.
std::size_t worldBytes(const runout::engine::World& w) {
  const runout::engine::ShapeTable& s = w.shapes;
  return bytesOf(w.mass) + bytesOf(w.inv_mass) + bytesOf(w.inertia) + bytesOf(w.radius) +
         bytesOf(w.bound_radius) + bytesOf(w.volume) + bytesOf(w.x) + bytesOf(w.v) + bytesOf(w.q) +
         bytesOf(w.L) + bytesOf(w.omega) + bytesOf(w.rot) + bytesOf(w.force) + bytesOf(w.torque) +
         bytesOf(w.vert_world) + bytesOf(w.normal_world) + bytesOf(s.vert_begin) + bytesOf(s.edge_begin) +
         bytesOf(s.face_begin) + bytesOf(s.vert_body) + bytesOf(s.edge) + bytesOf(s.face_vert_begin) +
         bytesOf(s.face_vert) + bytesOf(s.face_normal_body);
}

/// The example scene of examples/column-sphere.json / column-voronoi.json as an engine definition.
ColumnDef exampleDef(GrainShape model) {
  ColumnDef d;
  d.model = model;
  d.d_m = 0.002;
  d.R_i_m = 5 * d.d_m;
  d.H_i_m = 2 * d.R_i_m;
  d.kept_fraction = 0.8;
  d.regularity = 0.5;
  d.sphero_radius_m = 0.05 * d.d_m;
  d.density_kg_m3 = 2650.0;
  d.restitution = 0.1;
  d.k_n_N_m = 4e3;
  d.k_t_ratio = 0.5;
  d.mu_p = 0.4;
  d.mu_w = 0.4;
  d.mu_tube = 0.0;
  d.mu_roll = 0.1;
  d.dt_safety = 0.05;
  d.skin_m = 0.1 * d.d_m;
  d.seed = 1;
  return d;
}

struct RepeatResult {
  int n_grains = 0;
  std::int64_t steps = 0;
  double dt_s = 0.0;
  double build_s = 0.0;        ///< building the column (not in wall_s)
  double prime_s = 0.0;        ///< the first force evaluation, with the first list build (not in wall_s)
  double first_build_s = 0.0;  ///< of prime_s, the list build (SolverStats::rebuild_s)
  double prime_cpu_s = 0.0;    ///< the process's CPU time over prime_s
  std::int64_t warmup_steps = 0;
  double warmup_s = 0.0;               ///< the warm-up steps (not in wall_s)
  double half_wall_s[2] = {0.0, 0.0};  ///< the window's first and second half (steps / 2 each)
  double wall_s = 0.0;                 ///< the stepping loop
  double cpu_s =
      0.0;  ///< the process's CPU time over the stepping loop (all threads; less load-bound than wall)
  double particle_steps_per_s = 0.0;
  SolverStats stats;
  bool failed = false;
  std::string failure;
  double final_kinetic_J = 0.0;
  Rss before, after_build, after_run;
  std::size_t world_bytes = 0;
  std::vector<runout::engine::MemoryItem> components;  ///< Solver::memoryUse after the run
  int threads = 1;
};

RepeatResult runOnce(const ColumnDef& def, std::int64_t steps, std::int64_t warmup, int threads, bool packed,
                     bool pause) {
  RepeatResult r;
  r.before = readRss();
  const auto b0 = Clock::now();
  runout::engine::ColumnScene scene = runout::engine::buildColumn(def);
  r.build_s = std::chrono::duration<double>(Clock::now() - b0).count();
  r.after_build = readRss();
  r.n_grains = scene.world.size();
  r.dt_s = scene.params.dt_s;
  scene.params.threads = threads;
  {
    runout::engine::Solver solver(scene.world, scene.params);
    if (!packed) solver.removeTube();  // instantaneous release from rest, as runScene does with settle_s = 0
    const double pc0 = processCpuSeconds();
    const auto p0 = Clock::now();
    solver.primeForces();  // the first list build, outside the window
    const auto w0 = Clock::now();
    r.prime_cpu_s = processCpuSeconds() - pc0;
    r.prime_s = std::chrono::duration<double>(w0 - p0).count();
    r.first_build_s = solver.stats().rebuild_s;
    std::int64_t k = 0;
    while (k < warmup && solver.step()) ++k;
    r.warmup_steps = k;
    const bool ok = !solver.failure().failed;
    if (pause) std::raise(SIGSTOP);   // --pause-before-window: whoever sent SIGCONT times the window alone
    CALLGRIND_START_INSTRUMENTATION;  // a no-op outside valgrind
    const SolverStats primed = solver.stats();
    const double c0 = processCpuSeconds();
    const auto t0 = Clock::now();
    r.warmup_s = std::chrono::duration<double>(t0 - w0).count();
    auto th = t0;
    k = 0;
    for (; ok && k < steps; ++k) {
      if (k == steps / 2) th = Clock::now();
      if (!solver.step()) break;
    }
    const auto t1 = Clock::now();
    r.cpu_s = processCpuSeconds() - c0;
    r.wall_s = std::chrono::duration<double>(t1 - t0).count();
    r.half_wall_s[0] = std::chrono::duration<double>(th - t0).count();
    r.half_wall_s[1] = std::chrono::duration<double>(t1 - th).count();
    r.steps = k;
    r.stats = solver.stats();
    for (int s = 0; s < SolverStats::kStageCount; ++s) r.stats.stage_s[s] -= primed.stage_s[s];
    r.stats.rebuilds -= primed.rebuilds;
    r.stats.partial_rebuilds -= primed.partial_rebuilds;
    r.stats.relisted_grains -= primed.relisted_grains;
    r.stats.rebuild_s -= primed.rebuild_s;
    r.threads = solver.threads();
    r.failed = solver.failure().failed;
    r.failure = solver.failure().message;
    r.final_kinetic_J = runout::engine::kineticEnergy(scene.world).total();
    r.after_run = readRss();  // solver lists still alive
    r.components = solver.memoryUse();
    r.world_bytes = worldBytes(scene.world);  // after the solver sized the derived arrays (rot, ...)
  }
  r.particle_steps_per_s = r.wall_s > 0.0 ? static_cast<double>(r.n_grains) * r.steps / r.wall_s : 0.0;
  return r;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

nlohmann::json repeatJson(const RepeatResult& r) {
  nlohmann::json stages;
  for (int k = 0; k < SolverStats::kStageCount; ++k) stages[kStageNames[k]] = r.stats.stage_s[k];
  return {{"particle_steps_per_s", r.particle_steps_per_s},
          {"threads", r.threads},
          {"wall_s", r.wall_s},
          {"cpu_s", r.cpu_s},
          {"build_s", r.build_s},
          {"prime_s", r.prime_s},
          {"first_build_s", r.first_build_s},
          {"prime_cpu_s", r.prime_cpu_s},
          {"warmup_steps", r.warmup_steps},
          {"warmup_s", r.warmup_s},
          {"window_halves_s", {r.half_wall_s[0], r.half_wall_s[1]}},
          {"steps", r.steps},
          {"n_grains", r.n_grains},
          {"stage_s", stages},
          {"rebuilds", r.stats.rebuilds},
          {"partial_rebuilds", r.stats.partial_rebuilds},
          {"relisted_grains", r.stats.relisted_grains},
          {"rebuild_s", r.stats.rebuild_s},
          {"grain_pairs", r.stats.grain_pairs},
          {"feature_pairs", r.stats.feature_pairs},
          {"active_contacts", r.stats.active_contacts},
          {"feature_evals_per_step",
           r.steps > 0 ? static_cast<double>(r.stats.feature_evals) / static_cast<double>(r.steps) : 0.0},
          {"max_springs_per_pair", r.stats.max_springs_per_pair},
          {"final_kinetic_J", r.final_kinetic_J},
          {"failed", r.failed},
          {"failure", r.failure}};
}

/// Memory per grain from the first repeat (later repeats reuse freed heap and see ~0).
nlohmann::json memoryJson(const RepeatResult& r) {
  const double n = std::max(1, r.n_grains);
  nlohmann::json bytes = nlohmann::json::object(), blocks = nlohmann::json::object();
  double total = 0.0, total_blocks = 0.0;
  for (const runout::engine::MemoryItem& c : r.components) {
    bytes[c.name] = static_cast<double>(c.bytes) / n;
    blocks[c.name] = static_cast<double>(c.blocks) / n;
    total += static_cast<double>(c.bytes);
    total_blocks += static_cast<double>(c.blocks);
  }
  return {
      {"components_bytes_per_grain", bytes},
      {"components_blocks_per_grain", blocks},
      {"engine_bytes_per_grain", total / n},
      {"engine_blocks_per_grain", total_blocks / n},
      {"world_arrays_bytes_per_grain", static_cast<double>(r.world_bytes) / n},
      {"rss_after_build_bytes_per_grain",
       static_cast<double>(r.after_build.rss_bytes - r.before.rss_bytes) / n},
      {"hwm_build_bytes_per_grain", static_cast<double>(r.after_build.hwm_bytes - r.before.hwm_bytes) / n},
      {"rss_after_run_bytes_per_grain", static_cast<double>(r.after_run.rss_bytes - r.before.rss_bytes) / n},
      {"hwm_run_bytes_per_grain", static_cast<double>(r.after_run.hwm_bytes - r.before.hwm_bytes) / n},
      {"note",
       "components: Solver::memoryUse after the run, capacity x element size of the world's and the solver's "
       "containers by part, and their heap blocks (each costs the allocator ~16-31 B more); engine: their "
       "sum; "
       "world_arrays: capacity x element size of every World / ShapeTable vector after the run (exact state "
       "footprint, solver lists excluded); "
       "rss_after_build: VmRSS after buildColumn minus before (the built world as resident, with allocator "
       "slack); hwm_build: VmHWM increase over buildColumn (transient peak, CGAL for Voronoi); rss/hwm_run: "
       "the same after the timed steps with the solver's contact lists alive. First repeat; "
       "/proc/self/status"}};
}

struct ModelResult {
  std::string model;
  std::vector<RepeatResult> repeats;
};

/// The example column scaled (alpha = 2 kept) to about `n` grains: R^3 from the grain count of a
/// column of solid fraction phi, N = phi pi R^2 (2 R) / v_grain.
ColumnDef scaledDef(GrainShape model, double n) {
  ColumnDef d = exampleDef(model);
  const double v_grain = model == GrainShape::kSphere ? runout::engine::kPi * d.d_m * d.d_m * d.d_m / 6.0
                                                      : d.d_m * d.d_m * d.d_m;
  const double phi = model == GrainShape::kSphere ? 0.59 : 0.8;
  d.R_i_m = std::cbrt(n * v_grain / (2.0 * runout::engine::kPi * phi));
  d.H_i_m = 2.0 * d.R_i_m;
  return d;
}

void printHuman(const ModelResult& m) {
  const RepeatResult& r0 = m.repeats.front();
  std::printf("== %s: %d grains, %d threads, dt = %.4g s, %lld steps per repeat (%.4g s simulated)\n",
              m.model.c_str(), r0.n_grains, r0.threads, r0.dt_s, static_cast<long long>(r0.steps),
              r0.dt_s * static_cast<double>(r0.steps));
  std::vector<double> pss;
  for (std::size_t i = 0; i < m.repeats.size(); ++i) {
    const RepeatResult& r = m.repeats[i];
    pss.push_back(r.particle_steps_per_s);
    std::printf(
        "  repeat %zu: %.4g particle-steps/s, wall %.3f s (halves %.3f, %.3f s; build %.3f s, first force "
        "evaluation %.3f s of which list build %.3f s, %lld warm-up steps %.3f s), %lld steps, rebuilds "
        "%lld, "
        "grain pairs %lld, feature pairs %lld (%.0f evaluated per step), active contacts %lld%s\n",
        i + 1, r.particle_steps_per_s, r.wall_s, r.half_wall_s[0], r.half_wall_s[1], r.build_s, r.prime_s,
        r.first_build_s, static_cast<long long>(r.warmup_steps), r.warmup_s, static_cast<long long>(r.steps),
        static_cast<long long>(r.stats.rebuilds), static_cast<long long>(r.stats.grain_pairs),
        static_cast<long long>(r.stats.feature_pairs),
        r.steps > 0 ? static_cast<double>(r.stats.feature_evals) / static_cast<double>(r.steps) : 0.0,
        static_cast<long long>(r.stats.active_contacts), r.failed ? "  FAILED" : "");
    std::printf("            stages [s]:");
    for (int k = 0; k < SolverStats::kStageCount; ++k)
      std::printf(" %s %.3f", kStageNames[k], r.stats.stage_s[k]);
    std::printf(" (of broad, rebuilds %.3f: %lld partial, %lld grains re-listed)\n", r.stats.rebuild_s,
                static_cast<long long>(r.stats.partial_rebuilds),
                static_cast<long long>(r.stats.relisted_grains));
    if (r.failed) std::printf("            failure: %s\n", r.failure.c_str());
  }
  std::printf("  median: %.4g particle-steps/s\n", median(pss));
  const nlohmann::json mem = memoryJson(r0);
  std::printf(
      "  memory per grain (first repeat): world arrays %.0f B; VmRSS after build +%.0f B; VmHWM over build "
      "+%.0f B; VmRSS after run +%.0f B; VmHWM over build+run +%.0f B\n",
      mem["world_arrays_bytes_per_grain"].get<double>(), mem["rss_after_build_bytes_per_grain"].get<double>(),
      mem["hwm_build_bytes_per_grain"].get<double>(), mem["rss_after_run_bytes_per_grain"].get<double>(),
      mem["hwm_run_bytes_per_grain"].get<double>());
  std::printf("  engine containers per grain: %.0f B in %.2f heap blocks:",
              mem["engine_bytes_per_grain"].get<double>(), mem["engine_blocks_per_grain"].get<double>());
  for (const auto& [name, b] : mem["components_bytes_per_grain"].items())
    if (b.get<double>() > 0.0) std::printf(" %s %.0f", name.c_str(), b.get<double>());
  std::printf("\n");
}

nlohmann::json modelJson(const ModelResult& m) {
  std::vector<double> pss, wall;
  nlohmann::json reps = nlohmann::json::array();
  for (const RepeatResult& r : m.repeats) {
    pss.push_back(r.particle_steps_per_s);
    wall.push_back(r.wall_s);
    reps.push_back(repeatJson(r));
  }
  const RepeatResult& r0 = m.repeats.front();
  return {{"n_grains", r0.n_grains},
          {"threads", r0.threads},
          {"steps", r0.steps},
          {"warmup_steps", r0.warmup_steps},
          {"dt_s", r0.dt_s},
          {"simulated_s", r0.dt_s * static_cast<double>(r0.steps)},
          {"median_particle_steps_per_s", median(pss)},
          {"median_wall_s", median(wall)},
          {"repeats", reps},
          {"memory", memoryJson(r0)}};
}

int usage(const char* msg) {
  std::cerr << "runout_bench: " << msg
            << "\nusage: runout_bench [--model sphere|voronoi|both] [--steps N] [--repeat R] [--config FILE] "
               "[--json] [--threads T] [--grains N | --sweep [--sizes N1,N2,...]] [--packed] "
               "[--contact-model feature_sum|patch] [--warmup W]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string model = "both";
  std::int64_t steps = -1;
  std::int64_t warmup = 0;
  int repeat = 3;
  bool json = false;
  std::string config_path;
  int threads = 1;
  double grains = 0.0;
  bool sweep = false, packed = false, pause = false;
  std::vector<double> sizes;
  std::string contact_model;  // empty: each case's own (the config's, or the default feature_sum)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::cerr << "runout_bench: " << name << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--model") {
      model = value("--model");
    } else if (a == "--steps") {
      steps = std::atoll(value("--steps"));
      if (steps <= 0) return usage("--steps must be a positive integer");
    } else if (a == "--warmup") {
      warmup = std::atoll(value("--warmup"));
      if (warmup < 0) return usage("--warmup must be a non-negative integer");
    } else if (a == "--repeat") {
      repeat = std::atoi(value("--repeat"));
      if (repeat <= 0) return usage("--repeat must be a positive integer");
    } else if (a == "--config") {
      config_path = value("--config");
    } else if (a == "--json") {
      json = true;
    } else if (a == "--threads") {
      threads = std::atoi(value("--threads"));
      if (threads < 0 || threads > 256) return usage("--threads must be 0 (every core) to 256");
    } else if (a == "--grains") {
      grains = std::atof(value("--grains"));
      if (!(grains >= 1.0)) return usage("--grains must be a positive number");
    } else if (a == "--sweep") {
      sweep = true;
    } else if (a == "--sizes") {
      std::stringstream list(value("--sizes"));
      for (std::string item; std::getline(list, item, ',');) {
        const double n = std::atof(item.c_str());
        if (!(n >= 1.0)) return usage("--sizes: a comma-separated list of grain counts");
        sizes.push_back(n);
      }
    } else if (a == "--pause-before-window") {
      pause = true;
    } else if (a == "--packed") {
      packed = true;
    } else if (a == "--contact-model") {
      contact_model = value("--contact-model");
      if (contact_model != "feature_sum" && contact_model != "patch")
        return usage("--contact-model must be feature_sum or patch");
    } else if (a == "-h" || a == "--help") {
      std::cout
          << "usage: runout_bench [--model sphere|voronoi|both] [--steps N] [--repeat R] [--config FILE] "
             "[--json] [--threads T] [--grains N | --sweep [--sizes N1,N2,...]] [--packed] "
             "[--contact-model feature_sum|patch] [--warmup W]\n"
             "  default steps: 20000 (sphere), 3000 (voronoi); default repeat: 3; default threads: 1\n";
      return 0;
    } else {
      return usage(("unknown argument '" + a + "'").c_str());
    }
  }

  std::vector<std::pair<std::string, ColumnDef>> defs;
  if (!config_path.empty()) {
    std::ifstream f(config_path, std::ios::binary);
    if (!f) return usage(("cannot read " + config_path).c_str());
    std::stringstream ss;
    ss << f.rdbuf();
    const auto cfg = runout::proto::decodeColumnConfig(ss.str());
    if (!cfg) {
      std::cerr << "runout_bench: " << config_path << ": " << cfg.error().describe() << "\n";
      return 5;
    }
    const ColumnDef d = runout::pipeline::toColumnDef(*cfg);
    defs.emplace_back(d.model == GrainShape::kSphere ? "sphere" : "voronoi", d);
  } else {
    if (model != "sphere" && model != "voronoi" && model != "both")
      return usage("--model must be sphere, voronoi or both");
    for (GrainShape shape : {GrainShape::kSphere, GrainShape::kSpheroPolyhedron}) {
      const std::string name = shape == GrainShape::kSphere ? "sphere" : "voronoi";
      if (model != "both" && model != name) continue;
      std::vector<double> ns;
      if (sweep) {
        ns = sizes.empty() ? std::vector<double>{1e3, 1e4, 1e5} : sizes;
        if (sizes.empty() && shape == GrainShape::kSphere) ns.push_back(1e6);
      } else if (grains > 0.0) {
        ns = {grains};
      }
      if (ns.empty()) defs.emplace_back(name, exampleDef(shape));
      for (double n : ns)
        defs.emplace_back(name + "_" + std::to_string(std::llround(n)), scaledDef(shape, n));
    }
  }
  // The sphero-polyhedral contact law of every case (spheres have one law): the size sweep of the patch
  // law's pairs-only lists (docs/engine.md 17) without a config per size.
  if (!contact_model.empty())
    for (auto& [name, def] : defs)
      def.contact_model = contact_model == "patch" ? ContactModel::kPatch : ContactModel::kFeatureSum;
  const bool scaled = sweep || grains > 0.0;
  std::map<std::string, double> nominal;  // requested grain count of each scaled case
  for (const auto& [name, def] : defs) {
    const std::size_t u = name.find('_');
    nominal[name] = u == std::string::npos ? 1.0 : std::max(1.0, std::atof(name.c_str() + u + 1));
  }

  std::vector<ModelResult> results;
  bool any_failed = false;
  for (const auto& [name, def] : defs) {
    std::int64_t n_steps = steps > 0 ? steps : (def.model == GrainShape::kSphere ? 20000 : 3000);
    if (scaled && steps <= 0) {
      // A fixed particle-step budget, so every size takes about the same wall time.
      const double budget = def.model == GrainShape::kSphere ? 2e7 : 2e6;
      n_steps = std::max<std::int64_t>(20, std::llround(budget / nominal[name]));
    }
    ModelResult m;
    m.model = name;
    for (int r = 0; r < repeat; ++r) {
      m.repeats.push_back(runOnce(def, n_steps, warmup, threads, packed, pause));
      any_failed |= m.repeats.back().failed;
    }
    if (!json) printHuman(m);
    results.push_back(std::move(m));
  }
  if (json) {
    nlohmann::json out;
    out["bench"] = "runout_bench";
    out["version"] = RUNOUT_VERSION;
    out["scene"] = config_path.empty() ? "example: R_i/d = 5, alpha = 2, d = 2 mm, mu_p = mu_w = 0.4, e = 0.1"
                                       : config_path;
    out["repeat"] = repeat;
    out["threads"] = threads;
    out["packed"] = packed;
    out["warmup_steps"] = warmup;
    out["contact_model"] = contact_model.empty() ? "each case's own" : contact_model;
    for (const ModelResult& m : results) out["models"][m.model] = modelJson(m);
    std::cout << out.dump() << "\n";
  }
  return any_failed ? 4 : 0;
}
