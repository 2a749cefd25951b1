// `runout plot`: the paper's figures from finished runs, drawn by gnuplot (Debian gnuplot-nox). For each
// figure the data (NAME.dat) and the script (NAME.gp) stay beside the image, so a figure can be restyled
// and redrawn with `gnuplot NAME.gp` without running anything again.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "client/analyze.h"
#include "client/commands.h"
#include "client/printing.h"
#include "shared/h5io/results.h"

namespace runout::client {

std::optional<Failure> gatherRuns(const GlobalOptions& o, const AnalyzeArgs& args,
                                  std::vector<RunPoint>& runs, std::vector<std::string>& skipped);

namespace {

namespace fs = std::filesystem;

Error ioError(std::string message) {
  Error e;
  e.code = ErrorCode::kIo;
  e.message = std::move(message);
  return e;
}

/// A file name from a run id ("j-00000012", or a folder path).
std::string safeName(const std::string& id) {
  std::string s = fs::path(id).filename().string();
  if (s.empty()) s = id;
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  }
  return s;
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

/// One figure: its data blocks (gnuplot "index" blocks separated by two blank lines) and its script.
class Figure {
 public:
  Figure(std::string name, std::string format) : name_(std::move(name)), format_(std::move(format)) {}
  /// Starts a new data block titled `title` (a comment line).
  std::ostringstream& block(const std::string& title) {
    if (blocks_ > 0) data_ << "\n\n";
    data_ << "# " << title << "\n";
    ++blocks_;
    return data_;
  }
  int blocks() const { return blocks_; }
  std::string dataFile() const { return name_ + ".dat"; }
  std::string image() const { return name_ + "." + format_; }

  /// Writes NAME.dat and NAME.gp (with `body`: everything after the terminal and output lines).
  std::optional<Error> write(const fs::path& dir, const std::string& body) const {
    std::ofstream d(dir / dataFile());
    d << data_.str();
    std::ofstream g(dir / (name_ + ".gp"));
    g << "# " << image() << ", written by runout plot. Redraw: gnuplot " << name_ << ".gp\n";
    if (format_ == "png") {
      g << "set terminal pngcairo size 900,650 enhanced font 'Sans,11'\n";
    } else {
      g << "set terminal svg size 900,650 enhanced font 'Sans,12' background rgb 'white'\n";
    }
    g << "set encoding utf8\nset output '" << image() << "'\n"
      << "set key left top\nset grid\n"
      << body;
    if (!d || !g) return ioError("cannot write " + (dir / name_).string() + ".dat/.gp");
    return std::nullopt;
  }

