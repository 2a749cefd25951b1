// runoutd's authentication glue (server_impl.h): CURVE and ZAP on the client socket, the user each client
// message is served as, and the check of every worker message. The rules are in docs/server.md
// ("Authentication", "The worker channel"); the pure parts are authorize.h, users_file.h, worker_auth.h.
#include <iostream>

#include "proto/key_file.h"
#include "server/runoutd/authorize.h"
#include "server/runoutd/worker_auth.h"
#include "server_impl.h"
#include "shared/base/hex.h"

namespace runout::runoutd {

namespace fs = std::filesystem;

namespace {

// Worker messages dropped before the log goes quiet (then every 1,000th is logged, with the count).
constexpr std::uint64_t kLoggedDrops = 50;

/// The server's CURVE keypair from DATA_DIR/server_key.json, made (with server.pub) on the first start.
Result<proto::KeyFile> serverKeyPair(const std::string& data_dir) {
  const std::string key_path = (fs::path(data_dir) / "server_key.json").string();
  const std::string pub_path = (fs::path(data_dir) / "server.pub").string();
  std::error_code ec;
  proto::KeyFile key;
  if (fs::exists(fs::symlink_status(key_path, ec))) {
    auto read = proto::readKeyFile(key_path, proto::KeyNeed::kSecret);
    if (!read) return read.error();
    char derived[41] = {};
    if (zmq_curve_public(derived, read->secret_key->c_str()) != 0 || read->public_key != derived) {
      return Error{ErrorCode::kInvalidArgument,
                   key_path + ": public_key does not belong to secret_key (a damaged key file?)",
                   "/public_key"};
    }
    key = *read;
  } else {
    char pub[41] = {}, sec[41] = {};
    if (zmq_curve_keypair(pub, sec) != 0) {
      return Error{ErrorCode::kInternal, "zmq_curve_keypair failed: libzmq was built without CURVE", ""};
    }
    key = proto::KeyFile{pub, std::string(sec)};
    if (auto w = proto::writeKeyFile(key_path, key, /*overwrite=*/false); !w) return w.error();
    std::cerr << "runoutd: made the server keypair " << key_path << std::endl;
  }
  // server.pub is what the admin hands to users; rewrite it when absent or different.
  auto pub = proto::readKeyFile(pub_path, proto::KeyNeed::kPublicOnly);
  if (!pub || pub->public_key != key.public_key) {
    if (auto w = proto::writeKeyFile(pub_path, proto::KeyFile{key.public_key, std::nullopt}, true); !w) {
      return w.error();
    }
  }
  return key;
}

}  // namespace

Result<bool> ServerImpl::setUpClientAuth() {
  // Remote workers with listed keys authenticate by CURVE on the worker channel, with the same server
  // keypair and the same ZAP handler (its worker domain) as clients.
  const bool worker_curve = options_.backend == "remote" && !options_.remote.worker_keys.empty();
  if (options_.users_file.empty()) {
    if (isLocalOnlyEndpoint(options_.bind)) {
      std::cerr << "runoutd: no --users file: no authentication, every request's user is trusted; "
                   "serving this machine only ("
                << options_.bind << ")" << std::endl;
    } else {
      std::cerr << "runoutd: WARNING: --insecure: " << options_.bind
                << " is reachable from other machines and every request's user is trusted" << std::endl;
    }
    if (!worker_curve) return true;
  }
  auto key = serverKeyPair(options_.data_dir);
  if (!key) return key.error();
  // The ZAP handler binds first: a CURVE socket without a handler accepts every key.
  auto zap = ZapHandler::create(ctx_, options_.users_file,
                                worker_curve ? options_.remote.worker_keys : std::vector<std::string>{});
  if (!zap) return zap.error();
  zap_ = std::move(*zap);
  if (!options_.users_file.empty()) {
    clients_.set(zmq::sockopt::zap_domain, kZapDomain);
    clients_.set(zmq::sockopt::curve_server, 1);
    clients_.set(zmq::sockopt::curve_secretkey, *key->secret_key);
  }
  if (worker_curve) {
    workers_.set(zmq::sockopt::zap_domain, kWorkerZapDomain);
    workers_.set(zmq::sockopt::curve_server, 1);
    workers_.set(zmq::sockopt::curve_secretkey, *key->secret_key);
  }
  std::cerr << "runoutd: server public key " << key->public_key << " (in "
            << (fs::path(options_.data_dir) / "server.pub").string() << ")" << std::endl;
  return true;
}

HandlerOutcome ServerImpl::handleClient(const zmq::message_t& last_part, const proto::Frames& frames,
                                        std::size_t reply_room_bytes) {
  if (!zap_ || options_.users_file.empty())
    return handleAs(*handler_, frames, std::nullopt, reply_room_bytes);
  // "User-Id" is the ZAP handler's user id for this connection (zmq_msg_gets; RFC 27). Every message of
  // a CURVE connection has it; a message without it cannot be attributed and is refused.
  const char* user = zmq_msg_gets(last_part.handle(), "User-Id");
  Caller caller;
  if (user != nullptr && *user != '\0') {
    caller.user = user;
    caller.role = zap_->roleOf(caller.user);
  }
  return handleAs(*handler_, frames, caller, reply_room_bytes);
}

void ServerImpl::dropWorkerMessage(const std::string& peer, const WorkerMessage& msg, const char* why) {
  ++worker_drops_;
  if (worker_drops_ <= kLoggedDrops || worker_drops_ % 1000 == 0) {
    const std::string hex = toHex(std::string_view(peer).substr(0, 8));
    std::cerr << "runoutd: dropped a worker message for " << msg.job_id << "/" << msg.attempt << " from peer "
              << hex << ": " << why << " (" << worker_drops_ << " dropped so far)" << std::endl;
  }
}

bool ServerImpl::acceptWorkerPeer(Attempt& w, const std::string& peer, const WorkerMessage& msg) {
  if (!secretsEqual(msg.token, w.secret)) {
    dropWorkerMessage(peer, msg, "wrong token");
    return false;
  }
  // A remote attempt's messages must come from its worker's current connection (the backend follows the
  // worker across reconnects by its session secret); an attempt the backend no longer holds has none.
  if (const auto bound = backend_->channelPeer(w.identity)) {
    if (*bound != peer) {
      dropWorkerMessage(peer, msg,
                        bound->empty() ? "the attempt is no longer held by a remote worker"
                                       : "not the connection of this attempt's remote worker");
      return false;
    }
    w.peer = peer;
    return true;
  }
  // The first connection that proves the token is the worker; later messages must come from it (a
  // token that leaked after the fact still cannot be used from a second connection).
  if (w.peer.empty()) {
    w.peer = peer;
  } else if (w.peer != peer) {
    dropWorkerMessage(peer, msg, "not the connection of this job's worker");
    return false;
  }
  return true;
}

}  // namespace runout::runoutd
