// The data directory before the store opens (docs/server.md "Store safety"): private permissions, and a
// refusal to start a fresh store over job folders whose database is gone. A new, empty database there
// would count job ids from 1 again and overwrite runs/j-00000001 and its neighbours; so only an explicit
// `--init` does that, after moving the old folders aside. The alternative, rebuilding the database from
// the folders, was rejected: the folders do not hold the owners, idempotency keys or states.
#include <sys/stat.h>

#include <iostream>

#include "server/store/job_store.h"
#include "server_impl.h"

namespace runout::runoutd {

namespace fs = std::filesystem;

Result<bool> prepareDataDir(const ServerOptions& options) {
  const fs::path dir(options.data_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Error{ErrorCode::kIo, "cannot create " + dir.string() + ": " + ec.message(), ""};
  struct stat st {};
  if (::stat(dir.c_str(), &st) == 0 && (st.st_mode & 077) != 0) {
    // Job folders hold other users' configs and results: nobody but the server reads them.
    if (::chmod(dir.c_str(), 0700) != 0) {
      return Error{ErrorCode::kIo, "cannot make " + dir.string() + " private (chmod 700)", ""};
    }
    std::cerr << "runoutd: " << dir.string() << " was readable by others; now mode 700" << std::endl;
  }
  const fs::path db = dir / std::string(store::kDatabaseFileName);
  const fs::path runs = dir / "runs";
  std::size_t folders = 0;
  for (const auto& entry : fs::directory_iterator(runs, ec)) {
    (void)entry;
    ++folders;
  }
  const bool db_missing = !fs::exists(db, ec) || fs::file_size(db, ec) == 0;
  if (!db_missing || folders == 0) return true;
  if (!options.init) {
    return Error{ErrorCode::kConflict,
                 "the job database " + db.string() + " is missing or empty, but " + runs.string() +
                     " holds " + std::to_string(folders) +
                     " job folder(s): refusing to start a new store that would reuse their ids. Restore "
                     "the database, or start once with --init to begin a new store (the folders are moved "
                     "to runs.before-init-<time>)",
                 ""};
  }
  const fs::path aside = dir / ("runs.before-init-" + std::to_string(unixMs()));
  fs::rename(runs, aside, ec);
  if (ec) return Error{ErrorCode::kIo, "cannot move " + runs.string() + " aside: " + ec.message(), ""};
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(dir / (db.filename().string() + suffix), ec);
  std::cerr << "runoutd: --init: a new store; the " << folders << " old job folder(s) are in "
            << aside.string() << std::endl;
  return true;
}

}  // namespace runout::runoutd
