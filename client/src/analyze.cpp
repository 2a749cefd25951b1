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
#include <utility>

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

std::string fmt(double v, int precision = 3) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

std::string pm(double v, double s) { return fmt(v) + " +- " + fmt(s, 2); }

/// A number, or null when it is not finite (NaN marks "no error bar").
nlohmann::json numOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json spreadJson(const analysis::Spread& s) {
  return {{"std", numOrNull(s.sd)}, {"mean", numOrNull(s.mean)}, {"n_ok", s.n_ok}};
}

nlohmann::json statsJson(const analysis::ReplicateStats& s) {
  return {{"n", s.n},
          {"mean", numOrNull(s.mean)},
          {"se", numOrNull(s.se)},
          {"sd", numOrNull(s.sd)},
          {"min", numOrNull(s.min)},
          {"max", numOrNull(s.max)}};
}

nlohmann::json fitJson(const analysis::PowerLawOffsetFit& f, const analysis::Spread& c_inf,
                       const analysis::Spread& a, const analysis::Spread& b) {
  return {
      {"ok", f.ok},
      {"c_inf", f.c_inf},
      {"a", f.a},
      {"b", f.b},
      {"rss", f.rss},
      {"weighted", false},
      {"replicate_bootstrap", {{"c_inf", spreadJson(c_inf)}, {"a", spreadJson(a)}, {"b", spreadJson(b)}}}};
}

/// "v +- e" with the replicate-bootstrap error, or "v" alone when there is none.
std::string pmRep(double v, const analysis::Spread& s) { return std::isfinite(s.sd) ? pm(v, s.sd) : fmt(v); }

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
    if (fs::is_regular_file(file.parent_path() / "config.json", ec)) {
      Result<std::string> ctext = readInput((file.parent_path() / "config.json").string());
      nlohmann::json config = ctext ? nlohmann::json::parse(*ctext, nullptr, false) : nlohmann::json();
      if (config.is_object()) {
        p->point_key = replicateKeyFromConfig(config);
        p->point_key_source = "config";
      }
    }
    if (fs::is_regular_file(file.parent_path() / "results.h5", ec)) {
      p->results_path = (file.parent_path() / "results.h5").string();
      p->has_results = true;
    }
    out.push_back(std::move(*p));
  }
  return std::nullopt;
}