 private:
  std::string name_;
  std::string format_;
  std::ostringstream data_;
  int blocks_ = 0;
};

/// Runs gnuplot on NAME.gp inside dir; false when gnuplot is missing or fails.
bool runGnuplot(const fs::path& dir, const std::string& script, std::string& message) {
  const pid_t pid = fork();
  if (pid < 0) {
    message = "fork failed";
    return false;
  }
  if (pid == 0) {
    if (chdir(dir.c_str()) != 0) _exit(126);
    // gnuplot's warnings (a one-point range, ...) go to DIR/gnuplot.log, not over the command's output.
    const int log = open("gnuplot.log", O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (log >= 0) dup2(log, STDERR_FILENO);
    execlp("gnuplot", "gnuplot", script.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return true;
  message = WIFEXITED(status) && WEXITSTATUS(status) == 127
                ? "gnuplot not found (Debian: gnuplot-nox)"
                : "gnuplot failed on " + script + " (see gnuplot.log)";
  return false;
}

/// Three significant digits, for titles.
std::string sig(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string sizeLabel(double L) { return "R_i/d = " + num(L); }

}  // namespace

int cmdPlot(const GlobalOptions& o, const AnalyzeArgs& args) {
  if (args.format != "svg" && args.format != "png") {
    Error e;
    e.code = ErrorCode::kInvalidArgument;
    e.message = "--format must be svg or png, not " + args.format;
    e.path = "/format";
    return report(o, localFailure(ExitCode::kUsage, "usage", e));
  }
  std::vector<RunPoint> runs;
  std::vector<std::string> skipped;
  if (auto f = gatherRuns(o, args, runs, skipped)) return report(o, *f);
  const AnalysisReport rep = analyzeRuns(std::move(runs), args.settings);
  const fs::path dir(args.out_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return report(o, localFailure(ExitCode::kIo, "io", ioError("cannot create " + dir.string())));

  std::vector<Figure> figs;  // written, to draw
  auto add = [&](Figure&& fig, const std::string& body) -> std::optional<Error> {
    if (auto e = fig.write(dir, body)) return e;
    figs.push_back(std::move(fig));
    return std::nullopt;
  };

  // Figure 2b/2c: R against alpha_eff per size, log-log, with each size's break-point fit. With replicates,
  // each point is the mean of its runs with a standard-error bar (gnuplot yerrorbars); a point of one run
  // has no bar (none is invented) and is drawn as a plain point of the same style.
  {
    Figure fig("runout_vs_alpha_eff", args.format);
    std::ostringstream plot;
    int k = 0;
    for (const SizeResult& s : rep.sizes) {
      const std::string style = " pt " + std::to_string(5 + 2 * (k % 4)) + " lc " + std::to_string(k + 1);
      int replicated = 0, single = 0;
      for (int pi : s.points) (rep.points[pi].mean.R.n >= 2 ? replicated : single) += 1;
      bool titled = false;
      auto title = [&]() {
        const std::string t = titled ? "notitle" : "title '" + sizeLabel(s.R_i_over_d) + "'";
        titled = true;
        return t;
      };
      if (replicated > 0) {
        auto& b = fig.block(sizeLabel(s.R_i_over_d) + ", means of replicates: alpha_eff R_mean R_se n R_sd");
        for (int pi : s.points) {
          const analysis::PointMean& m = rep.points[pi].mean;
          if (m.R.n < 2) continue;
          b << num(m.alpha_eff.mean) << " " << num(m.R.mean) << " " << num(m.R.se) << " " << m.R.n << " "
            << num(m.R.sd) << "\n";
        }
        plot << (plot.tellp() == 0 ? "plot " : ", ") << "'" << fig.dataFile() << "' index "
             << fig.blocks() - 1 << " using 1:2:3 with yerrorbars" << style << " " << title();
      }
      if (single > 0) {
        auto& b = fig.block(sizeLabel(s.R_i_over_d) + ", single runs (no error bar): alpha_eff R");
        for (int pi : s.points) {
          const analysis::PointMean& m = rep.points[pi].mean;
          if (m.R.n >= 2) continue;
          b << num(m.alpha_eff.mean) << " " << num(m.R.mean) << "\n";
        }
        plot << (plot.tellp() == 0 ? "plot " : ", ") << "'" << fig.dataFile() << "' index "
             << fig.blocks() - 1 << " using 1:2 with points" << style << " " << title();
      }
      if (s.fit.ok) {
        auto& f = fig.block(sizeLabel(s.R_i_over_d) + " break-point fit: alpha_eff R");
        double lo = 1e300, hi = 0;
        for (int pi : s.points) {
          lo = std::min(lo, rep.points[pi].mean.alpha_eff.mean);
          hi = std::max(hi, rep.points[pi].mean.alpha_eff.mean);
        }
        auto model = [&](double a) {
          const double sl = a <= s.fit.alpha_c ? s.fit.slope_below : s.fit.slope_above;
          return s.fit.R_c * std::pow(a / s.fit.alpha_c, sl);
        };
        f << num(lo) << " " << num(model(lo)) << "\n"
          << num(s.fit.alpha_c) << " " << num(s.fit.R_c) << "\n"
          << num(hi) << " " << num(model(hi)) << "\n";
        plot << ", '" << fig.dataFile() << "' index " << fig.blocks() - 1 << " using 1:2 with lines lc "
             << (k + 1) << " title sprintf('fit: α_c = %.2f, R_c = %.2f', " << s.fit.alpha_c << ", "
             << s.fit.R_c << ")";
      }
      ++k;
    }
    if (k > 0) {
      const std::string body =
          "set logscale xy\nset xlabel 'α_{eff} = α (μ_w + 2 μ_p)^{-1/2}'\n"
          "set ylabel 'R = (R_∞ - R_i) / R_i'\nset title 'Run-out against effective aspect ratio" +
          std::string(rep.replicate_boot.replicated_points > 0 ? " (mean ± standard error of the replicates)"
                                                               : "") +
          "'\n" + plot.str() + "\n";
      if (auto e = add(std::move(fig), body)) return report(o, localFailure(ExitCode::kIo, "io", *e));
    }
  }

  // R against alpha per size and friction: the point means, with standard-error bars where a point has
  // replicates (the se column is NaN for one run, which gnuplot's yerrorbars skips).
  {
    Figure fig("runout_vs_alpha", args.format);
    std::map<std::pair<double, double>, std::vector<int>> groups;
    for (const SizeResult& s : rep.sizes) {
      for (int pi : s.points)
        groups[{s.R_i_over_d, rep.runs[rep.points[pi].runs.front()].mu_p}].push_back(pi);
    }
    std::ostringstream plot;
    int k = 0;
    for (auto& [key, pts] : groups) {
      auto& b = fig.block(sizeLabel(key.first) + ", mu_p = " + num(key.second) + ": alpha R_mean R_se n");
      std::sort(pts.begin(), pts.end(), [&](int x, int y) {
        return rep.runs[rep.points[x].runs.front()].alpha < rep.runs[rep.points[y].runs.front()].alpha;
      });
      for (int pi : pts) {
        const analysis::PointMean& m = rep.points[pi].mean;
        b << num(rep.runs[rep.points[pi].runs.front()].alpha) << " " << num(m.R.mean) << " "
          << (m.R.n >= 2 ? num(m.R.se) : std::string("NaN")) << " " << m.R.n << "\n";
      }
      plot << (k == 0 ? "plot " : ", ") << "'" << fig.dataFile() << "' index " << k
           << " using 1:2 with linespoints pt " << (5 + 2 * (k % 4)) << " lc " << (k + 1) << " title '"
           << sizeLabel(key.first) << ", μ_p = " << num(key.second) << "'";
      if (rep.replicate_boot.replicated_points > 0) {
        plot << ", '" << fig.dataFile() << "' index " << k << " using 1:2:3 with yerrorbars pt "
             << (5 + 2 * (k % 4)) << " lc " << (k + 1) << " notitle";
      }
      ++k;
    }
    if (k > 0) {
      const std::string body =
          "set logscale xy\nset xlabel 'α = H_i / R_i'\nset ylabel 'R'\n"
          "set title 'Run-out against aspect ratio'\n" +
          plot.str() + "\n";
      if (auto e = add(std::move(fig), body)) return report(o, localFailure(ExitCode::kIo, "io", *e));
    }
  }

  // Figures 2d/2e: alpha_c and R_c against R_i/d, with our size law (if fitted) and the paper's.
  for (int which = 0; which < 2; ++which) {
    const bool alpha = which == 0;
    Figure fig(alpha ? "alpha_c_vs_size" : "R_c_vs_size", args.format);
    // The error bar: the bootstrap over replicates when the study has replicates, else the point
    // resampling's (column 4 keeps the other for a restyle).
    const bool rep_err = rep.replicate_boot.ok;
    auto& b = fig.block(alpha ? "R_i/d alpha_c error(plotted) alpha_c_std_points alpha_c_std_replicates"
                              : "R_i/d R_c error(plotted) R_c_std_points R_c_std_replicates");
    int n = 0;
    for (const SizeResult& s : rep.sizes) {
      if (!s.fit.ok) continue;
      const double pts = alpha ? s.boot.alpha_c_std : s.boot.R_c_std;
      const double reps = alpha ? s.replicate.alpha_c.sd : s.replicate.R_c.sd;
      b << num(s.R_i_over_d) << " " << num(alpha ? s.fit.alpha_c : s.fit.R_c) << " "
        << num(rep_err && std::isfinite(reps) ? reps : pts) << " " << num(pts) << " " << num(reps) << "\n";
      ++n;
    }
    if (n == 0) continue;
    const char* sym = alpha ? "α_c" : "R_c";
    std::ostringstream body;
    body << "set logscale x\nset xrange [1.5:40]\nset xlabel 'R_i / d'\nset ylabel '" << sym << "'\n"
         << "set title 'Transition point against column size'\n"
         << "plot '" << fig.dataFile()
         << "' index 0 using 1:2:3 with yerrorbars pt 7 title 'this sweep (± bootstrap over "
         << (rep_err ? "replicates" : "points") << ")'"
         << (alpha ? ", 0.2 + 16 * x**(-0.75)" : ", 0.732 + 5.4 * x**(-0.3)")
         << " dt 2 title 'paper: " << (alpha ? "0.2 + 16 (R_i/d)^{-0.75}" : "0.732 + 5.4 (R_i/d)^{-0.3}")
         << "'";
    const analysis::PowerLawOffsetFit& law = alpha ? rep.alpha_c_law : rep.R_c_law;
    if (law.ok) {
      body << ", " << law.c_inf << " + " << law.a << " * x**(" << law.b << ") title 'fit: " << num(law.c_inf)
           << " + " << num(law.a) << " (R_i/d)^{" << num(law.b) << "}'";
    }
    body << "\n";
    if (auto e = add(std::move(fig), body.str())) return report(o, localFailure(ExitCode::kIo, "io", *e));
  }

  // Figure 2f: the finite-size scaling collapse.
  if (rep.collapse.ok) {
    Figure fig("scaling_collapse", args.format);
    std::ostringstream plot;
    int k = 0;
    for (const SizeResult& s : rep.sizes) {
      std::vector<double> L, a, R, X, Y;
      for (int pi : s.points) {  // the point means, as the collapse was fitted
        L.push_back(rep.points[pi].mean.L);
        a.push_back(rep.points[pi].mean.alpha_eff.mean);
        R.push_back(rep.points[pi].mean.R.mean);
      }
      analysis::collapseCoordinates(L, a, R, rep.alpha_c_inf, rep.collapse.nu, rep.collapse.beta1, &X, &Y);
      auto& b = fig.block(sizeLabel(s.R_i_over_d) + ": X Y");
      for (std::size_t i = 0; i < X.size(); ++i) b << num(X[i]) << " " << num(Y[i]) << "\n";
      plot << (k == 0 ? "plot " : ", ") << "'" << fig.dataFile() << "' index " << k
           << " using 1:2 with points pt " << (5 + 2 * (k % 4)) << " title '" << sizeLabel(s.R_i_over_d)
           << "'";
      ++k;
    }
    std::ostringstream body;
    body << "set logscale xy\nset xlabel '(α_{eff} - " << num(rep.alpha_c_inf)
         << ") (R_i/d)^{1/ν}'\nset ylabel 'R (R_i/d)^{β_1/ν}'\n"
         << "set title sprintf('Finite-size scaling: ν = %.2f, β_1 = %.2f', " << rep.collapse.nu << ", "
         << rep.collapse.beta1 << ")\n"
         << plot.str() << "\n";
    if (auto e = add(std::move(fig), body.str())) return report(o, localFailure(ExitCode::kIo, "io", *e));
  }

  // Paper figure 3e: xi / H_t against alpha_eff - alpha_c_inf.
  if (rep.xi_points > 0) {
    Figure fig("xi_over_H_t", args.format);
    auto& b = fig.block("alpha_eff-alpha_c_inf xi/H_t(mean) R_i/d xi_se(NaN: one run) n");
    for (const SizeResult& s : rep.sizes) {
      for (int pi : s.points) {
        const analysis::PointMean& m = rep.points[pi].mean;
        if (m.xi.n >= 1 && m.alpha_eff.mean > rep.alpha_c_inf) {
          b << num(m.alpha_eff.mean - rep.alpha_c_inf) << " " << num(m.xi.mean) << " " << num(m.L) << " "
            << (m.xi.n >= 2 ? num(m.xi.se) : std::string("NaN")) << " " << m.xi.n << "\n";
        }
      }
    }
    std::ostringstream body;
    body << "set logscale xy\nset xlabel 'α_{eff} - α_{c∞}'\n"
         << "set ylabel 'ξ / H_t'\nset title 'Displacement correlation length'\n"
         << "plot '" << fig.dataFile() << "' index 0 using 1:2 with points pt 7 title 'points'";
    if (rep.replicate_boot.replicated_points > 0) {
      body << ", '" << fig.dataFile() << "' index 0 using 1:2:4 with yerrorbars pt 7 lc 1 notitle";
    }
    if (rep.xi_law.ok) {
      body << ", " << rep.xi_law.A << " * x**(" << rep.xi_law.p << ") title sprintf('fit: ζ = %.2f', "
           << -rep.xi_law.p << ")";
    }
    body << "\n";
    if (auto e = add(std::move(fig), body.str())) return report(o, localFailure(ExitCode::kIo, "io", *e));
  }

  // Per run (paper figure 1c): P_dm(r) with R_inf, when the summary carries the histogram; for a few runs
  // only, unless asked.
  const bool per_run = args.per_run || rep.runs.size() <= 8;
  for (const RunPoint& p : rep.runs) {
    if (!per_run) break;
    const auto& s = p.summary;
    if (!s.contains("runout_histogram") || !s["runout_histogram"].is_object()) continue;
    const auto& h = s["runout_histogram"];
    if (!h.contains("r_m") || !h.contains("P_dm") || !h["r_m"].is_array() || !h["P_dm"].is_array()) continue;
    Figure fig("pdm_" + safeName(p.id), args.format);
    auto& b = fig.block("r_m P_dm");
    const std::size_t n = std::min(h["r_m"].size(), h["P_dm"].size());
    for (std::size_t i = 0; i < n; ++i) {
      if (h["r_m"][i].is_number() && h["P_dm"][i].is_number()) {
        b << num(h["r_m"][i].get<double>() * 1e3) << " " << num(h["P_dm"][i].get<double>()) << "\n";
      }
    }
    const double r_inf_mm = s.value("R_inf_m", 0.0) * 1e3;
    std::ostringstream body;
    body << "set xlabel 'r [mm]'\nset ylabel 'P_{dm}(r) [1/m]'\nset title 'Run-out histogram, "
         << safeName(p.id) << ": R = " << sig(p.runout) << "'\nset arrow from " << r_inf_mm << ", graph 0 to "
         << r_inf_mm << ", graph 1 nohead dt 2 lc rgb 'red'\n"
         << "plot '" << fig.dataFile()
         << "' index 0 using 1:2 with histeps lw 2 title 'P_{dm}', NaN dt 2 lc rgb "
            "'red' title sprintf('R_∞ = %.1f mm', "
         << r_inf_mm << ")\n";
    if (auto e = add(std::move(fig), body.str())) return report(o, localFailure(ExitCode::kIo, "io", *e));
  }

  // Per run, from results.h5 (fetched from the server into DIR/data/JOB/ when needed): the energy budget
  // against time and G(z) with its exponential fit.
  std::optional<Connection> connection;
  for (const RunPoint& p : rep.runs) {
    if (!per_run || !p.has_results) continue;
    std::string path = p.results_path;
    if (path.empty() && p.on_server) {
      if (!connection) connection.emplace(o);
      FetchArgs fa;
      fa.job_id = p.id;
      fa.out_dir = (dir / "data" / safeName(p.id)).string();
      fs::create_directories(fa.out_dir, ec);
      std::uint64_t bytes = 0;
      if (auto f = fetchFile(*connection, o, fa, "results.h5", bytes)) return report(o, *f);
      path = (fs::path(fa.out_dir) / "results.h5").string();
    }
    h5io::ReadOptions ro;
    ro.grains = ro.snapshots = ro.contacts = false;
    Result<h5io::ResultsFile> file = h5io::readResults(path, ro);
    if (!file) {
      std::cerr << "runout plot: " << path << ": " << file.error().message << " (per-run figures skipped)\n";
      continue;
    }
    if (file->series && file->series->size() >= 2) {
      const h5io::Series& t = *file->series;
      Figure fig("energy_" + safeName(p.id), args.format);
      auto& b =
          fig.block("t_s released_potential ke_trans ke_rot elastic damping friction rolling residual [J]");
      const double pe0 = t.potential_J[0];
      const double e0 = t.ke_trans_J[0] + t.ke_rot_J[0] + t.potential_J[0] + t.elastic_J[0] +
                        t.dissipated_damping_J[0] + t.dissipated_friction_J[0] + t.dissipated_rolling_J[0];
      for (std::size_t k = 0; k < t.size(); ++k) {
        const double total = t.ke_trans_J[k] + t.ke_rot_J[k] + t.potential_J[k] + t.elastic_J[k] +
                             t.dissipated_damping_J[k] + t.dissipated_friction_J[k] +
                             t.dissipated_rolling_J[k];
        b << num(t.t_s[k]) << " " << num(pe0 - t.potential_J[k]) << " " << num(t.ke_trans_J[k]) << " "
          << num(t.ke_rot_J[k]) << " " << num(t.elastic_J[k]) << " " << num(t.dissipated_damping_J[k]) << " "
          << num(t.dissipated_friction_J[k]) << " " << num(t.dissipated_rolling_J[k]) << " "
          << num(total - e0) << "\n";
      }
      std::ostringstream body;
      body << "set xlabel 't after release [s]'\nset ylabel 'energy [mJ]'\n"
           << "set title 'Energy budget, " << safeName(p.id);
      if (t.budget)
        body << ": closes to " << sig(100 * t.budget->closure_rel) << " % of the dissipated energy";
      body << "'\nset key left center\n"
           << "titles = 'released\\_potential kinetic\\_translational kinetic\\_rotational elastic "
              "dissipated\\_damping dissipated\\_friction dissipated\\_rolling budget\\_residual'\n"
           << "plot for [c=2:9] '" << fig.dataFile()
           << "' index 0 using 1:(column(c)*1e3) with lines lw 2 title word(titles, c - 1)\n";
      if (auto e = add(std::move(fig), body.str())) return report(o, localFailure(ExitCode::kIo, "io", *e));
    }
    if (file->correlation && !file->correlation->z_m.empty()) {
      const h5io::Correlation& c = *file->correlation;
      Figure fig("correlation_" + safeName(p.id), args.format);
      auto& b = fig.block("z_m G pairs");
      for (std::size_t k = 0; k < c.z_m.size(); ++k) {
        if (c.pairs[k] > 0) b << num(c.z_m[k] * 1e3) << " " << num(c.g[k]) << " " << c.pairs[k] << "\n";
      }
      std::ostringstream body;
      body << "set xlabel 'z [mm]'\nset ylabel 'G(z)'\nset xrange [0:*]\nset title 'Displacement correlation "
              "at t = "
           << sig(c.t_s) << " s, " << safeName(p.id) << "'\nplot '" << fig.dataFile()
           << "' index 0 using 1:2 with points pt 7 title 'G(z)'";
      if (c.fit_ok) {
        body << ", " << c.A << " * exp(-x / " << c.xi_m * 1e3
             << ") lw 2 title sprintf('A exp(-z/ξ), ξ = %.2f mm, "
             << "ξ/H_t = %.3f', " << c.xi_m * 1e3 << ", " << c.xi_over_H_t << ")";
      }
      body << "\n";
      if (auto e = add(std::move(fig), body.str())) return report(o, localFailure(ExitCode::kIo, "io", *e));
    }
  }

  // Draw.
  int drawn = 0;
  std::string message;
  for (const Figure& fig : figs) {
    const std::string script = fig.image().substr(0, fig.image().rfind('.')) + ".gp";
    if (!runGnuplot(dir, script, message)) break;
    ++drawn;
    if (o.json) {
      printJsonLine({{"ok", true}, {"figure", fig.image()}, {"path", (dir / fig.image()).string()}});
    } else {
      std::cout << (dir / fig.image()).string() << "\n";
    }
  }
  if (drawn < static_cast<int>(figs.size())) {
    return report(
        o, localFailure(ExitCode::kIo, "io", ioError(message + "; data and scripts are in " + dir.string())));
  }
  if (figs.empty()) {
    Error e;
    e.code = ErrorCode::kNotFound;
    e.message = "nothing to plot: no run entered a fit";
    return report(o, localFailure(ExitCode::kNotFound, "not_found", e));
  }
  return toInt(ExitCode::kOk);
}

}  // namespace runout::client
