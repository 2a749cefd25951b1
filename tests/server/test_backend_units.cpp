// The backends' pure parts: the Slurm state mapping (docs/server.md "Slurm states"), the scontrol line
// parser, the time limit, and the --backend / --config options.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "server/runoutd/options.h"
#include "server/runoutd/slurm_state.h"

namespace runout::runoutd {
namespace {

TEST(SlurmState, EveryStateHasItsFateAndMissingIsNeverCompleted) {
  EXPECT_EQ(slurmFate("PENDING"), SlurmFate::kQueued);
  EXPECT_EQ(slurmFate("CONFIGURING"), SlurmFate::kQueued);
  EXPECT_EQ(slurmFate("REQUEUED"), SlurmFate::kQueued);
  EXPECT_EQ(slurmFate("SUSPENDED"), SlurmFate::kQueued);
  EXPECT_EQ(slurmFate("RUNNING"), SlurmFate::kRunning);
  EXPECT_EQ(slurmFate("COMPLETING"), SlurmFate::kRunning);
  EXPECT_EQ(slurmFate("COMPLETED"), SlurmFate::kCompleted);
  for (const char* s : {"FAILED", "TIMEOUT", "OUT_OF_MEMORY", "DEADLINE", "CANCELLED"}) {
    EXPECT_EQ(slurmFate(s), SlurmFate::kFailed) << s;
  }
  for (const char* s : {"NODE_FAIL", "PREEMPTED", "BOOT_FAIL"})
    EXPECT_EQ(slurmFate(s), SlurmFate::kLost) << s;
  // scontrol's and sacct's spellings of the same states.
  EXPECT_EQ(slurmFate("CANCELLED by 0"), SlurmFate::kFailed);
  EXPECT_EQ(slurmFate("COMPLETING+"), SlurmFate::kRunning);
  // An empty or unknown name is no verdict at all (the backend waits), in particular never kCompleted.
  EXPECT_FALSE(slurmFate(""));
  EXPECT_FALSE(slurmFate("WIBBLE"));
}

TEST(SlurmState, ParsesTheScontrolOneLiner) {
  const auto info = parseScontrolJob(
      "JobId=17 JobName=runout-j-00000001-1 UserId=root(0) GroupId=root(0) Priority=1 JobState=TIMEOUT "
      "Reason=TimeLimit Dependency=(null) Requeue=0 Restarts=0 ExitCode=0:15 RunTime=00:01:27\n");
  ASSERT_TRUE(info);
  EXPECT_EQ(info->state, "TIMEOUT");
  EXPECT_EQ(info->reason, "TimeLimit");
  EXPECT_EQ(info->exit_code, "0:15");
  // "DerivedExitCode" must not pass for ExitCode, nor "OldJobState" for JobState.
  const auto other =
      parseScontrolJob("JobId=3 OldJobState=RUNNING JobState=FAILED DerivedExitCode=9:0 ExitCode=3:0");
  ASSERT_TRUE(other);
  EXPECT_EQ(other->state, "FAILED");
  EXPECT_EQ(other->exit_code, "3:0");
  EXPECT_FALSE(parseScontrolJob("slurm_load_jobs error: Invalid job id specified"));
}

TEST(SlurmState, TimeLimitFromTheEstimate) {
  EXPECT_EQ(slurmTimeLimitMinutes(60, 4, 10, 0), 10);            // 4 min estimated: the minimum holds
  EXPECT_EQ(slurmTimeLimitMinutes(3600, 4, 10, 0), 240);         // 1 h x 4
  EXPECT_EQ(slurmTimeLimitMinutes(3600, 4, 10, 1440 / 8), 180);  // capped by --max-job-wall-s
  EXPECT_EQ(slurmTimeLimitMinutes(61, 1, 1, 0), 2);              // rounded up to whole minutes
}

TEST(SlurmState, ParsesSqueueIdsOfJobsTasksAndPendingRanges) {
  const auto plain = parseSqueueId("124");
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->job, "124");
  EXPECT_TRUE(plain->tasks.empty());
  EXPECT_FALSE(plain->holds("124", 0));  // a plain job is no array task
  const auto task = parseSqueueId("123_4");
  ASSERT_TRUE(task);
  EXPECT_EQ(task->job, "123");
  EXPECT_TRUE(task->holds("123", 4));
  EXPECT_FALSE(task->holds("123", 5));
  EXPECT_FALSE(task->holds("12", 4));
  const auto range = parseSqueueId("123_[0-19]");
  ASSERT_TRUE(range);
  EXPECT_TRUE(range->holds("123", 0));
  EXPECT_TRUE(range->holds("123", 19));
  EXPECT_FALSE(range->holds("123", 20));
  // A throttled range with single tasks and gaps (as squeue prints one after some tasks started).
  const auto gaps = parseSqueueId("77_[2,5,9-12%4] ");
  ASSERT_TRUE(gaps);
  EXPECT_TRUE(gaps->holds("77", 2));
  EXPECT_FALSE(gaps->holds("77", 3));
  EXPECT_FALSE(gaps->holds("77", 4));  // the throttle is not a task
  EXPECT_TRUE(gaps->holds("77", 5));
  EXPECT_TRUE(gaps->holds("77", 10));
  EXPECT_FALSE(gaps->holds("77", 13));
  for (const char* bad : {"", "JOBID", "123_", "123_[]", "123_[3-1]", "123_[1,]", "123_[1-2", "12a", "_4",
                          "123_[1-2%]", "123_4x"}) {
    EXPECT_FALSE(parseSqueueId(bad)) << bad;
  }
}

class BackendOptions : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = std::filesystem::temp_directory_path() / ("runoutd-cfg-" + std::to_string(::getpid()) + ".json");
  }
  void TearDown() override { std::filesystem::remove(path_); }
  Result<ParsedOptions> withConfig(const std::string& json, std::vector<std::string> extra = {}) {
    std::ofstream(path_) << json;
    std::vector<std::string> args = {"runoutd", "--config", path_.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return parseOptions(args);
  }
  std::filesystem::path path_;
};

