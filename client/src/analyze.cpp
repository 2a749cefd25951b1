// `runout analyze`: gathers the summaries of finished runs (server or local folders) and runs the paper's
// across-jobs analysis on them (client/analyze.h). Plots are in plot.cpp.
#include "client/analyze.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "client/commands.h"
#include "client/printing.h"
#include "client/transport.h"
#include "shared/analysis/runout.h"

namespace runout::client {

namespace {

namespace fs = std::filesystem;

Error makeError(ErrorCode code, std::string message, std::string path = "") {
  Error e;
  e.code = code;
  e.message = std::move(message);
  e.path = std::move(path);
  return e;
}

Result<double> number(const nlohmann::json& s, const char* key) {
  auto it = s.find(key);
  if (it == s.end())
    return makeError(ErrorCode::kMissingField, std::string("summary lacks ") + key, std::string("/") + key);
  if (!it->is_number())
    return makeError(ErrorCode::kWrongType, std::string(key) + " is not a number", std::string("/") + key);
  return it->get<double>();
}

std::optional<double> optionalNumber(const nlohmann::json& s, std::initializer_list<const char*> path) {
  const nlohmann::json* node = &s;
  for (const char* key : path) {
    if (!node->is_object()) return std::nullopt;
    auto it = node->find(key);
    if (it == node->end()) return std::nullopt;
    node = &*it;
  }
  if (!node->is_number()) return std::nullopt;
  const double v = node->get<double>();
  return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}

/// Two sizes are the same when they agree to 1e-6 relative (they come from R_i_m / d_m).
bool sameSize(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(std::abs(a), std::abs(b)); }

std::string fmt(double v, int precision = 3) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

std::string pm(double v, double s) { return fmt(v) + " +- " + fmt(s, 2); }

nlohmann::json fitJson(const analysis::PowerLawOffsetFit& f) {
  return {{"ok", f.ok}, {"c_inf", f.c_inf}, {"a", f.a}, {"b", f.b}, {"rss", f.rss}};
}

// ---- gathering ----------------------------------------------------------------------------------

/// Local summaries: DIR/summary.json, or DIR/*/summary.json (sorted by folder name).
std::optional<Failure> readLocal(const std::string& dir, double beta, std::vector<RunPoint>& out,
                                 std::vector<std::string>& skipped) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (fs::is_regular_file(fs::path(dir) / "summary.json", ec)) {
    files.push_back(fs::path(dir) / "summary.json");
  } else if (fs::is_directory(dir, ec)) {
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.is_directory() && fs::is_regular_file(entry.path() / "summary.json")) {
        files.push_back(entry.path() / "summary.json");
      }
    }
    std::sort(files.begin(), files.end());
  }
  if (files.empty()) {
    return localFailure(
        ExitCode::kUsage, "usage",
        makeError(ErrorCode::kInvalidArgument, dir + ": no summary.json in it or its subfolders", "/from"));
  }
  for (const fs::path& file : files) {
    Result<std::string> text = readInput(file.string());
    if (!text) return localFailure(ExitCode::kUsage, "io", text.error());
    nlohmann::json s = nlohmann::json::parse(*text, nullptr, false);
    const std::string id = file.parent_path().string();
    if (s.is_discarded() || !s.is_object()) {
      skipped.push_back(id + ": summary.json is not a JSON object");
      continue;
    }
    Result<RunPoint> p = runPointFromSummary(id, s, beta);
    if (!p) {
      skipped.push_back(id + ": " + p.error().message);
      continue;
    }
    if (fs::is_regular_file(file.parent_path() / "results.h5", ec)) {
      p->results_path = (file.parent_path() / "results.h5").string();
      p->has_results = true;
    }
    out.push_back(std::move(*p));
  }
  return std::nullopt;
}

/// One job's summary from the server; a job that is not COMPLETED is skipped with its state.
std::optional<Failure> readJob(Connection& c, const std::string& job_id, double beta,
                               std::vector<RunPoint>& out, std::vector<std::string>& skipped) {
  Result<Received> r = c.call(c.makeRequest(proto::ResultRequest{job_id}));
  if (!r) return transportFailure(r.error());
  if (const auto* e = std::get_if<Error>(&r->reply.body)) {
    if (e->code == ErrorCode::kConflict) {
      skipped.push_back(job_id + ": not completed (" + e->message + ")");
      return std::nullopt;
    }
    return serverFailure(*e);
  }
  const auto& reply = std::get<proto::ResultReply>(r->reply.body);
  Result<RunPoint> p = runPointFromSummary(job_id, reply.summary, beta);
  if (!p) {
    skipped.push_back(job_id + ": " + p.error().message);
    return std::nullopt;
  }
  p->on_server = true;
  for (const auto& f : reply.files) p->has_results = p->has_results || f.name == "results.h5";
  out.push_back(std::move(*p));
  return std::nullopt;
}

