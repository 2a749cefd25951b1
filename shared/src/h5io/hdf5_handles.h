// Private to shared/h5io: small RAII handles over the HDF5 C API and an error sink that turns a failed
// call into an Error carrying the library's own message.
//
// Why the C API and not the official C++ one (libhdf5-cpp): the C++ API reports errors by exceptions,
// which this project keeps out of its interfaces (errors are values, STYLE.md), and its objects hide which
// call failed. Ten lines of handle class give the same safety with every call checked in place.
#pragma once

#include <hdf5.h>

#include <optional>
#include <string>

#include "shared/base/status.h"

namespace runout::h5io::detail {

/// An owned HDF5 identifier, closed with its own close function (H5Fclose, H5Gclose, ...).
class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid() = default;
  Hid(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  Hid(Hid&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      close();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  ~Hid() { close(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  /// Close now; returns the close function's status (0 when there was nothing to close).
  herr_t close() {
    herr_t r = 0;
    if (id_ >= 0 && closer_) r = closer_(id_);
    id_ = H5I_INVALID_HID;
    return r;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

/// Turns off HDF5's printing of its error stack for the scope (restored after): failures are reported
/// as values, with the stack's text in the message.
class QuietErrors {
 public:
  QuietErrors();
  ~QuietErrors();
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

/// The descriptions on the current HDF5 error stack, innermost last ("...; unable to open file"), then
/// clears it. Empty when the stack is empty.
std::string takeErrorStack();

/// The first failure of a sequence of calls. After a failure, ok() is false and callers skip their work.
class Sink {
 public:
  bool ok() const { return !error_; }
  const Error& error() const { return *error_; }
  /// Records a failed HDF5 call: `what` says which object ("create dataset /series/t").
  void fail(const std::string& what, ErrorCode code = ErrorCode::kIo);
  /// Records an error that is not a library failure (a wrong shape, a missing attribute).
  void failPlain(const std::string& what, ErrorCode code = ErrorCode::kInvalidArgument);
  /// Checks the status of a call that returns herr_t; true when it succeeded.
  bool check(herr_t status, const std::string& what) {
    if (status < 0) fail(what);
    return status >= 0;
  }

 private:
  std::optional<Error> error_;
};

}  // namespace runout::h5io::detail
