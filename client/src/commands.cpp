// The request/reply commands: submit, sweep, status, list, cancel, result, ping. watch (watch.cpp), fetch
// (fetch.cpp), server (server_cmd.cpp) and run (run_local.cpp) have their own files.
#include "client/commands.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "client/args.h"

namespace runout::client {

namespace {

Error makeError(ErrorCode code, std::string message, std::string path = "") {
  Error e;
  e.code = code;
  e.message = std::move(message);
  e.path = std::move(path);
  return e;
}

/// A JSON file that must parse (a sweep's base or grid): parse errors are invalid config (5).
std::optional<Failure> loadJson(const std::string& path, nlohmann::json& out) {
  Result<std::string> text = readInput(path);
  if (!text) return localFailure(ExitCode::kUsage, "usage", text.error());
  out = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (out.is_discarded()) {
    return localFailure(ExitCode::kInvalidConfig, "parse_error",
                        makeError(ErrorCode::kParseError, path + ": invalid JSON"));
  }
  return std::nullopt;
}

void printJob(const GlobalOptions& o, const Received& r, const proto::JobStatus& job) {
  if (o.json) {
    printJsonLine(r.body);
  } else if (o.quiet) {
    std::cout << job.job_id << "\n";
  } else {
    std::cout << formatJobDetail(job);
  }
}

}  // namespace

Result<std::string> readInput(const std::string& path) {
  std::stringstream ss;
  if (path == "-") {
    ss << std::cin.rdbuf();
    return ss.str();
  }
  std::ifstream f(path, std::ios::binary);
  if (!f) return makeError(ErrorCode::kIo, "cannot read " + path);
  ss << f.rdbuf();
  if (f.bad()) return makeError(ErrorCode::kIo, "cannot read " + path);
  return ss.str();
}

std::string withPreset(const std::string& json_text, const std::string& preset) {
  if (preset.empty()) return json_text;
  nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object()) return json_text;
  doc["preset"] = preset;
  return doc.dump();
}

std::optional<Failure> loadConfig(const std::string& path, proto::ColumnConfig& out,
                                  const std::string& preset) {
  Result<std::string> text = readInput(path);
  if (!text) return localFailure(ExitCode::kUsage, "usage", text.error());
  Result<proto::ColumnConfig> cfg = proto::decodeColumnConfig(withPreset(*text, preset));
  if (!cfg) {
    Error e = cfg.error();
    e.message = path + ": " + e.message;
    return localFailure(ExitCode::kInvalidConfig, std::string(errorCodeName(e.code)), e);
  }
  out = *cfg;
  return std::nullopt;
}

std::optional<Failure> callServer(Connection& connection, proto::RequestBody body, Received& out) {
  Result<Received> r = connection.call(connection.makeRequest(std::move(body)));
  if (!r) return transportFailure(r.error());
  if (const auto* e = std::get_if<Error>(&r->reply.body)) return serverFailure(*e);
  out = std::move(*r);
  return std::nullopt;
}

int cmdSubmit(const GlobalOptions& o, const SubmitArgs& args) {
  // Every config is checked before any is sent: a bad one in a list submits nothing.
  std::vector<proto::ColumnConfig> configs(args.configs.size());
  for (std::size_t i = 0; i < args.configs.size(); ++i) {
    if (auto f = loadConfig(args.configs[i], configs[i], args.preset)) return report(o, *f);
  }
  Connection c(o);
  for (std::size_t i = 0; i < configs.size(); ++i) {
    std::string key = args.idempotency_key.empty() ? makeIdempotencyKey(o.user) : args.idempotency_key;
    if (!args.idempotency_key.empty() && configs.size() > 1) key += "-" + std::to_string(i + 1);
    Received r;
    if (auto f = callServer(c, proto::SubmitRequest{configs[i], key}, r)) {
      // Say which key was used, so the same submit can be retried by hand without a duplicate.
      f->error.message += " (config " + args.configs[i] + ", idempotency key " + key + ")";
      return report(o, *f);
    }
    const auto& reply = std::get<proto::SubmitReply>(r.reply.body);
    if (o.json) {
      nlohmann::json line = r.body;
      line["idempotency_key"] = key;
      line["config_file"] = args.configs[i];
      printJsonLine(line);
    } else if (o.quiet) {
      std::cout << reply.job.job_id << "\n";
    } else {
      std::cout << reply.job.job_id << "  " << proto::jobStateName(reply.job.state) << "  " << args.configs[i]
                << (reply.duplicate ? "  (already submitted with this key)" : "") << "\n";
      std::cerr << "idempotency key " << key << "\n";
    }
  }
  return toInt(ExitCode::kOk);
}