/// Every job of a sweep (all states: unfinished ones are reported as skipped).
std::optional<Failure> readSweep(Connection& c, const std::string& sweep_id, double beta,
                                 std::vector<RunPoint>& out, std::vector<std::string>& skipped) {
  std::vector<proto::JobStatus> jobs;
  proto::ListRequest req;
  req.sweep_id = sweep_id;
  req.limit = proto::kMaxListLimit;
  for (;;) {
    Result<Received> r = c.call(c.makeRequest(req));
    if (!r) return transportFailure(r.error());
    if (const auto* e = std::get_if<Error>(&r->reply.body)) return serverFailure(*e);
    const auto& reply = std::get<proto::ListReply>(r->reply.body);
    jobs.insert(jobs.end(), reply.jobs.begin(), reply.jobs.end());
    if (!reply.next_cursor) break;
    req.cursor = reply.next_cursor;
  }
  if (jobs.empty()) {
    return serverFailure(makeError(ErrorCode::kNotFound, "no jobs in sweep " + sweep_id, "/sweep_id"));
  }
  std::sort(jobs.begin(), jobs.end(), [](const auto& a, const auto& b) { return a.job_id < b.job_id; });
  for (const auto& job : jobs) {
    if (job.state != proto::JobState::kCompleted) {
      skipped.push_back(job.job_id + ": " + std::string(proto::jobStateName(job.state)));
      continue;
    }
    if (auto f = readJob(c, job.job_id, beta, out, skipped)) return f;
  }
  return std::nullopt;
}

}  // namespace

/// Everything analyze and plot read, in the order given.
std::optional<Failure> gatherRuns(const GlobalOptions& o, const AnalyzeArgs& args,
                                  std::vector<RunPoint>& runs, std::vector<std::string>& skipped) {
  if (args.ids.empty() && args.from_dirs.empty()) {
    return localFailure(ExitCode::kUsage, "usage",
                        makeError(ErrorCode::kInvalidArgument, "give a sweep id, job ids or --from DIR"));
  }
  for (const std::string& dir : args.from_dirs) {
    if (auto f = readLocal(dir, args.settings.beta, runs, skipped)) return f;
  }
  if (!args.ids.empty()) {
    Connection c(o);
    for (const std::string& id : args.ids) {
      const bool sweep = id.rfind("s-", 0) == 0;
      if (auto f = sweep ? readSweep(c, id, args.settings.beta, runs, skipped)
                         : readJob(c, id, args.settings.beta, runs, skipped)) {
        return f;
      }
    }
  }
  if (runs.empty()) {
    return localFailure(ExitCode::kNotFound, "not_found",
                        makeError(ErrorCode::kNotFound, "no finished run to analyse (" +
                                                            std::to_string(skipped.size()) + " skipped)"));
  }
  return std::nullopt;
}

Result<RunPoint> runPointFromSummary(const std::string& id, const nlohmann::json& s, double beta) {
  if (!s.is_object()) return makeError(ErrorCode::kWrongType, "summary is not an object");
  RunPoint p;
  p.id = id;
  p.status = s.value("status", std::string("?"));
  struct Field {
    const char* key;
    double* out;
  };
  for (const Field& f : {Field{"R_i_over_d", &p.R_i_over_d}, Field{"alpha", &p.alpha}, Field{"mu_p", &p.mu_p},
                         Field{"mu_w", &p.mu_w}, Field{"runout", &p.runout}}) {
    Result<double> v = number(s, f.key);
    if (!v) return v.error();
    *f.out = *v;
  }
  p.halt_time_s = optionalNumber(s, {"halt_time_s"}).value_or(0.0);
  p.H_inf_m = optionalNumber(s, {"H_inf_m"}).value_or(0.0);
  p.n_grains = static_cast<int>(optionalNumber(s, {"n_grains"}).value_or(0.0));
  p.alpha_eff = analysis::effectiveAspectRatio(p.alpha, p.mu_w, p.mu_p, beta);
  p.xi_over_H_t = optionalNumber(s, {"diagnostics", "correlation", "xi_over_H_t"});
  p.h_s_over_H_t = optionalNumber(s, {"diagnostics", "force_network", "h_s_over_H_t"});
  p.energy_closure = optionalNumber(s, {"diagnostics", "energy", "closure_rel"});
  p.summary = s;
  return p;
}

