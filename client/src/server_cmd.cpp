// `runout server`: runs a local runoutd in the foreground on embedded defaults, by exec (the server's own
// signals, exit code and output are then the command's). runoutd is looked for next to this binary, then in
// the build tree's ../server/ and ../server/runoutd/, then on PATH.
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "client/commands.h"

namespace runout::client {

namespace {

namespace fs = std::filesystem;

std::string defaultDataDir() {
  if (const char* d = std::getenv("RUNOUT_DATA_DIR"); d != nullptr && *d != '\0') return d;
  if (const char* x = std::getenv("XDG_DATA_HOME"); x != nullptr && *x != '\0')
    return std::string(x) + "/runout";
  if (const char* h = std::getenv("HOME"); h != nullptr && *h != '\0')
    return std::string(h) + "/.local/share/runout";
  return "runout-data";
}

/// The runoutd binary to run: a path, or "runoutd" for a PATH search.
std::string findRunoutd() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path dir = self.parent_path();
    for (const fs::path& p : {dir / "runoutd", dir / ".." / "server" / "runoutd",
                              dir / ".." / "server" / "runoutd" / "runoutd"}) {
      if (fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0) return p.lexically_normal().string();
    }
  }
  return "runoutd";
}

}  // namespace

int cmdServer(const GlobalOptions& o, const ServerArgs& args) {
  const std::string bin = findRunoutd();
  const std::string data_dir = args.data_dir.empty() ? defaultDataDir() : args.data_dir;
  std::vector<std::string> argv_s{bin, "--bind", args.bind.empty() ? o.server : args.bind, "--data-dir",
                                  data_dir};
  if (!args.endpoint_file.empty()) {
    argv_s.push_back("--endpoint-file");
    argv_s.push_back(args.endpoint_file);
  }
  argv_s.insert(argv_s.end(), args.extra.begin(), args.extra.end());
  std::vector<char*> argv;
  for (std::string& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  if (!o.quiet && !o.json) {
    std::cerr << "runout server:";
    for (const std::string& a : argv_s) std::cerr << " " << a;
    std::cerr << "\n";
  }
  ::execvp(argv[0], argv.data());
  Error e;
  e.code = ErrorCode::kIo;
  e.message =
      "cannot run " + bin + ": " + std::strerror(errno) + " (build the runoutd target or put it on PATH)";
  return report(o, localFailure(ExitCode::kIo, "io", e));
}

}  // namespace runout::client