/// A small file of a job, read into memory chunk by chunk (config.json: a few kB); nullopt when the server
/// refuses or the file exceeds max_bytes (the caller falls back to the summary).
std::optional<std::string> fetchText(Connection& c, const std::string& job_id, const std::string& name,
                                     std::uint64_t max_bytes) {
  std::string text;
  for (;;) {
    Result<Received> r = c.call(c.makeRequest(proto::FetchRequest{job_id, name, text.size(), max_bytes}));
    if (!r) return std::nullopt;
    const auto* chunk = std::get_if<proto::FetchReply>(&r->reply.body);
    if (!chunk || chunk->offset != text.size() || chunk->total_bytes > max_bytes) return std::nullopt;
    text += chunk->chunk;
    if (chunk->eof || text.size() >= chunk->total_bytes) return text;
    if (chunk->chunk.empty()) return std::nullopt;
  }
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
  bool has_config = false;
  for (const auto& f : reply.files) {
    p->has_results = p->has_results || f.name == "results.h5";
    has_config = has_config || f.name == "config.json";
  }
  // The replicate key from the job's own config (one more request per job; 1 MiB bounds what we hold).
  if (has_config) {
    if (std::optional<std::string> text = fetchText(c, job_id, "config.json", 1 << 20)) {
      nlohmann::json config = nlohmann::json::parse(*text, nullptr, false);
      if (config.is_object()) {
        p->point_key = replicateKeyFromConfig(config);
        p->point_key_source = "config";
      }
    }
  }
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

std::string replicateKeyFromConfig(const nlohmann::json& config) {
  nlohmann::json c = config;
  if (c.is_object()) c.erase("seed");
  return c.dump();
}

std::string replicateKeyFromSummary(const nlohmann::json& summary) {
  nlohmann::json k = nlohmann::json::object();
  if (summary.is_object()) {
    for (const char* key : kSummaryKeyFields) {
      auto it = summary.find(key);
      if (it != summary.end()) k[key] = *it;
    }
    // A poured column's settled height differs from seed to seed; the point is the height asked for
    // (the summary's H_i_m and alpha are the settled ones, docs/results-format.md).
    for (const auto& [asked, key] : {std::pair{"H_i_asked_m", "H_i_m"}, std::pair{"alpha_asked", "alpha"}}) {
      auto it = summary.find(asked);
      if (it != summary.end()) k[key] = *it;
    }
  }
  return k.dump();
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
  if (auto it = s.find("seed"); it != s.end() && it->is_number_integer() &&
                                (it->is_number_unsigned() || it->get<std::int64_t>() >= 0)) {
    p.seed = it->get<std::uint64_t>();
  }
  p.point_key = replicateKeyFromSummary(s);
  p.point_key_source = "summary";
  p.summary = s;
  return p;
}

AnalysisReport analyzeRuns(std::vector<RunPoint> runs, const AnalyzeSettings& settings) {
  AnalysisReport rep;
  rep.runs = std::move(runs);
  rep.n_boot_replicates = settings.n_boot_replicates;
  rep.seed = settings.seed;
  rep.weighting = analysis::weightingName(settings.weighting);
  std::stable_sort(rep.runs.begin(), rep.runs.end(), [](const RunPoint& a, const RunPoint& b) {
    if (a.R_i_over_d != b.R_i_over_d) return a.R_i_over_d < b.R_i_over_d;
    return a.alpha_eff < b.alpha_eff;
  });
  // The runs that enter the fits, grouped into points by configuration.
  std::vector<int> fitted;
  std::vector<std::string> keys;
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
    fitted.push_back(i);
    keys.push_back(p.point_key_source + ":" + p.point_key);
  }
  std::vector<analysis::StudyPoint> study;
  for (const std::vector<std::size_t>& group : analysis::groupByKey(keys)) {
    PointResult pr;
    analysis::StudyPoint sp;
    const RunPoint& first = rep.runs[fitted[group.front()]];
    pr.key = first.point_key;
    pr.key_source = first.point_key_source;
    sp.L = first.R_i_over_d;
    for (std::size_t g : group) {
      const RunPoint& p = rep.runs[fitted[g]];
      pr.runs.push_back(fitted[g]);
      sp.alpha_eff.push_back(p.alpha_eff);
      sp.R.push_back(p.runout);
      sp.xi_over_H_t.push_back(p.xi_over_H_t.value_or(std::numeric_limits<double>::quiet_NaN()));
    }
    rep.points.push_back(std::move(pr));
    study.push_back(std::move(sp));
  }
  analysis::StudySettings ss;
  ss.alpha_c_inf = settings.alpha_c_inf;
  ss.weighting = settings.weighting;
  ss.n_boot_points = settings.n_boot;
  ss.n_boot_replicates = settings.n_boot_replicates;
  ss.seed = settings.seed;
  const analysis::StudyFit fit = analysis::fitStudy(study, ss);
  rep.replicate_boot = analysis::bootstrapStudy(study, fit, ss);
  for (std::size_t i = 0; i < rep.points.size(); ++i) rep.points[i].mean = fit.means[i];
  for (std::size_t z = 0; z < fit.sizes.size(); ++z) {
    const analysis::StudySize& fz = fit.sizes[z];
    SizeResult sr;
    sr.R_i_over_d = fz.L;
    sr.points = fz.points;
    for (int pi : fz.points)
      for (int r : rep.points[pi].runs) sr.runs.push_back(r);
    sr.fit = fz.fit;
    sr.boot = fz.boot;
    sr.weights = fz.weights;
    if (z < rep.replicate_boot.sizes.size()) sr.replicate = rep.replicate_boot.sizes[z];
    rep.sizes.push_back(std::move(sr));
  }
  rep.alpha_c_law = fit.alpha_c_law;
  rep.R_c_law = fit.R_c_law;
  rep.alpha_c_inf = fit.alpha_c_inf;
  rep.alpha_c_inf_source = fit.alpha_c_inf_source;
  rep.collapse = fit.collapse;
  rep.xi_law = fit.xi_law;
  rep.xi_points = fit.xi_points;
  rep.xi_weights = fit.xi_weights;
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
    r["seed"] = p.seed ? json(*p.seed) : json(nullptr);
    runs.push_back(r);
  }
  json points = json::array();
  for (const PointResult& pt : rep.points) {
    json ids = json::array(), seeds = json::array();
    for (int i : pt.runs) {
      ids.push_back(rep.runs[i].id);
      seeds.push_back(rep.runs[i].seed ? json(*rep.runs[i].seed) : json(nullptr));
    }
    const analysis::PointMean& m = pt.mean;
    points.push_back({{"R_i_over_d", m.L},
                      {"n", m.R.n},
                      {"alpha_eff", m.alpha_eff.mean},
                      {"R", m.R.mean},
                      {"R_se", numOrNull(m.R.se)},
                      {"R_stats", statsJson(m.R)},
                      {"alpha_eff_stats", statsJson(m.alpha_eff)},
                      {"xi_over_H_t_stats", statsJson(m.xi)},
                      {"error_bar", m.R.n >= 2},
                      {"runs", ids},
                      {"seeds", seeds},
                      {"key_source", pt.key_source},
                      {"key", pt.key}});
  }
  json sizes = json::array();
  for (const SizeResult& s : rep.sizes) {
    sizes.push_back({{"R_i_over_d", s.R_i_over_d},
                     {"n_runs", s.runs.size()},
                     {"n_points", s.points.size()},
                     {"ok", s.fit.ok},
                     {"message", s.fit.message},
                     {"alpha_c", s.fit.alpha_c},
                     {"R_c", s.fit.R_c},
                     {"slope_below", s.fit.slope_below},
                     {"slope_above", s.fit.slope_above},
                     {"rss", s.fit.rss},
                     {"weighted", s.fit.weighted},
                     {"weights", s.weights},
                     {"bootstrap",
                      {{"ok", s.boot.ok},
                       {"n_ok", s.boot.n_ok},
                       {"alpha_c_mean", s.boot.alpha_c_mean},
                       {"alpha_c_std", s.boot.alpha_c_std},
                       {"R_c_mean", s.boot.R_c_mean},
                       {"R_c_std", s.boot.R_c_std}}},
                     {"replicate_bootstrap",
                      {{"alpha_c", spreadJson(s.replicate.alpha_c)},
                       {"R_c", spreadJson(s.replicate.R_c)},
                       {"slope_below", spreadJson(s.replicate.slope_below)},
                       {"slope_above", spreadJson(s.replicate.slope_above)}}}});
  }
  const auto& c = rep.collapse;
  const analysis::StudyBootstrap& rb = rep.replicate_boot;
  return json{
      {"ok", true},
      {"runs", runs},
      {"skipped", rep.skipped},
      {"points", points},
      {"replicate_bootstrap",
       {{"ok", rb.ok},
        {"message", rb.message},
        {"n_boot", rep.n_boot_replicates},
        {"seed", rep.seed},
        {"replicated_points", rb.replicated_points}}},
      {"weighting", rep.weighting},
      {"sizes", sizes},
      {"size_laws",
       {{"alpha_c", fitJson(rep.alpha_c_law, rb.alpha_c_law_c_inf, rb.alpha_c_law_a, rb.alpha_c_law_b)},
        {"R_c", fitJson(rep.R_c_law, rb.R_c_law_c_inf, rb.R_c_law_a, rb.R_c_law_b)},
        {"n_sizes", rep.sizes.size()}}},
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
        {"n_boot_ok", c.n_boot_ok},
        {"weighted", false},
        {"replicate_bootstrap", {{"nu", spreadJson(rb.nu)}, {"beta1", spreadJson(rb.beta1)}}}}},
      {"xi_law",
       {{"ok", rep.xi_law.ok},
        {"n", rep.xi_points},
        {"A", rep.xi_law.A},
        {"zeta", -rep.xi_law.p},
        {"zeta_std", rep.xi_law.p_std},
        {"weighted", rep.xi_law.weighted},
        {"weights", rep.xi_weights},
        {"replicate_bootstrap", {{"zeta", spreadJson(rb.zeta)}}}}}};
}

