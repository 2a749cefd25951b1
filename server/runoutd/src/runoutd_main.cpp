// runoutd: the job service. Parses the command line, opens the store, serves until SIGTERM/SIGINT.
#include <sys/stat.h>

#include <iostream>
#include <string>
#include <vector>

#include "server/runoutd/options.h"
#include "server/runoutd/server.h"

int main(int argc, char** argv) {
  // Files 0600 and folders 0700 (the database, job folders, logs; workers inherit it): a shared machine's
  // other users must not read other users' configs and results.
  ::umask(077);
  const std::vector<std::string> args(argv, argv + argc);
  auto parsed = runout::runoutd::parseOptions(args);
  if (!parsed) {
    std::cerr << "runoutd: " << parsed.error().message << "\n";
    return 2;
  }
  if (!parsed->help_text.empty()) {
    std::cout << parsed->help_text;
    return 0;
  }
  auto server = runout::runoutd::Server::create(parsed->options);
  if (!server) {
    std::cerr << "runoutd: " << server.error().describe() << "\n";
    return 1;
  }
  return (*server)->run();
}
