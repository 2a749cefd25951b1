// The ZAP handler thread: see auth/zap_handler.h.
#include "zap_handler.h"

#include <sys/stat.h>

#include <iostream>
#include <zmq_addon.hpp>

namespace runout::runoutd {
namespace {

// The endpoint libzmq sends ZAP requests to (RFC 27).
constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";
// Refusals logged before the log goes quiet (the count is still kept and printed every 1,000).
constexpr std::uint64_t kLoggedRefusals = 50;

std::int64_t fileStamp(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return -1;
  return (static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec) ^
         (static_cast<std::int64_t>(st.st_size) << 1);
}

}  // namespace

Result<std::unique_ptr<ZapHandler>> ZapHandler::create(zmq::context_t& ctx, std::string users_path,
                                                       std::vector<std::string> worker_keys) {
  const std::int64_t stamp = fileStamp(users_path);
  auto table = users_path.empty() ? UsersTable::parse(R"({"schema": "runout.users/1", "users": []})")
                                  : UsersTable::load(users_path);
  if (!table) return table.error();
  std::unique_ptr<ZapHandler> h(new ZapHandler(ctx, std::move(users_path), std::move(*table)));
  h->worker_keys_.insert(worker_keys.begin(), worker_keys.end());
  h->file_stamp_ = stamp;
  try {
    h->socket_.set(zmq::sockopt::linger, 0);
    h->socket_.bind(kZapEndpoint);
  } catch (const zmq::error_t& e) {
    return Error{ErrorCode::kInternal, std::string("cannot bind the ZAP handler: ") + e.what(), ""};
  }
  h->thread_ = std::thread([raw = h.get()] { raw->loop(); });
  if (!h->users_path_.empty()) {
    std::cerr << "runoutd: CURVE authentication on; " << h->table_.size() << " key(s) from " << h->users_path_
              << std::endl;
  }
  if (!h->worker_keys_.empty()) {
    std::cerr << "runoutd: CURVE on the worker channel; " << h->worker_keys_.size() << " worker key(s)"
              << std::endl;
  }
  return h;
}

ZapHandler::ZapHandler(zmq::context_t& ctx, std::string users_path, UsersTable table)
    : users_path_(std::move(users_path)), table_(std::move(table)), socket_(ctx, zmq::socket_type::rep) {}

ZapHandler::~ZapHandler() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

std::optional<Role> ZapHandler::roleOf(const std::string& user) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return table_.roleOf(user);
}

void ZapHandler::maybeReload(bool forced) {
  if (users_path_.empty()) return;
  const std::int64_t stamp = fileStamp(users_path_);
  if (!forced && stamp == file_stamp_) return;
  file_stamp_ = stamp;
  auto table = UsersTable::load(users_path_);
  if (!table) {
    // Keeping the old table is the safe choice for a half-written file; an operator who wants to lock
    // everyone out writes an empty "users" list.
    std::cerr << "runoutd: users file not reloaded (keeping the previous " << table_.size()
              << " key(s)): " << table.error().describe() << std::endl;
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  table_ = std::move(*table);
  std::cerr << "runoutd: users file reloaded: " << table_.size() << " key(s)" << std::endl;
}

void ZapHandler::loop() {
  auto last_check = std::chrono::steady_clock::now();
  while (!stop_) {
    try {
      zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(200));
      const auto now = std::chrono::steady_clock::now();
      if (reload_requested_.exchange(false)) {
        maybeReload(true);
      } else if (now - last_check > std::chrono::seconds(1)) {
        last_check = now;
        maybeReload(false);
      }
      if (!(item.revents & ZMQ_POLLIN)) continue;
      std::vector<zmq::message_t> request;
      if (!zmq::recv_multipart(socket_, std::back_inserter(request), zmq::recv_flags::dontwait)) continue;
      answer(request);
    } catch (const std::exception& e) {
      // Never leave the loop on an error: with no handler bound, CURVE would accept any key.
      std::cerr << "runoutd: ZAP handler error (going on): " << e.what() << std::endl;
    }
  }
}

void ZapHandler::answer(std::vector<zmq::message_t>& request) {
  // Request (RFC 27): version, request id, domain, address, routing id, mechanism, credentials...
  const std::string version = request.size() > 0 ? request[0].to_string() : "";
  const std::string request_id = request.size() > 1 ? request[1].to_string() : "";
  const std::string domain = request.size() > 2 ? request[2].to_string() : "";
  const std::string address = request.size() > 3 ? request[3].to_string() : "";
  const std::string mechanism = request.size() > 5 ? request[5].to_string() : "";
  std::string status = "400", text = "refused", user;
  std::string client_key;
  if (version == "1.0" && mechanism == "CURVE" && request.size() == 7 && request[6].size() == 32) {
    char z85[41] = {};
    zmq_z85_encode(z85, static_cast<const std::uint8_t*>(request[6].data()), 32);
    client_key = z85;
    std::lock_guard<std::mutex> lock(mutex_);
    if (domain == kWorkerZapDomain) {
      if (worker_keys_.count(client_key) != 0) {
        status = "200";
        text = "OK";
        user = "worker:" + client_key.substr(0, 8);
      } else {
        text = "unknown worker key";
      }
    } else if (const UserEntry* e = table_.byKey(client_key)) {
      status = "200";
      text = "OK";
      user = e->name;
    } else {
      text = "unknown client key";
    }
  } else if (version == "1.0" && mechanism == "NULL") {
    // Only plain sockets of this context get here (the worker socket, when libzmq asks at all); a
    // client cannot: the client socket is CURVE whenever this handler runs.
    status = "200";
    text = "OK";
  } else {
    text = "mechanism " + mechanism + " is not accepted";
  }
  if (status != "200") {
    const std::uint64_t n = ++refused_;
    if (logged_ < kLoggedRefusals || n % 1000 == 0) {
      ++logged_;
      std::cerr << "runoutd: refused a connection from " << address << " (" << text
                << (client_key.empty() ? "" : " " + client_key) << "; " << n << " refused so far)"
                << std::endl;
    }
  }
  // Reply: version, request id, status code, status text, user id, metadata.
  socket_.send(zmq::buffer(std::string("1.0")), zmq::send_flags::sndmore);
  socket_.send(zmq::buffer(request_id), zmq::send_flags::sndmore);
  socket_.send(zmq::buffer(status), zmq::send_flags::sndmore);
  socket_.send(zmq::buffer(text), zmq::send_flags::sndmore);
  socket_.send(zmq::buffer(user), zmq::send_flags::sndmore);
  socket_.send(zmq::message_t(), zmq::send_flags::none);
}

}  // namespace runout::runoutd