int cmdSweep(const GlobalOptions& o, const SweepArgs& args) {
  nlohmann::json base;
  if (auto f = loadJson(args.base, base)) return report(o, *f);
  if (base.is_object() && !args.preset.empty()) base["preset"] = args.preset;
  if (!base.is_object()) {
    return report(
        o, localFailure(ExitCode::kInvalidConfig, "wrong_type",
                        makeError(ErrorCode::kWrongType, args.base + ": expected a JSON object", "/base")));
  }
  proto::SweepGrid grid;
  if (!args.grid_file.empty()) {
    nlohmann::json g;
    if (auto f = loadJson(args.grid_file, g)) return report(o, *f);
    Result<proto::SweepGrid> parsed = gridFromJson(g);
    if (!parsed) return report(o, serverFailure(parsed.error()));
    grid = *parsed;
  }
  for (const std::string& axis : args.axes) {
    auto parsed = parseAxis(axis);
    if (!parsed) return report(o, serverFailure(parsed.error()));
    grid[parsed->first] = parsed->second;
  }
  if (args.seeds > 0) {
    if (grid.count("seed")) {
      return report(o, localFailure(ExitCode::kUsage, "usage",
                                    makeError(ErrorCode::kInvalidArgument,
                                              "give --seeds N or a seed axis, not both", "/grid/seed")));
    }
    Result<std::vector<nlohmann::json>> seeds = proto::replicateSeeds(base, args.seeds);
    if (!seeds) return report(o, serverFailure(seeds.error()));
    grid["seed"] = *seeds;
  }
  if (grid.empty()) {
    return report(
        o, localFailure(ExitCode::kUsage, "usage",
                        makeError(ErrorCode::kInvalidArgument,
                                  "a sweep needs --grid FILE, --axis NAME=v1,... or --seeds N", "/grid")));
  }
  // The same expansion the server does: an invalid point is reported before anything is sent.
  Result<std::vector<proto::SweepPoint>> points = proto::expandSweep(base, grid);
  if (!points) return report(o, serverFailure(points.error()));
  const std::string key = args.idempotency_key.empty() ? makeIdempotencyKey(o.user) : args.idempotency_key;
  Connection c(o);
  Received r;
  if (auto f = callServer(c, proto::SweepRequest{base, grid, key}, r)) {
    f->error.message += " (idempotency key " + key + ")";
    return report(o, *f);
  }
  const auto& reply = std::get<proto::SweepReply>(r.reply.body);
  // Which point each job replicates: the grid point without its seed (what analyze groups by, there from
  // the whole config without its seed).
  const bool replicated = grid.count("seed") > 0;
  if (o.json) {
    nlohmann::json line = r.body;
    line["idempotency_key"] = key;
    if (replicated && line.contains("jobs") && line["jobs"].is_array()) {
      for (std::size_t i = 0; i < line["jobs"].size() && i < reply.jobs.size(); ++i) {
        line["jobs"][i]["replicate_of"] = proto::replicateOf(reply.jobs[i].point);
      }
    }
    printJsonLine(line);
  } else if (o.quiet) {
    for (const auto& j : reply.jobs) std::cout << j.job_id << "\n";
  } else {
    std::cout << "sweep " << reply.sweep_id << ": " << reply.jobs.size() << " job"
              << (reply.jobs.size() == 1 ? "" : "s")
              << (reply.duplicate ? " (already submitted with this key)" : "") << "\n";
    for (const auto& j : reply.jobs) {
      std::cout << "  " << j.job_id << "  " << j.point.dump();
      if (replicated) std::cout << "  replicate of " << proto::replicateOf(j.point);
      std::cout << "\n";
    }
    std::cerr << "idempotency key " << key << "\n";
  }
  return toInt(ExitCode::kOk);
}

int cmdStatus(const GlobalOptions& o, const std::string& job_id) {
  Connection c(o);
  Received r;
  if (auto f = callServer(c, proto::StatusRequest{job_id}, r)) return report(o, *f);
  const auto& job = std::get<proto::StatusReply>(r.reply.body).job;
  if (o.quiet && !o.json) {
    std::cout << proto::jobStateName(job.state) << "\n";
  } else {
    printJob(o, r, job);
  }
  return toInt(ExitCode::kOk);
}