AnalysisReport analyzeRuns(std::vector<RunPoint> runs, const AnalyzeSettings& settings) {
  AnalysisReport rep;
  rep.runs = std::move(runs);
  std::stable_sort(rep.runs.begin(), rep.runs.end(), [](const RunPoint& a, const RunPoint& b) {
    if (a.R_i_over_d != b.R_i_over_d) return a.R_i_over_d < b.R_i_over_d;
    return a.alpha_eff < b.alpha_eff;
  });
  // Group the runs that enter the fits by size.
  for (int i = 0; i < static_cast<int>(rep.runs.size()); ++i) {
    const RunPoint& p = rep.runs[i];
    if (p.status != "at_rest" && !settings.include_unfinished) {
      rep.skipped.push_back(p.id + ": status " + p.status + " (not at rest; --include-unfinished fits it)");
      continue;
    }
    if (!(p.runout > 0.0) || !(p.alpha_eff > 0.0)) {
      rep.skipped.push_back(p.id + ": R = " + fmt(p.runout) + " (log-log fits need R > 0)");
      continue;
    }
    auto it = std::find_if(rep.sizes.begin(), rep.sizes.end(),
                           [&](const SizeResult& s) { return sameSize(s.R_i_over_d, p.R_i_over_d); });
    if (it == rep.sizes.end()) {
      rep.sizes.push_back(SizeResult{p.R_i_over_d, {}, {}, {}});
      it = rep.sizes.end() - 1;
    }
    it->runs.push_back(i);
  }
  for (SizeResult& s : rep.sizes) {
    std::vector<double> a, R;
    for (int i : s.runs) {
      a.push_back(rep.runs[i].alpha_eff);
      R.push_back(rep.runs[i].runout);
    }
    s.fit = analysis::fitBreakPoint(a, R);
    if (s.fit.ok) s.boot = analysis::bootstrapBreakPoint(a, R, settings.n_boot, settings.seed);
  }
  // Size laws over the sizes whose break point was found.
  std::vector<double> L, ac, Rc;
  for (const SizeResult& s : rep.sizes) {
    if (!s.fit.ok) continue;
    L.push_back(s.R_i_over_d);
    ac.push_back(s.fit.alpha_c);
    Rc.push_back(s.fit.R_c);
  }
  if (L.size() >= 4) {
    rep.alpha_c_law = analysis::fitPowerLawOffset(L, ac);
    rep.R_c_law = analysis::fitPowerLawOffset(L, Rc);
  }
  if (std::isfinite(settings.alpha_c_inf)) {
    rep.alpha_c_inf = settings.alpha_c_inf;
    rep.alpha_c_inf_source = "setting";
  } else if (rep.alpha_c_law.ok && rep.alpha_c_law.c_inf > 0.0) {
    rep.alpha_c_inf = rep.alpha_c_law.c_inf;
    rep.alpha_c_inf_source = "size law";
  } else {
    rep.alpha_c_inf = 0.2;
    rep.alpha_c_inf_source = "paper";
  }
  // Finite-size scaling collapse over every fitted run.
  std::vector<double> cl, ca, cr;
  for (const SizeResult& s : rep.sizes) {
    for (int i : s.runs) {
      cl.push_back(rep.runs[i].R_i_over_d);
      ca.push_back(rep.runs[i].alpha_eff);
      cr.push_back(rep.runs[i].runout);
    }
  }
  if (rep.sizes.size() >= 2) {
    rep.collapse = analysis::fitScalingCollapse(cl, ca, cr, rep.alpha_c_inf, settings.n_boot, settings.seed);
  } else {
    rep.collapse.message = "the collapse needs runs of at least 2 column sizes";
  }
  // xi / H_t against alpha_eff - alpha_c_inf.
  std::vector<double> xx, xy;
  for (const SizeResult& s : rep.sizes) {
    for (int i : s.runs) {
      const RunPoint& p = rep.runs[i];
      if (p.xi_over_H_t && p.alpha_eff > rep.alpha_c_inf) {
        xx.push_back(p.alpha_eff - rep.alpha_c_inf);
        xy.push_back(*p.xi_over_H_t);
      }
    }
  }
  rep.xi_points = static_cast<int>(xx.size());
  if (xx.size() >= 3) rep.xi_law = analysis::fitPowerLaw(xx, xy);
  return rep;
}

