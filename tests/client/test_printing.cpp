// Unit tests of what the CLI prints: error objects, job rows and details, summaries, the progress bar.
#include <gtest/gtest.h>

#include "client/printing.h"
#include "client/progress_bar.h"
#include "client/transport.h"

namespace runout::client {
namespace {

proto::JobStatus job() {
  proto::JobStatus j;
  j.job_id = "j-000042";
  j.user = "alice";
  j.state = proto::JobState::kRunning;
  j.created_at_ms = 1797180235123;  // 2026-12-13T16:43:55.123Z
  j.seq = 17;
  j.attempts = 1;
  j.progress.fraction = 0.31;
  j.progress.time_s = 0.155;
  j.progress.kinetic_energy_J = 0.00042;
  j.progress.eta_s = 48.5;
  return j;
}

TEST(Failure, JsonObjectHasCodeMessagePath) {
  Error e;
  e.code = ErrorCode::kNotFound;
  e.message = "no job j-1";
  e.path = "/job_id";
  const Failure f = serverFailure(e);
  EXPECT_EQ(f.exit, ExitCode::kNotFound);
  const nlohmann::json j = failureJson(f);
  EXPECT_EQ(j["ok"], false);
  EXPECT_EQ(j["error"]["code"], "not_found");
  EXPECT_EQ(j["error"]["message"], "no job j-1");
  EXPECT_EQ(j["error"]["path"], "/job_id");
}

TEST(Failure, TransportUnavailableIsUnreachable) {
  GlobalOptions o;
  o.server = "tcp://127.0.0.1:1";
  o.timeout_ms = 100;
  const Failure f = transportFailure(unreachableError(o, 3));
  EXPECT_EQ(f.exit, ExitCode::kUnreachable);
  EXPECT_EQ(f.code, "unreachable");
  EXPECT_NE(f.error.message.find("tcp://127.0.0.1:1"), std::string::npos);
  EXPECT_NE(f.error.message.find("3 attempts of 100 ms"), std::string::npos);
}

TEST(JobRow, AlignedColumns) {
  const std::string row = formatJobRow(job());
  EXPECT_NE(row.find("j-000042"), std::string::npos);
  EXPECT_NE(row.find("RUNNING"), std::string::npos);
  EXPECT_NE(row.find("31.0%"), std::string::npos);
  EXPECT_NE(row.find("2026-12-13 16:43:55"), std::string::npos);
  EXPECT_EQ(row.find("STATE"), std::string::npos);
  EXPECT_EQ(jobTableHeader().find("STATE"), row.find("RUNNING"));
}

TEST(JobDetail, ListsFieldsAndError) {
  proto::JobStatus j = job();
  j.state = proto::JobState::kFailed;
  j.error = "numerical: grain 7 at step 12";
  const std::string d = formatJobDetail(j);
  EXPECT_NE(d.find("state        FAILED"), std::string::npos) << d;
  EXPECT_NE(d.find("error        numerical: grain 7 at step 12"), std::string::npos) << d;
  EXPECT_NE(d.find("started      -"), std::string::npos) << d;
  EXPECT_NE(d.find("eta 48.5 s"), std::string::npos) << d;
}

TEST(Summary, RunoutAlphaEffHaltTime) {
  const auto s = nlohmann::json::parse(
      R"({"status": "at_rest", "message": "", "grain_model": "voronoi", "n_grains": 628, "R_i_m": 0.01,
          "alpha": 2, "alpha_eff": 1.633, "R_inf_m": 0.0262, "runout": 1.62, "halt_time_s": 0.41})");
  const std::string out = formatSummary(s);
  EXPECT_NE(out.find("R = (R_inf - R_i)/R_i = 1.6200"), std::string::npos) << out;
  EXPECT_NE(out.find("R_inf = 0.0262 m"), std::string::npos) << out;
  EXPECT_NE(out.find("alpha_eff = 1.633"), std::string::npos) << out;
  EXPECT_NE(out.find("halt time    0.4100 s"), std::string::npos) << out;
  EXPECT_NE(out.find("628 (voronoi)"), std::string::npos) << out;
  EXPECT_EQ(out.find("message"), std::string::npos) << out;
  EXPECT_EQ(formatSummary(nlohmann::json::object()), "");
}

TEST(Duration, Units) {
  EXPECT_EQ(formatDuration(12.34), "12.3 s");
  EXPECT_EQ(formatDuration(245), "4 min 05 s");
  EXPECT_EQ(formatDuration(3720), "1 h 02 min");
  EXPECT_EQ(formatDuration(-1), "-");
}

TEST(ProgressBar, FillsInProportion) {
  proto::JobStatus j = job();
  j.progress.fraction = 0.5;
  const std::string bar = renderProgressBar(j, 10);
  EXPECT_EQ(bar.substr(0, 13), "[#####.....] ") << bar;
  EXPECT_NE(bar.find(" 50.0 %"), std::string::npos) << bar;
  j.progress.fraction = 1.7;  // clamped
  EXPECT_EQ(renderProgressBar(j, 4).substr(0, 6), "[####]");
  j.progress.fraction = -0.2;
  EXPECT_EQ(renderProgressBar(j, 4).substr(0, 6), "[....]");
}

TEST(ProgressBar, PlainLine) {
  const std::string line = renderProgressLine(job());
  EXPECT_EQ(line.rfind("j-000042 RUNNING fraction=0.310 time_s=0.155", 0), 0u) << line;
  EXPECT_NE(line.find("eta_s=48.5"), std::string::npos) << line;
}

TEST(ProgressBar, ShowsThePhaseWithItsOwnFraction) {
  proto::JobStatus j = job();
  j.progress.phase = "settling";
  j.progress.phase_fraction = 0.5;
  j.progress.phase_eta_s = 12.34;
  j.progress.phase_time_s = 0.15;
  j.progress.phase_estimate = "steps";
  const std::string bar = renderProgressBar(j, 10);
  EXPECT_EQ(bar.substr(0, 13), "[#####.....] ") << bar;  // the phase's 50 %, not the run's 31 %
  EXPECT_NE(bar.find("RUNNING  settling 50.0 % eta 12.3 s (steps)"), std::string::npos) << bar;
  EXPECT_NE(bar.find("| run 31.0 %"), std::string::npos) << bar;
  const std::string line = renderProgressLine(j);
  EXPECT_NE(
      line.find(" phase=settling phase_fraction=0.500 phase_eta_s=12.3 phase_time_s=0.15 estimate=steps"),
      std::string::npos)
      << line;
  j.progress.phase = "building";  // no measure: an empty bar, no percentage
  j.progress.phase_fraction.reset();
  j.progress.phase_eta_s.reset();
  j.progress.phase_estimate = "none";
  EXPECT_EQ(renderPhase(j.progress), "building");
  EXPECT_EQ(renderProgressBar(j, 4).substr(0, 6), "[....]");
}

TEST(ProgressBar, PlainOutputFollowsThePhase) {
  char* buf = nullptr;
  std::size_t size = 0;
  std::FILE* mem = open_memstream(&buf, &size);
  ASSERT_NE(mem, nullptr);
  {
    ProgressBar bar(mem, /*tty=*/false);
    proto::JobStatus j = job();
    j.progress.fraction = 0.0;
    j.progress.phase = "settling";
    j.progress.phase_fraction = 0.2;
    bar.update(j);
    j.progress.phase_fraction = 0.6;  // same run percentage, the settle advanced: a new line
    bar.update(j);
    j.progress.phase = "collapsing";
    j.progress.phase_fraction = 0.6;  // same percentages, new phase: a new line
    bar.update(j);
  }
  std::fclose(mem);
  const std::string out(buf, size);
  std::free(buf);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 3) << out;
}

TEST(ProgressBar, PlainOutputSkipsRepeats) {
  char* buf = nullptr;
  std::size_t size = 0;
  std::FILE* mem = open_memstream(&buf, &size);
  ASSERT_NE(mem, nullptr);
  {
    ProgressBar bar(mem, /*tty=*/false);
    proto::JobStatus j = job();
    bar.update(j);
    j.progress.time_s = 0.156;  // same state and percentage: no new line
    bar.update(j);
    j.state = proto::JobState::kCompleted;
    j.progress.fraction = 1.0;
    bar.update(j);
  }
  std::fclose(mem);
  const std::string out(buf, size);
  std::free(buf);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 2) << out;
  EXPECT_EQ(out.find('\r'), std::string::npos);
}

}  // namespace
}  // namespace runout::client