std::string formatReport(const AnalysisReport& rep) {
  std::ostringstream out;
  char line[512];
  out << "runs (" << rep.runs.size() << ")\n";
  std::snprintf(line, sizeof line, "  %-22s %6s %6s %5s %5s %9s %7s %7s %9s %6s %9s\n", "id", "R_i/d",
                "alpha", "mu_p", "mu_w", "alpha_eff", "R", "halt_s", "xi/H_t", "seed", "status");
  out << line;
  for (const RunPoint& p : rep.runs) {
    std::string id = p.id.size() > 22 ? "..." + p.id.substr(p.id.size() - 19) : p.id;
    std::snprintf(line, sizeof line, "  %-22s %6s %6s %5s %5s %9s %7s %7s %9s %6s %9s\n", id.c_str(),
                  fmt(p.R_i_over_d).c_str(), fmt(p.alpha).c_str(), fmt(p.mu_p, 2).c_str(),
                  fmt(p.mu_w, 2).c_str(), fmt(p.alpha_eff).c_str(), fmt(p.runout).c_str(),
                  fmt(p.halt_time_s).c_str(), p.xi_over_H_t ? fmt(*p.xi_over_H_t).c_str() : "-",
                  p.seed ? std::to_string(*p.seed).c_str() : "-", p.status.c_str());
    out << line;
  }
  for (const std::string& s : rep.skipped) out << "  skipped " << s << "\n";

  int single = 0;
  for (const PointResult& pt : rep.points) single += pt.mean.R.n < 2 ? 1 : 0;
  out << "\npoints (" << rep.points.size()
      << ": runs grouped by configuration, all but the seed equal; R = mean +- standard error)\n";
  std::snprintf(line, sizeof line, "  %6s %5s %9s %3s %18s %8s %17s %9s\n", "R_i/d", "mu_p", "alpha_eff", "n",
                "R", "sd", "min..max", "xi/H_t");
  out << line;
  for (const PointResult& pt : rep.points) {
    const analysis::PointMean& m = pt.mean;
    const RunPoint& first = rep.runs[pt.runs.front()];
    const std::string R = m.R.n >= 2 ? pm(m.R.mean, m.R.se) : fmt(m.R.mean) + " (n=1)";
    const std::string range = m.R.n >= 2 ? fmt(m.R.min) + ".." + fmt(m.R.max) : "-";
    const std::string xi = m.xi.n == 0 ? "-" : m.xi.n >= 2 ? pm(m.xi.mean, m.xi.se) : fmt(m.xi.mean);
    std::snprintf(line, sizeof line, "  %6s %5s %9s %3d %18s %8s %17s %9s\n", fmt(m.L).c_str(),
                  fmt(first.mu_p, 2).c_str(), fmt(m.alpha_eff.mean).c_str(), m.R.n, R.c_str(),
                  fmt(m.R.sd, 2).c_str(), range.c_str(), xi.c_str());
    out << line;
  }
  if (single > 0) {
    out << "  " << single << " of " << rep.points.size()
        << " points have one replicate: no error bar (none is invented; sweep with --seeds N)\n";
  }
  const analysis::StudyBootstrap& rb = rep.replicate_boot;
  out << "\nerrors: +- rep = bootstrap over replicates (" << rep.n_boot_replicates << " resamples, seed "
      << rep.seed << ", " << rb.replicated_points << " replicated points); +- pts = resampling the points\n";
  if (!rb.ok) out << "  no replicate bootstrap: " << rb.message << "\n";
  out << "weights of the break-point and xi fits: " << rep.weighting
      << " (--weights none|se|pooled; the size laws and the collapse are unweighted)\n";

  out << "\ntransition point per size (break-point fit of log R against log alpha_eff on the point means)\n";
  std::snprintf(line, sizeof line, "  %6s %6s %18s %9s %18s %9s %16s %16s  %s\n", "R_i/d", "points",
                "alpha_c", "+- pts", "R_c", "+- pts", "slope<", "slope>", "weights");
  out << line;
  for (const SizeResult& s : rep.sizes) {
    if (!s.fit.ok) {
      std::snprintf(line, sizeof line, "  %6s %6zu  no fit: %s\n", fmt(s.R_i_over_d).c_str(), s.points.size(),
                    s.fit.message.c_str());
    } else {
      std::snprintf(
          line, sizeof line, "  %6s %6zu %18s %9s %18s %9s %16s %16s  %s\n", fmt(s.R_i_over_d).c_str(),
          s.points.size(), pmRep(s.fit.alpha_c, s.replicate.alpha_c).c_str(),
          s.boot.ok ? fmt(s.boot.alpha_c_std, 2).c_str() : "-", pmRep(s.fit.R_c, s.replicate.R_c).c_str(),
          s.boot.ok ? fmt(s.boot.R_c_std, 2).c_str() : "-",
          pmRep(s.fit.slope_below, s.replicate.slope_below).c_str(),
          pmRep(s.fit.slope_above, s.replicate.slope_above).c_str(), s.weights.c_str());
    }
    out << line;
  }
  out << "\nsize laws y = c_inf + a (R_i/d)^b (unweighted; +- rep)\n";
  if (rep.sizes.size() < 4) {
    out << "  need fitted break points at >= 4 sizes (have " << rep.sizes.size() << ")\n";
  } else {
    struct Law {
      const char* name;
      const analysis::PowerLawOffsetFit* f;
      const analysis::Spread *c, *a, *b;
    };
    for (const Law& l :
         {Law{"alpha_c", &rep.alpha_c_law, &rb.alpha_c_law_c_inf, &rb.alpha_c_law_a, &rb.alpha_c_law_b},
          Law{"R_c", &rep.R_c_law, &rb.R_c_law_c_inf, &rb.R_c_law_a, &rb.R_c_law_b}}) {
      if (l.f->ok) {
        out << "  " << l.name << ": c_inf = " << pmRep(l.f->c_inf, *l.c) << ", a = " << pmRep(l.f->a, *l.a)
            << ", b = " << pmRep(l.f->b, *l.b) << "\n";
      } else {
        out << "  " << l.name << ": no fit\n";
      }
    }
  }
  out << "\nfinite-size scaling R = L^(-beta1/nu) F[(alpha_eff - alpha_c_inf) L^(1/nu)], alpha_c_inf = "
      << fmt(rep.alpha_c_inf) << " (" << rep.alpha_c_inf_source << "; unweighted)\n";
  if (rep.collapse.ok) {
    out << "  nu = " << pmRep(rep.collapse.nu, rb.nu) << " (+- pts " << fmt(rep.collapse.nu_std, 2)
        << "), beta1 = " << pmRep(rep.collapse.beta1, rb.beta1) << " (+- pts "
        << fmt(rep.collapse.beta1_std, 2) << ") (" << rep.collapse.n << " points, " << rep.collapse.n_sizes
        << " sizes, cost " << fmt(rep.collapse.cost) << ")\n";
  } else {
    out << "  no fit: " << rep.collapse.message << "\n";
  }
  out << "\ncorrelation length xi / H_t = A (alpha_eff - alpha_c_inf)^(-zeta)\n";
  if (rep.xi_law.ok) {
    out << "  zeta = " << pmRep(-rep.xi_law.p, rb.zeta) << " (+- fit " << fmt(rep.xi_law.p_std, 2)
        << "), A = " << fmt(rep.xi_law.A) << " (" << rep.xi_points << " points; weights " << rep.xi_weights
        << ")\n";
  } else {
    out << "  " << rep.xi_points << " points with xi (jobs ask with correlation_t_s); the fit needs >= 3\n";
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