nlohmann::json reportJson(const AnalysisReport& rep) {
  using nlohmann::json;
  json runs = json::array();
  for (const RunPoint& p : rep.runs) {
    json r = {{"id", p.id},           {"status", p.status},       {"R_i_over_d", p.R_i_over_d},
              {"alpha", p.alpha},     {"alpha_eff", p.alpha_eff}, {"mu_p", p.mu_p},
              {"mu_w", p.mu_w},       {"runout", p.runout},       {"halt_time_s", p.halt_time_s},
              {"H_inf_m", p.H_inf_m}, {"n_grains", p.n_grains}};
    r["xi_over_H_t"] = p.xi_over_H_t ? json(*p.xi_over_H_t) : json(nullptr);
    r["h_s_over_H_t"] = p.h_s_over_H_t ? json(*p.h_s_over_H_t) : json(nullptr);
    r["energy_closure_rel"] = p.energy_closure ? json(*p.energy_closure) : json(nullptr);
    runs.push_back(r);
  }
  json sizes = json::array();
  for (const SizeResult& s : rep.sizes) {
    sizes.push_back({{"R_i_over_d", s.R_i_over_d},
                     {"n_runs", s.runs.size()},
                     {"ok", s.fit.ok},
                     {"message", s.fit.message},
                     {"alpha_c", s.fit.alpha_c},
                     {"R_c", s.fit.R_c},
                     {"slope_below", s.fit.slope_below},
                     {"slope_above", s.fit.slope_above},
                     {"rss", s.fit.rss},
                     {"bootstrap",
                      {{"ok", s.boot.ok},
                       {"n_ok", s.boot.n_ok},
                       {"alpha_c_mean", s.boot.alpha_c_mean},
                       {"alpha_c_std", s.boot.alpha_c_std},
                       {"R_c_mean", s.boot.R_c_mean},
                       {"R_c_std", s.boot.R_c_std}}}});
  }
  const auto& c = rep.collapse;
  return json{
      {"ok", true},
      {"runs", runs},
      {"skipped", rep.skipped},
      {"sizes", sizes},
      {"size_laws",
       {{"alpha_c", fitJson(rep.alpha_c_law)}, {"R_c", fitJson(rep.R_c_law)}, {"n_sizes", rep.sizes.size()}}},
      {"alpha_c_inf", rep.alpha_c_inf},
      {"alpha_c_inf_source", rep.alpha_c_inf_source},
      {"collapse",
       {{"ok", c.ok},
        {"message", c.message},
        {"nu", c.nu},
        {"nu_std", c.nu_std},
        {"beta1", c.beta1},
        {"beta1_std", c.beta1_std},
        {"cost", c.cost},
        {"n", c.n},
        {"n_sizes", c.n_sizes},
        {"n_boot_ok", c.n_boot_ok}}},
      {"xi_law",
       {{"ok", rep.xi_law.ok},
        {"n", rep.xi_points},
        {"A", rep.xi_law.A},
        {"zeta", -rep.xi_law.p},
        {"zeta_std", rep.xi_law.p_std}}}};
}

