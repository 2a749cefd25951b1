// runout: the command-line client. Wires the commands (client/commands.h) to CLI11: the local `run` and the
// service commands that talk to runoutd. docs/cli.md is the manual; exit codes in client/exit_codes.h.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "client/analyze.h"
#include "client/args.h"
#include "client/commands.h"
#include "client/exit_codes.h"
#include "client/keys.h"

namespace {

using runout::client::ExitCode;

}  // namespace

int main(int argc, char** argv) {
  namespace rc = runout::client;
  CLI::App app{"runout: granular column collapse with the discrete element method, locally or on runoutd"};
  app.set_version_flag("--version", std::string(RUNOUT_VERSION));
  app.require_subcommand(1);
  // Global options may also follow the subcommand: `runout status J --server tcp://...`.
  app.fallthrough();

  rc::GlobalOptions o;
  std::string server_flag;
  std::string user_flag;
  app.add_option("--server", server_flag,
                 "runoutd endpoint (env RUNOUT_SERVER; default tcp://127.0.0.1:5555)");
  app.add_option("--user", user_flag, "who asks (default $USER or the login name)");
  runout::client::KeySources keys;
  app.add_option("--key", keys.key_flag,
                 "your CURVE keypair file (env RUNOUT_KEY; default ~/.config/runout/key.json)");
  app.add_option("--server-key", keys.server_key_flag,
                 "the server's public key, a server.pub file or Z85 text (env RUNOUT_SERVER_KEY; default "
                 "~/.config/runout/server.pub); none: connect without CURVE");
  app.add_option("--timeout-ms", o.timeout_ms, "wait this long for each reply before retrying [ms]")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{3600000}));
  app.add_option("--retries", o.retries, "retries after the first attempt (Lazy Pirate, new socket each)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));

  auto common = [&](CLI::App* sub, const char* quiet_help) {
    sub->add_flag("--json", o.json,
                  "one JSON object per line on stdout (errors as {\"ok\": false, \"error\": ...})");
    sub->add_flag("-q,--quiet", o.quiet, quiet_help);
    return sub;
  };

  rc::RunArgs run_a;
  CLI::App* run = common(app.add_subcommand("run", "run one column locally and write DIR/summary.json"),
                         "no progress output");
  run->add_option("config", run_a.config, "column config (JSON; see docs/config.md)")->required();
  run->add_option("-o,--out", run_a.out_dir, "output folder")->capture_default_str();
  const auto presets = CLI::IsMember({"draft", "standard", "reference"});
  run->add_option("--preset", run_a.preset,
                  "fidelity preset (docs/speed-accuracy.md); the config's fields still win")
      ->check(presets);
  run->add_option("--threads", run_a.threads,
                  "threads of the step, 1-256 or 0 = every core (the result is the same on any count)")
      ->check(CLI::Range(0, 256));

  rc::SubmitArgs submit_a;
  CLI::App* submit =
      common(app.add_subcommand("submit", "submit column configs as jobs"), "print job ids only");
  submit->add_option("config", submit_a.configs, "column config files ('-': stdin)")->required();
  submit->add_option("--preset", submit_a.preset, "fidelity preset for every config (docs/speed-accuracy.md)")
      ->check(presets);
  submit->add_option("--idempotency-key", submit_a.idempotency_key,
                     "key that makes a retried submit return the first job (default: generated)");

  rc::SweepArgs sweep_a;
  CLI::App* sweep =
      common(app.add_subcommand("sweep", "submit the cartesian product of a grid over a base config"),
             "print job ids only");
  sweep->add_option("base", sweep_a.base, "base column config (may lack keys the grid gives)")->required();
  sweep->add_option("--grid", sweep_a.grid_file, "JSON file {key: [values], ...}");
  sweep->add_option("--axis", sweep_a.axes, "NAME=v1,v2,... (repeatable)");
  sweep->add_option("--idempotency-key", sweep_a.idempotency_key, "as for submit");
  sweep->add_option("--preset", sweep_a.preset, "fidelity preset of the base config")->check(presets);
  sweep
      ->add_option(
          "--seeds", sweep_a.seeds,
          "N replicates of every point: a seed axis base_seed + 0 .. N-1 (base_seed: the base's, else 1)")
      ->check(CLI::Range(std::int64_t{1}, static_cast<std::int64_t>(runout::proto::kMaxSweepPoints)));

  std::string job_id;
  CLI::App* status = common(app.add_subcommand("status", "show one job"), "print the state only");
  status->add_option("job", job_id, "job id")->required();

  rc::ListArgs list_a;
  CLI::App* list = common(app.add_subcommand("list", "list your jobs, newest first"), "print job ids only");
  list->add_option("--state", list_a.states, "only jobs in this state (repeatable)");
  list->add_option("--sweep", list_a.sweep_id, "only the jobs of this sweep");
  list->add_option("--owner", list_a.owner, "another user's jobs (admins only)");
  list->add_option("--limit", list_a.limit, "most jobs to list")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{1}, runout::proto::kMaxListLimit));
  list->add_option("--cursor", list_a.cursor, "continue a previous listing");
  list->add_flag("--all", list_a.all,
                 "list every page (follows the server's cursors, --limit jobs per request)");

  rc::WatchArgs watch_a;
  CLI::App* watch =
      common(app.add_subcommand("watch", "follow a job until it ends"), "no progress; print the final state");
  watch->add_option("job", watch_a.job_id, "job id")->required();
  watch->add_flag("--exit-status", watch_a.exit_status, "exit 4 if the job FAILED, 6 if it was CANCELLED");
  watch
      ->add_option("--wait-timeout-s", watch_a.wait_timeout_s,
                   "give up with exit 9 after this long [s]; 0: never")
      ->check(CLI::NonNegativeNumber);
  watch->add_flag("--no-progress", watch_a.no_progress, "no progress output");

  rc::CancelArgs cancel_a;
  CLI::App* cancel = common(app.add_subcommand("cancel", "cancel a job or a sweep"), "print job ids only");
  cancel->add_option("job", cancel_a.job_id, "job id");
  cancel->add_option("--sweep", cancel_a.sweep_id, "cancel every unfinished job of this sweep");

  CLI::App* result =
      common(app.add_subcommand("result", "show a COMPLETED job's summary"), "print file names only");
  result->add_option("job", job_id, "job id")->required();

  rc::FetchArgs fetch_a;
  CLI::App* fetch =
      common(app.add_subcommand("fetch", "download a COMPLETED job's files"), "print paths only");
  fetch->add_option("job", fetch_a.job_id, "job id")->required();
  fetch->add_option("-o,--out", fetch_a.out_dir, "folder to write into (created)")->required();
  fetch->add_option("file", fetch_a.files, "files to fetch (default: all of the result's)");
  fetch->add_option("--chunk-bytes", fetch_a.chunk_bytes, "bytes per request")
      ->capture_default_str()
      ->check(CLI::Range(std::uint64_t{1}, runout::proto::kMaxChunkBytes));

  rc::ServerArgs server_a;
  CLI::App* server = common(
      app.add_subcommand("server", "run a local runoutd in the foreground (args after --)"), "no banner");
  server->add_option("--bind", server_a.bind, "endpoint to bind (default: --server's)");
  server->add_option(
      "--data-dir", server_a.data_dir,
      "job store and job folders (default $RUNOUT_DATA_DIR, $XDG_DATA_HOME/runout, ~/.local/share/runout)");
  server->add_option("--endpoint-file", server_a.endpoint_file, "write the bound endpoint to this file");
  server->add_option("args", server_a.extra, "more runoutd arguments, after --");

  CLI::App* ping = common(app.add_subcommand("ping", "check that the server answers"), "no output");

  std::string keygen_out;
  CLI::App* keygen =
      common(app.add_subcommand("keygen", "make your CURVE keypair (mode 0600) for a server with --users"),
             "print the public key only");
  keygen->add_option("--out", keygen_out, "where to write it (default ~/.config/runout/key.json)");

  // analyze and plot read the same runs and take the same analysis settings.
  rc::AnalyzeArgs analyze_a;
  std::string weights = "pooled";
  auto analysisOptions = [&](CLI::App* sub) {
    sub->add_option("ids", analyze_a.ids, "sweep id (s-...) or job ids on the server");
    sub->add_option("--from", analyze_a.from_dirs,
                    "local run folder with summary.json, or a folder of them (repeatable)");
    sub->add_option("--alpha-c-inf", analyze_a.settings.alpha_c_inf,
                    "alpha_c_inf of the scaling collapse and the xi law (default: the size law's, else 0.2)");
    sub->add_option("--beta", analyze_a.settings.beta, "alpha_eff = alpha (mu_w + beta mu_p)^(-1/2)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 10.0));
    sub->add_option("--boot", analyze_a.settings.n_boot, "point-resampling bootstrap resamples")
        ->capture_default_str()
        ->check(CLI::Range(0, 100000));
    sub->add_option("--bootstrap", analyze_a.settings.n_boot_replicates,
                    "resamples of the bootstrap over replicates (0: none)")
        ->capture_default_str()
        ->check(CLI::Range(0, 100000));
    sub->add_option("--seed", analyze_a.settings.seed, "seed of both bootstraps")->capture_default_str();
    sub->add_option("--weights", weights,
                    "weights of the break-point and xi fits: none, se (1/se^2 per point), pooled (n/s^2)")
        ->capture_default_str()
        ->check(CLI::IsMember({"none", "se", "pooled"}));
    sub->add_flag("--include-unfinished", analyze_a.settings.include_unfinished,
                  "also fit runs that reached t_max before coming to rest");
    return sub;
  };
  CLI::App* analyze =
      common(analysisOptions(app.add_subcommand(
                 "analyze", "transition points, size laws, scaling collapse of finished runs")),
             "no output");
  CLI::App* plot =
      common(analysisOptions(app.add_subcommand("plot", "draw the paper's figures with gnuplot")),
             "print image paths only");
  plot->add_option("-o,--out", analyze_a.out_dir, "folder for the figures, their data and scripts")
      ->required();
  plot->add_option("--format", analyze_a.format, "svg or png")
      ->capture_default_str()
      ->check(CLI::IsMember({"svg", "png"}));
  plot->add_flag("--per-run", analyze_a.per_run, "per-run figures (P_dm) for every run, not only when <= 8");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : rc::toInt(ExitCode::kUsage);
  }
  analyze_a.settings.weighting = weights == "none" ? runout::analysis::Weighting::kNone
                                 : weights == "se" ? runout::analysis::Weighting::kStandardError
                                                   : runout::analysis::Weighting::kPooled;
  o.server = rc::resolveServer(server_flag, std::getenv("RUNOUT_SERVER"));
  o.user = rc::resolveUser(user_flag);
  for (CLI::App* sub : app.get_subcommands()) o.command = sub->get_name();
  if (keygen->parsed()) {
    const std::string path = keygen_out.empty() ? runout::proto::defaultClientKeyPath() : keygen_out;
    auto made = rc::generateKeyFile(path);
    if (!made) {
      std::fprintf(stderr, "runout keygen: %s\n", made.error().describe().c_str());
      return rc::toInt(ExitCode::kIo);
    }
    if (o.json) {
      const nlohmann::json line = {{"ok", true}, {"path", path}, {"public_key", made->public_key}};
      std::printf("%s\n", line.dump().c_str());
    } else if (o.quiet) {
      std::printf("%s\n", made->public_key.c_str());
    } else {
      std::printf(
          "wrote %s (mode 0600)\npublic key: %s\nsend the public key (never the file) to the "
          "server's admin for its users file\n",
          path.c_str(), made->public_key.c_str());
    }
    return rc::toInt(ExitCode::kOk);
  }
  if (!run->parsed() && !server->parsed()) {
    keys.key_env = std::getenv("RUNOUT_KEY");
    keys.server_key_env = std::getenv("RUNOUT_SERVER_KEY");
    keys.default_key_path = runout::proto::defaultClientKeyPath();
    keys.default_server_pub_path = runout::proto::defaultServerPubPath();
    auto curve = rc::resolveCurveKeys(keys);
    if (!curve) {
      std::fprintf(stderr, "runout %s: %s\n", o.command.c_str(), curve.error().describe().c_str());
      return rc::toInt(ExitCode::kUsage);
    }
    o.curve = *curve;
  }

  if (run->parsed()) return rc::cmdRun(o, run_a);
  if (submit->parsed()) return rc::cmdSubmit(o, submit_a);
  if (sweep->parsed()) return rc::cmdSweep(o, sweep_a);
  if (status->parsed()) return rc::cmdStatus(o, job_id);
  if (list->parsed()) return rc::cmdList(o, list_a);
  if (watch->parsed()) return rc::cmdWatch(o, watch_a);
  if (cancel->parsed()) return rc::cmdCancel(o, cancel_a);
  if (result->parsed()) return rc::cmdResult(o, job_id);
  if (fetch->parsed()) return rc::cmdFetch(o, fetch_a);
  if (ping->parsed()) return rc::cmdPing(o);
  if (analyze->parsed()) return rc::cmdAnalyze(o, analyze_a);
  if (plot->parsed()) return rc::cmdPlot(o, analyze_a);
  if (server->parsed()) {
    return rc::cmdServer(o, server_a);
  }
  return rc::toInt(ExitCode::kUsage);
}
