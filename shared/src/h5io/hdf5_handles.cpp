#include "hdf5_handles.h"

namespace runout::h5io::detail {

QuietErrors::QuietErrors() {
  H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

QuietErrors::~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

namespace {
herr_t collect(unsigned n, const H5E_error2_t* e, void* out) {
  auto* text = static_cast<std::string*>(out);
  if (n > 0) *text += "; ";
  *text += e->desc ? e->desc : "?";
  return 0;
}
}  // namespace

std::string takeErrorStack() {
  std::string text;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect, &text);
  H5Eclear2(H5E_DEFAULT);
  return text;
}

void Sink::fail(const std::string& what, ErrorCode code) {
  const std::string stack = takeErrorStack();
  if (error_) return;
  error_ = Error{code, "HDF5: " + what + (stack.empty() ? "" : " (" + stack + ")"), ""};
}

void Sink::failPlain(const std::string& what, ErrorCode code) {
  if (error_) return;
  error_ = Error{code, what, ""};
}

}  // namespace runout::h5io::detail
