// libFuzzer harness: the column config decoder and validator (proto/src/column_config.cpp). An input is
// the JSON text of a config; the seeds in corpus/column_config/ are examples/*.json and the tests'
// configs. Invariants, beyond "no crash, no sanitizer report":
//   - a refused config gets an input error with a message and a JSON-pointer path (never internal);
//   - an accepted config's canonical form (encodeColumnConfig, what the store keeps and the worker
//     decodes) is accepted again and is a fixed point: a config that passes once and fails on the
//     second decode would be a job the worker cannot run.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "proto/column_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace proto = runout::proto;
  using runout::fuzz::fail;
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto config = proto::decodeColumnConfig(text);
  if (!config) {
    runout::fuzz::checkInputError(config.error(), "decodeColumnConfig");
    return 0;
  }
  const std::string canonical = proto::encodeColumnConfig(*config);
  auto again = proto::decodeColumnConfig(canonical);
  if (!again)
    fail("an accepted config's canonical form is refused", again.error().describe() + "\n  " + canonical);
  const std::string twice = proto::encodeColumnConfig(*again);
  if (twice != canonical) fail("canonical config is not a fixed point", canonical + "\n  " + twice);
  return 0;
}