std::string formatReport(const AnalysisReport& rep) {
  std::ostringstream out;
  char line[512];
  out << "runs (" << rep.runs.size() << ")\n";
  std::snprintf(line, sizeof line, "  %-22s %6s %6s %5s %5s %9s %7s %7s %9s %9s\n", "id", "R_i/d", "alpha",
                "mu_p", "mu_w", "alpha_eff", "R", "halt_s", "xi/H_t", "status");
  out << line;
  for (const RunPoint& p : rep.runs) {
    std::string id = p.id.size() > 22 ? "..." + p.id.substr(p.id.size() - 19) : p.id;
    std::snprintf(line, sizeof line, "  %-22s %6s %6s %5s %5s %9s %7s %7s %9s %9s\n", id.c_str(),
                  fmt(p.R_i_over_d).c_str(), fmt(p.alpha).c_str(), fmt(p.mu_p, 2).c_str(),
                  fmt(p.mu_w, 2).c_str(), fmt(p.alpha_eff).c_str(), fmt(p.runout).c_str(),
                  fmt(p.halt_time_s).c_str(), p.xi_over_H_t ? fmt(*p.xi_over_H_t).c_str() : "-",
                  p.status.c_str());
    out << line;
  }
  for (const std::string& s : rep.skipped) out << "  skipped " << s << "\n";
  out << "\ntransition point per size (break-point fit of log R against log alpha_eff; +- bootstrap std)\n";
  std::snprintf(line, sizeof line, "  %6s %5s %18s %18s %8s %8s\n", "R_i/d", "runs", "alpha_c", "R_c",
                "slope<", "slope>");
  out << line;
  for (const SizeResult& s : rep.sizes) {
    if (!s.fit.ok) {
      std::snprintf(line, sizeof line, "  %6s %5zu  no fit: %s\n", fmt(s.R_i_over_d).c_str(), s.runs.size(),
                    s.fit.message.c_str());
    } else {
      std::snprintf(line, sizeof line, "  %6s %5zu %18s %18s %8s %8s\n", fmt(s.R_i_over_d).c_str(),
                    s.runs.size(), pm(s.fit.alpha_c, s.boot.alpha_c_std).c_str(),
                    pm(s.fit.R_c, s.boot.R_c_std).c_str(), fmt(s.fit.slope_below).c_str(),
                    fmt(s.fit.slope_above).c_str());
    }
    out << line;
  }
  out << "\nsize laws y = c_inf + a (R_i/d)^b\n";
  if (rep.sizes.size() < 4) {
    out << "  need fitted break points at >= 4 sizes (have " << rep.sizes.size() << ")\n";
  } else {
    for (auto [name, f] : {std::pair{"alpha_c", &rep.alpha_c_law}, std::pair{"R_c", &rep.R_c_law}}) {
      if (f->ok) {
        out << "  " << name << ": c_inf = " << fmt(f->c_inf) << ", a = " << fmt(f->a) << ", b = " << fmt(f->b)
            << "\n";
      } else {
        out << "  " << name << ": no fit\n";
      }
    }
  }
  out << "\nfinite-size scaling R = L^(-beta1/nu) F[(alpha_eff - alpha_c_inf) L^(1/nu)], alpha_c_inf = "
      << fmt(rep.alpha_c_inf) << " (" << rep.alpha_c_inf_source << ")\n";
  if (rep.collapse.ok) {
    out << "  nu = " << pm(rep.collapse.nu, rep.collapse.nu_std)
        << ", beta1 = " << pm(rep.collapse.beta1, rep.collapse.beta1_std) << " (" << rep.collapse.n
        << " runs, " << rep.collapse.n_sizes << " sizes, cost " << fmt(rep.collapse.cost) << ")\n";
  } else {
    out << "  no fit: " << rep.collapse.message << "\n";
  }
  out << "\ncorrelation length xi / H_t = A (alpha_eff - alpha_c_inf)^(-zeta)\n";
  if (rep.xi_law.ok) {
    out << "  zeta = " << pm(-rep.xi_law.p, rep.xi_law.p_std) << ", A = " << fmt(rep.xi_law.A) << " ("
        << rep.xi_points << " runs)\n";
  } else {
    out << "  " << rep.xi_points << " runs with xi (jobs ask with correlation_t_s); the fit needs >= 3\n";
  }
  return out.str();
}

int cmdAnalyze(const GlobalOptions& o, const AnalyzeArgs& args) {
  std::vector<RunPoint> runs;
  std::vector<std::string> skipped;
  if (auto f = gatherRuns(o, args, runs, skipped)) return report(o, *f);
  AnalysisReport rep = analyzeRuns(std::move(runs), args.settings);
  rep.skipped.insert(rep.skipped.begin(), skipped.begin(), skipped.end());
  if (o.json) {
    printJsonLine(reportJson(rep));
  } else if (!o.quiet) {
    std::cout << formatReport(rep);
  }
  return toInt(ExitCode::kOk);
}

}  // namespace runout::client
