// runoutd's store safety, end to end: a deleted or emptied database where job folders exist refuses to
// start (an explicit --init starts a new store), the data directory and its files are private, fetch
// refuses a planted symlink, and a full disk (a small tmpfs) fails the affected jobs cleanly, leaves
// nothing RUNNING and lets the queue resume by itself once space returns.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/stat.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include "test_server_harness.h"

namespace runout::testing {
namespace {

namespace fs = std::filesystem;

unsigned modeOf(const fs::path& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return 0xffff;
  return st.st_mode & 0777;
}

std::string runOneJob(const std::string& data_dir, std::uint64_t seed) {
  ServerProcess server(data_dir, {"--jobs", "1"});
  zmq::context_t ctx;
  TestClient alice(ctx, server.endpoint(), "alice");
  const std::string id = alice.submit(tinySphere(seed), "k" + std::to_string(seed));
  EXPECT_EQ(alice.waitTerminal({id}, 60s)[id]["state"], "COMPLETED");
  return id;
}

TEST(RunoutdStore, DeletedOrEmptiedDatabaseRefusesToStartWithoutInit) {
  TempDir dir;
  const std::string data = dir.path() + "/data";
  const std::string first = runOneJob(data, 1);
  ASSERT_EQ(first, "j-00000001");
  const std::string first_config = readFile(data + "/runs/j-00000001/config.json");
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(data + "/runout.sqlite" + suffix);

  auto [code, err] = runToExit({"--bind", "tcp://127.0.0.1:0", "--data-dir", data});
  EXPECT_EQ(code, 1) << err;
  EXPECT_NE(err.find("--init"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(data + "/runout.sqlite"));  // nothing was created
  // An emptied (truncated) database is the same.
  std::ofstream(data + "/runout.sqlite").close();
  auto [code0, err0] = runToExit({"--bind", "tcp://127.0.0.1:0", "--data-dir", data});
  EXPECT_EQ(code0, 1) << err0;

  // --init: a new store; the old folders are kept aside and not overwritten by the new j-00000001.
  {
    ServerProcess server(data, {"--jobs", "1", "--init"});
    zmq::context_t ctx;
    TestClient alice(ctx, server.endpoint(), "alice");
    const std::string id = alice.submit(tinySphere(2), "k2");
    EXPECT_EQ(id, "j-00000001");
    EXPECT_EQ(alice.waitTerminal({id}, 60s)[id]["state"], "COMPLETED");
  }
  std::vector<fs::path> aside;
  for (const auto& e : fs::directory_iterator(data)) {
    if (e.path().filename().string().rfind("runs.before-init-", 0) == 0) aside.push_back(e.path());
  }
  ASSERT_EQ(aside.size(), 1u);
  EXPECT_EQ(readFile((aside[0] / "j-00000001" / "config.json").string()), first_config);
  // A later start without --init is fine again (the database exists).
  ServerProcess again(data, {"--jobs", "0"});
}

TEST(RunoutdStore, DataDirectoryAndFilesArePrivate) {
  TempDir dir;
  const std::string data = dir.path() + "/data";
  fs::create_directories(data);
  ::chmod(data.c_str(), 0755);  // an old deployment's mode: tightened at start
  const std::string id = runOneJob(data, 3);
  EXPECT_EQ(modeOf(data), 0700u);
  EXPECT_EQ(modeOf(data + "/runout.sqlite"), 0600u);
  EXPECT_EQ(modeOf(data + "/runs"), 0700u);
  const fs::path run = fs::path(data) / "runs" / id;
  EXPECT_EQ(modeOf(run), 0700u);
  int files = 0;
  for (const auto& e : fs::directory_iterator(run)) {
    EXPECT_EQ(modeOf(e.path()), 0600u) << e.path();
    ++files;
  }
  EXPECT_GE(files, 4);  // config, summary, grains, manifest, worker.log
}

TEST(RunoutdStore, FetchRefusesAPlantedSymlink) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "1"});
  zmq::context_t ctx;
  TestClient alice(ctx, server.endpoint(), "alice");
  const std::string id = alice.submit(tinySphere(4), "k4");
  ASSERT_EQ(alice.waitTerminal({id}, 60s)[id]["state"], "COMPLETED");
  const fs::path run = fs::path(dir.path()) / "runs" / id;
  // A planted link under a new name and in place of a real result file.
  fs::create_symlink("/etc/passwd", run / "passwd.csv");
  fs::remove(run / "grains.csv");
  fs::create_symlink("/etc/passwd", run / "grains.csv");
  for (const char* name : {"passwd.csv", "grains.csv"}) {
    json r = alice.request({{"type", "fetch"}, {"job_id", id}, {"file", name}});
    EXPECT_FALSE(r["ok"]) << r.dump();
    EXPECT_EQ(r["error"]["code"], "not_found") << r.dump();
    EXPECT_EQ(r.value("__binary", std::string()).find("root:"), std::string::npos);
  }
  json result = alice.request({{"type", "result"}, {"job_id", id}});
  ASSERT_TRUE(result["ok"]) << result.dump();
  for (const auto& f : result["files"]) {
    EXPECT_NE(f["name"], "passwd.csv");
    EXPECT_NE(f["name"], "grains.csv");
  }
  EXPECT_TRUE(alice.request({{"type", "fetch"}, {"job_id", id}, {"file", "summary.json"}})["ok"]);
}