int cmdList(const GlobalOptions& o, const ListArgs& args) {
  proto::ListRequest req;
  Result<std::vector<proto::JobState>> states = parseStates(args.states);
  if (!states) return report(o, localFailure(ExitCode::kUsage, "usage", states.error()));
  req.states = *states;
  if (!args.sweep_id.empty()) req.sweep_id = args.sweep_id;
  if (!args.owner.empty()) req.owner = args.owner;
  if (!args.cursor.empty()) req.cursor = args.cursor;
  req.limit = args.limit;
  Connection c(o);
  // One request per page; with --all the next page is asked for with the previous reply's cursor
  // (keyset paging on the server: every page costs the same however long the history).
  bool header = false;
  for (;;) {
    Received r;
    if (auto f = callServer(c, req, r)) return report(o, *f);
    const auto& reply = std::get<proto::ListReply>(r.reply.body);
    if (o.json) {
      printJsonLine(r.body);
    } else if (o.quiet) {
      for (const auto& j : reply.jobs) std::cout << j.job_id << "\n";
    } else {
      if (!header) std::cout << jobTableHeader() << "\n";
      header = true;
      for (const auto& j : reply.jobs) std::cout << formatJobRow(j) << "\n";
    }
    if (!reply.next_cursor) break;
    if (!args.all) {
      if (!o.json && !o.quiet)
        std::cerr << "more: runout list --cursor " << *reply.next_cursor << " (or --all)\n";
      break;
    }
    req.cursor = *reply.next_cursor;
  }
  return toInt(ExitCode::kOk);
}

int cmdCancel(const GlobalOptions& o, const CancelArgs& args) {
  if (args.job_id.empty() == args.sweep_id.empty()) {
    return report(
        o, localFailure(ExitCode::kUsage, "usage",
                        makeError(ErrorCode::kInvalidArgument, "give exactly one of JOB and --sweep ID")));
  }
  proto::CancelRequest req;
  if (!args.job_id.empty()) req.job_id = args.job_id;
  if (!args.sweep_id.empty()) req.sweep_id = args.sweep_id;
  Connection c(o);
  Received r;
  if (auto f = callServer(c, req, r)) return report(o, *f);
  const auto& reply = std::get<proto::CancelReply>(r.reply.body);
  if (o.json) {
    printJsonLine(r.body);
  } else {
    for (const auto& j : reply.jobs) {
      if (o.quiet) {
        std::cout << j.job_id << "\n";
      } else {
        std::cout << j.job_id << "  " << proto::jobStateName(j.state) << "\n";
      }
    }
  }
  return toInt(ExitCode::kOk);
}

int cmdResult(const GlobalOptions& o, const std::string& job_id) {
  Connection c(o);
  Received r;
  if (auto f = callServer(c, proto::ResultRequest{job_id}, r)) return report(o, *f);
  const auto& reply = std::get<proto::ResultReply>(r.reply.body);
  if (o.json) {
    printJsonLine(r.body);
  } else if (o.quiet) {
    for (const auto& file : reply.files) std::cout << file.name << "\n";
  } else {
    std::cout << "job          " << reply.job_id << "\n" << formatSummary(reply.summary);
    std::cout << "files       ";
    for (const auto& file : reply.files) std::cout << " " << file.name << " (" << file.size_bytes << " B)";
    std::cout << "\n";
  }
  return toInt(ExitCode::kOk);
}

int cmdPing(const GlobalOptions& o) {
  Connection c(o);
  Received r;
  const auto t0 = std::chrono::steady_clock::now();
  if (auto f = callServer(c, proto::PingRequest{}, r)) return report(o, *f);
  const double rtt_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const auto& reply = std::get<proto::PingReply>(r.reply.body);
  if (o.json) {
    nlohmann::json line = r.body;
    line["server"] = o.server;
    line["rtt_ms"] = rtt_ms;
    printJsonLine(line);
  } else if (!o.quiet) {
    std::printf("pong from %s: server time %s, %.1f ms\n", o.server.c_str(),
                proto::formatTimestamp(reply.server_time_ms).c_str(), rtt_ms);
  }
  return toInt(ExitCode::kOk);
}

}  // namespace runout::client