TEST_F(BackendOptions, LocalByDefault) {
  auto o = parseOptions({"runoutd"});
  ASSERT_TRUE(o);
  EXPECT_EQ(o->options.backend, "local");
  EXPECT_EQ(o->options.worker_bind, "tcp://127.0.0.1:0");
}

TEST_F(BackendOptions, SlurmConfigFileIsRead) {
  auto o = withConfig(R"({"backend": "slurm", "worker_bind": "tcp://10.0.0.1:7000",
    "slurm": {"partition": "short", "account": "geo", "qos": "normal", "extra_args": ["--mem=4G"],
              "poll_interval_s": 2, "max_jobs": 8, "use_sacct": true, "array_throttle": 5}})");
  ASSERT_TRUE(o) << o.error().describe();
  const ServerOptions& s = o->options;
  EXPECT_EQ(s.backend, "slurm");
  EXPECT_EQ(s.worker_bind, "tcp://10.0.0.1:7000");
  EXPECT_EQ(s.slurm.partition, "short");
  EXPECT_EQ(s.slurm.account, "geo");
  EXPECT_EQ(s.slurm.qos, "normal");
  EXPECT_EQ(s.slurm.extra_args, std::vector<std::string>{"--mem=4G"});
  EXPECT_DOUBLE_EQ(s.slurm.poll_interval_s, 2);
  EXPECT_EQ(s.slurm.max_jobs, 8);
  EXPECT_TRUE(s.slurm.use_sacct);
  EXPECT_TRUE(s.slurm.arrays);  // the default
  EXPECT_EQ(s.slurm.array_throttle, 5);
  auto per_job = withConfig(R"({"slurm": {"arrays": false}})");
  ASSERT_TRUE(per_job);
  EXPECT_FALSE(per_job->options.slurm.arrays);
  auto throttle = withConfig(R"({"slurm": {"array_throttle": 2.5}})");
  ASSERT_FALSE(throttle);
  EXPECT_NE(throttle.error().message.find("/slurm/array_throttle must be an integer in [0, 100000]"),
            std::string::npos)
      << throttle.error().message;
  // The command line wins over the file.
  auto local = withConfig(R"({"backend": "slurm"})", {"--backend", "local"});
  ASSERT_TRUE(local);
  EXPECT_EQ(local->options.backend, "local");
}

TEST_F(BackendOptions, BadConfigNamesTheField) {
  auto typo = withConfig(R"({"slurm": {"partiton": "short"}})");
  ASSERT_FALSE(typo);
  EXPECT_NE(typo.error().message.find("/slurm/partiton is not a known key"), std::string::npos)
      << typo.error().message;
  auto range = withConfig(R"({"slurm": {"poll_interval_s": 0}})");
  ASSERT_FALSE(range);
  EXPECT_NE(range.error().message.find("/slurm/poll_interval_s must be a number in [0.2, 600]"),
            std::string::npos)
      << range.error().message;
  auto backend = parseOptions({"runoutd", "--backend", "kubernetes"});
  ASSERT_FALSE(backend);
  EXPECT_NE(backend.error().message.find("--backend must be local, slurm or remote"), std::string::npos);
  auto missing = parseOptions({"runoutd", "--config", "/nonexistent/runoutd.json"});
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("cannot read"), std::string::npos);
}

}  // namespace
}  // namespace runout::runoutd
