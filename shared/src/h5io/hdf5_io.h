// Private to shared/h5io: typed attribute and dataset reads and writes over the handles of
// hdf5_handles.h. Every call is checked; the first failure latches in the Sink and later calls do nothing.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hdf5_handles.h"

namespace runout::h5io::detail {

/// File and memory types of the element types the format uses.
template <class T>
struct H5Type;
template <>
struct H5Type<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
  static constexpr H5T_class_t kClass = H5T_FLOAT;
};
template <>
struct H5Type<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
  static constexpr H5T_class_t kClass = H5T_INTEGER;
};
template <>
struct H5Type<std::uint64_t> {
  static hid_t mem() { return H5T_NATIVE_UINT64; }
  static hid_t file() { return H5T_STD_U64LE; }
  static constexpr H5T_class_t kClass = H5T_INTEGER;
};
template <>
struct H5Type<std::uint8_t> {
  static hid_t mem() { return H5T_NATIVE_UINT8; }
  static hid_t file() { return H5T_STD_U8LE; }
  static constexpr H5T_class_t kClass = H5T_INTEGER;
};

// --- writing ----------------------------------------------------------------------------------------

/// Create the group `name` under `parent` (`path` is its full path, for messages).
Hid createGroup(Sink& sink, hid_t parent, const std::string& name, const std::string& path);

/// A scalar attribute: variable-length UTF-8 string, float64, int64, uint64 or uint8.
void writeAttr(Sink& sink, hid_t obj, const std::string& name, const std::string& value);
void writeAttr(Sink& sink, hid_t obj, const std::string& name, const char* value);
template <class T>
void writeAttr(Sink& sink, hid_t obj, const std::string& name, T value);

/// Dataset `name` of shape `dims` (data.size() must be their product). `compress`: chunked (rows of at
/// most ~1 MiB) with shuffle and deflate level 4 when the data is not empty. `unit`: the "unit" string
/// attribute ("m", "kg", "1" for dimensionless), none when null.
template <class T>
void writeDataset(Sink& sink, hid_t parent, const std::string& name, const std::vector<T>& data,
                  const std::vector<hsize_t>& dims, bool compress, const char* unit);

// --- reading ----------------------------------------------------------------------------------------

/// Whether `parent` has a direct child link `name`.
bool hasChild(hid_t parent, const std::string& name);
bool hasAttr(hid_t obj, const std::string& name);

/// Open group `name` under `parent`; a missing group fails with "missing group <path>".
Hid openGroup(Sink& sink, hid_t parent, const std::string& name, const std::string& path);

std::string readAttrString(Sink& sink, hid_t obj, const std::string& name, const std::string& path);
template <class T>
T readAttr(Sink& sink, hid_t obj, const std::string& name, const std::string& path);

/// Dataset `name` of rank `rank` whose trailing dimension is `cols` (rank 2) and whose leading dimension
/// is `rows` (< 0: any). The element class must match T (float for double, integer otherwise); values are
/// converted to T. Returns the data flat; `*rows_out` gets the leading dimension when not null.
template <class T>
std::vector<T> readDataset(Sink& sink, hid_t parent, const std::string& name, const std::string& path,
                           int rank, hsize_t cols, long long rows, hsize_t* rows_out = nullptr);

}  // namespace runout::h5io::detail