/// A tmpfs of `size` mounted on `path` for the test's lifetime; mounted() is false where mount is not
/// permitted (not root, no CAP_SYS_ADMIN, a container without it).
class SmallTmpfs {
 public:
  SmallTmpfs(const std::string& path, const std::string& size) : path_(path) {
    fs::create_directories(path);
    mounted_ = ::mount("tmpfs", path.c_str(), "tmpfs", 0, ("size=" + size + ",mode=0700").c_str()) == 0;
    if (!mounted_) error_ = std::strerror(errno);
  }
  ~SmallTmpfs() {
    if (mounted_) ::umount2(path_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  const std::string& error() const { return error_; }

 private:
  std::string path_;
  bool mounted_ = false;
  std::string error_;
};

/// Writes zeros into `path` until the file system is full; returns the bytes written.
std::uint64_t fillDisk(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0) return 0;
  std::vector<char> block(64 << 10, 0);
  std::uint64_t total = 0;
  for (;;) {
    const ssize_t n = ::write(fd, block.data(), block.size());
    if (n <= 0) break;
    total += static_cast<std::uint64_t>(n);
  }
  // The last partial blocks: small writes until even one byte does not fit.
  while (::write(fd, block.data(), 512) > 0) total += 512;
  while (::write(fd, block.data(), 1) > 0) total += 1;
  ::close(fd);
  return total;
}

TEST(RunoutdStore, DiskFullFailsJobsCleanlyAndTheQueueResumesByItself) {
  TempDir dir;
  const std::string mnt = dir.path() + "/small";
  SmallTmpfs tmpfs(mnt, "24m");
  if (!tmpfs.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (" << tmpfs.error() << "); needs root";
  const std::string data = mnt + "/data";
  ServerProcess server(data, {"--jobs", "1", "--progress-interval-s", "0.2"}, dir.path() + "/runoutd.log");
  zmq::context_t ctx;
  TestClient alice(ctx, server.endpoint(), "alice");
  // One job runs while the disk fills; five wait in the queue.
  json running = tinySphere(100, 60.0);
  running["stop_hold_s"] = 10.0;
  const std::string first = alice.submit(running, "run");
  std::vector<std::string> queued;
  for (int i = 0; i < 5; ++i) queued.push_back(alice.submit(tinySphere(200 + i), "q" + std::to_string(i)));
  for (int i = 0; i < 100; ++i) {
    if (alice.request({{"type", "status"}, {"job_id", first}})["job"]["state"] == "RUNNING") break;
    std::this_thread::sleep_for(50ms);
  }
  const std::string filler = mnt + "/filler";
  ASSERT_GT(fillDisk(filler), 0u);
  // The running job's worker dies now: its end meets a full disk (even a cancel could not be recorded).
  const auto workers = server.workerPids();
  ASSERT_EQ(workers.size(), 1u);
  ::kill(workers[0], SIGKILL);
  std::this_thread::sleep_for(4s);
  // While full: nothing is RUNNING without a worker, and no queued job was started.
  json list = alice.request({{"type", "list"}, {"limit", 100}});
  ASSERT_TRUE(list["ok"]) << list.dump();
  int running_now = 0;
  for (const auto& j : list["jobs"]) running_now += j["state"] == "RUNNING" ? 1 : 0;
  EXPECT_LE(running_now, static_cast<int>(server.workerPids().size())) << list.dump();
  for (const auto& j : list["jobs"]) {
    if (j["job_id"] != first) {
      EXPECT_EQ(j["state"], "PENDING") << j.dump();
    }
  }

  // Space returns; nothing else happens (no new request that would wake the queue): the queue resumes.
  fs::remove(filler);
  std::map<std::string, json> end;
  const auto deadline = Clock::now() + 120s;
  std::vector<std::string> all = queued;
  all.push_back(first);
  while (Clock::now() < deadline) {
    end.clear();
    for (const auto& id : all) {
      json job = alice.request({{"type", "status"}, {"job_id", id}})["job"];
      const std::string state = job.value("state", "");
      if (state == "COMPLETED" || state == "FAILED" || state == "CANCELLED") end[id] = job;
    }
    if (end.size() == all.size()) break;
    std::this_thread::sleep_for(500ms);
  }
  const std::string log = readFile(dir.path() + "/runoutd.log");
  ASSERT_EQ(end.size(), all.size()) << log;
  // The killed job is FAILED with its reason (recorded once the store could write again).
  EXPECT_EQ(end[first]["state"], "FAILED") << end[first].dump();
  EXPECT_NE(end[first].value("error", std::string()).find("signal 9"), std::string::npos)
      << end[first].dump();
  // The queue was not burnt on the full disk: its jobs waited, then ran once space returned.
  for (const auto& id : queued) {
    EXPECT_EQ(end[id]["state"], "COMPLETED") << end[id].dump() << "\n" << log;
  }
  EXPECT_NE(log.find("is nearly full"), std::string::npos) << log;
  EXPECT_NE(log.find("has room again"), std::string::npos) << log;
  EXPECT_TRUE(server.workerPids().empty());
}

}  // namespace
}  // namespace runout::testing
