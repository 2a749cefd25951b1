// libFuzzer harness: the wire decoders of proto/ (envelope, request and reply bodies). An input is one
// multipart message, its frames separated by fuzz_support.h's kFrameSeparator; the seeds in
// corpus/request_decoder/ are PROTOCOL.md's requests. Invariants, beyond "no crash, no sanitizer report":
//   - every decode error is an input error with a message and a JSON-pointer path (never internal);
//   - a decoded request re-encodes (encodeRequestFrames) to frames that decode again to the same JSON:
//     the server stores and the worker re-reads the canonical form, so a request that decodes once but
//     not twice would be a job that cannot run;
//   - replies: one normalisation (decode, encode) reaches a fixed point.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "proto/envelope.h"
#include "proto/messages.h"

namespace {

using runout::fuzz::checkInputError;
using runout::fuzz::fail;
namespace proto = runout::proto;

void checkRequest(const proto::Frames& frames) {
  auto request = proto::decodeRequestFrames(frames);
  if (!request) {
    checkInputError(request.error(), "decodeRequestFrames");
    // What the handler does with an undecodable request: find its id for the error reply.
    if (auto envelope = proto::decodeEnvelope(frames)) (void)proto::peekRequestId(envelope->body);
    return;
  }
  const proto::Json first = proto::encodeRequest(*request);
  auto again = proto::decodeRequestFrames(proto::encodeRequestFrames(*request));
  if (!again)
    fail("a decoded request's canonical form does not decode",
         again.error().describe() + "\n  " + first.dump());
  if (again->type() != request->type()) fail("request type changed in a round trip", first.dump());
  const proto::Json second = proto::encodeRequest(*again);
  if (second != first) fail("request round trip is not a fixed point", first.dump() + "\n  " + second.dump());
}

void checkReply(const proto::Frames& frames) {
  auto reply = proto::decodeReplyFrames(frames);
  if (!reply)
    return;  // the client's decoder: its errors are not shown to other users, only the shape matters
  const proto::Frames once = proto::encodeReplyFrames(*reply);
  auto normalised = proto::decodeReplyFrames(once);
  if (!normalised) fail("an encoded reply does not decode", normalised.error().describe());
  if (proto::encodeReplyFrames(*normalised) != once)
    fail("reply round trip is not a fixed point", once.at(1));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const proto::Frames frames = runout::fuzz::splitFrames(data, size);
  checkRequest(frames);
  checkReply(frames);
  // The size limit, reachable with small inputs: a 64-byte limit must refuse, never crash.
  if (auto small = proto::decodeEnvelope(frames, 64); !small)
    checkInputError(small.error(), "decodeEnvelope/64");
  return 0;
}
