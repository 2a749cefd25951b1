// `runout run CONFIG -o DIR`: one column locally, without a server, through the same pipeline runoutd's
// workers use (pipeline/). Output and exit codes as in README.md ("Running: runout run").
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "client/commands.h"
#include "pipeline/column_job.h"
#include "proto/column_config.h"

namespace runout::client {

int cmdRun(const GlobalOptions& options, const RunArgs& args) {
  const std::string& config_path = args.config;
  const std::string& out_dir = args.out_dir;
  const bool json = options.json;
  const bool quiet = options.quiet;
  std::ifstream f(config_path, std::ios::binary);
  if (!f) {
    if (json) {
      std::cout << nlohmann::json{{"ok", false},
                                  {"error",
                                   {{"code", "io"}, {"path", ""}, {"message", "cannot read " + config_path}}}}
                       .dump()
                << "\n";
    }
    std::cerr << "runout run: cannot read " << config_path << "\n";
    return static_cast<int>(ExitCode::kUsage);
  }
  std::stringstream ss;
  ss << f.rdbuf();
  auto cfg = runout::proto::decodeColumnConfig(withPreset(ss.str(), args.preset));
  if (!cfg) {
    if (json) {
      std::cout << nlohmann::json{{"ok", false},
                                  {"error",
                                   {{"code", runout::errorCodeName(cfg.error().code)},
                                    {"path", cfg.error().path},
                                    {"message", cfg.error().message}}}}
                       .dump()
                << "\n";
    }
    std::cerr << "runout run: " << config_path << ": " << cfg.error().describe() << "\n";
    return static_cast<int>(ExitCode::kInvalidConfig);
  }
  if (args.threads >= 0) cfg->threads = args.threads;
  const bool tty = ::isatty(2) != 0;
  auto progress = [&](const runout::engine::ColumnProgress& p) {
    if (quiet) return true;
    if (tty) {
      std::fprintf(stderr, "\r  %5.1f %%  t = %.3f s  KE = %.3e J  steps = %lld   ", 100.0 * p.fraction,
                   p.time_s, p.kinetic_energy_J, static_cast<long long>(p.steps));
    } else {
      std::fprintf(stderr, "progress %.3f t_s=%.4f ke_J=%.4e steps=%lld\n", p.fraction, p.time_s,
                   p.kinetic_energy_J, static_cast<long long>(p.steps));
    }
    return true;
  };
  auto summary = runout::pipeline::runColumnJob(*cfg, out_dir, progress, tty ? 0.25 : 5.0);
  if (tty && !quiet) std::fprintf(stderr, "\n");
  if (!summary) {
    std::cerr << "runout run: " << summary.error().describe() << "\n";
    return static_cast<int>(ExitCode::kIo);
  }
  const nlohmann::json& s = *summary;
  if (json) {
    std::cout << s.dump() << "\n";
  } else {
    std::printf("status       %s\n", s["status"].get<std::string>().c_str());
    if (!s["message"].get<std::string>().empty())
      std::printf("message      %s\n", s["message"].get<std::string>().c_str());
    std::printf("grains       %d (%s)\n", s["n_grains"].get<int>(),
                s["grain_model"].get<std::string>().c_str());
    std::printf("column       R_i = %.4g m, H_i = %.4g m, alpha = %.3g, alpha_eff = %.3g\n",
                s["R_i_m"].get<double>(), s["H_i_m"].get<double>(), s["alpha"].get<double>(),
                s["alpha_eff"].get<double>());
    std::printf("run-out      R_inf = %.4g m, R = (R_inf - R_i)/R_i = %.4f\n", s["R_inf_m"].get<double>(),
                s["runout"].get<double>());
    std::printf("halt time    %.4f s (%lld steps of %.3g s)\n", s["halt_time_s"].get<double>(),
                static_cast<long long>(s["steps"].get<std::int64_t>()), s["dt_s"].get<double>());
    std::printf("speed        %.3g particle-steps/s, %.1f s wall\n", s["particle_steps_per_s"].get<double>(),
                s["wall_s"].get<double>());
    std::printf("outputs      %s/summary.json\n", out_dir.c_str());
  }
  const std::string status = s["status"].get<std::string>();
  if (status == "failed") return static_cast<int>(ExitCode::kJobFailed);
  if (status == "cancelled") return static_cast<int>(ExitCode::kCancelled);
  return static_cast<int>(ExitCode::kOk);
}

}  // namespace runout::client
