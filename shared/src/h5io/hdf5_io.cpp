#include "hdf5_io.h"

#include <algorithm>
#include <cstdlib>

namespace runout::h5io::detail {

namespace {

constexpr std::size_t kChunkBytes = std::size_t{1} << 20;  // HDF5's default chunk cache per dataset
constexpr unsigned kDeflateLevel = 4;

Hid stringType(Sink& sink) {
  Hid t(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!t.valid()) {
    sink.fail("copy the string type");
    return t;
  }
  sink.check(H5Tset_size(t.get(), H5T_VARIABLE), "set the string size");
  sink.check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "set the string character set");
  return t;
}

Hid scalarSpace(Sink& sink) {
  Hid s(H5Screate(H5S_SCALAR), H5Sclose);
  if (!s.valid()) sink.fail("create a scalar dataspace");
  return s;
}

}  // namespace

Hid createGroup(Sink& sink, hid_t parent, const std::string& name, const std::string& path) {
  if (!sink.ok()) return {};
  Hid g(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g.valid()) sink.fail("create group " + path);
  return g;
}

void writeAttr(Sink& sink, hid_t obj, const std::string& name, const std::string& value) {
  if (!sink.ok()) return;
  Hid type = stringType(sink);
  Hid space = scalarSpace(sink);
  if (!sink.ok()) return;
  Hid a(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) return sink.fail("create attribute " + name);
  const char* p = value.c_str();
  sink.check(H5Awrite(a.get(), type.get(), &p), "write attribute " + name);
  sink.check(a.close(), "close attribute " + name);
}

void writeAttr(Sink& sink, hid_t obj, const std::string& name, const char* value) {
  writeAttr(sink, obj, name, std::string(value));
}

template <class T>
void writeAttr(Sink& sink, hid_t obj, const std::string& name, T value) {
  if (!sink.ok()) return;
  Hid space = scalarSpace(sink);
  if (!sink.ok()) return;
  Hid a(H5Acreate2(obj, name.c_str(), H5Type<T>::file(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) return sink.fail("create attribute " + name);
  sink.check(H5Awrite(a.get(), H5Type<T>::mem(), &value), "write attribute " + name);
  sink.check(a.close(), "close attribute " + name);
}

template <class T>
void writeDataset(Sink& sink, hid_t parent, const std::string& name, const std::vector<T>& data,
                  const std::vector<hsize_t>& dims, bool compress, const char* unit) {
  if (!sink.ok()) return;
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  if (total != data.size()) {
    return sink.failPlain("dataset " + name + ": " + std::to_string(data.size()) + " values for " +
                              std::to_string(total) + " elements",
                          ErrorCode::kInternal);
  }
  Hid space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  if (!space.valid()) return sink.fail("create the dataspace of " + name);
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (!dcpl.valid()) return sink.fail("create the creation properties of " + name);
  if (compress && total > 0 && H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
    std::vector<hsize_t> chunk = dims;
    hsize_t row_bytes = sizeof(T);
    for (std::size_t k = 1; k < dims.size(); ++k) row_bytes *= dims[k];
    chunk[0] = std::clamp<hsize_t>(kChunkBytes / std::max<hsize_t>(row_bytes, 1), 1, dims[0]);
    if (!sink.check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()),
                    "chunk " + name) ||
        !sink.check(H5Pset_shuffle(dcpl.get()), "shuffle filter of " + name) ||
        !sink.check(H5Pset_deflate(dcpl.get(), kDeflateLevel), "deflate filter of " + name)) {
      return;
    }
  }
  Hid d(
      H5Dcreate2(parent, name.c_str(), H5Type<T>::file(), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
      H5Dclose);
  if (!d.valid()) return sink.fail("create dataset " + name);
  if (total > 0) {
    if (!sink.check(H5Dwrite(d.get(), H5Type<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()),
                    "write dataset " + name)) {
      return;
    }
  }
  if (unit) writeAttr(sink, d.get(), "unit", unit);
  sink.check(d.close(), "close dataset " + name);
}

template void writeAttr<double>(Sink&, hid_t, const std::string&, double);
template void writeAttr<std::int64_t>(Sink&, hid_t, const std::string&, std::int64_t);
template void writeAttr<std::uint64_t>(Sink&, hid_t, const std::string&, std::uint64_t);
template void writeAttr<std::uint8_t>(Sink&, hid_t, const std::string&, std::uint8_t);
template void writeDataset<double>(Sink&, hid_t, const std::string&, const std::vector<double>&,
                                   const std::vector<hsize_t>&, bool, const char*);
template void writeDataset<std::int64_t>(Sink&, hid_t, const std::string&, const std::vector<std::int64_t>&,
                                         const std::vector<hsize_t>&, bool, const char*);
template void writeDataset<std::uint8_t>(Sink&, hid_t, const std::string&, const std::vector<std::uint8_t>&,
                                         const std::vector<hsize_t>&, bool, const char*);

// --- reading ----------------------------------------------------------------------------------------

bool hasChild(hid_t parent, const std::string& name) {
  const htri_t r = H5Lexists(parent, name.c_str(), H5P_DEFAULT);
  if (r < 0) takeErrorStack();
  return r > 0;
}

bool hasAttr(hid_t obj, const std::string& name) {
  const htri_t r = H5Aexists(obj, name.c_str());
  if (r < 0) takeErrorStack();
  return r > 0;
}

Hid openGroup(Sink& sink, hid_t parent, const std::string& name, const std::string& path) {
  if (!sink.ok()) return {};
  if (!hasChild(parent, name)) {
    sink.failPlain("missing group " + path);
    return {};
  }
  Hid g(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.valid()) sink.fail("open group " + path);
  return g;
}

namespace {
Hid openAttr(Sink& sink, hid_t obj, const std::string& name, const std::string& path) {
  if (!sink.ok()) return {};
  if (!hasAttr(obj, name)) {
    sink.failPlain("missing attribute " + path + "@" + name);
    return {};
  }
  Hid a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a.valid()) sink.fail("open attribute " + path + "@" + name);
  return a;
}
}  // namespace

std::string readAttrString(Sink& sink, hid_t obj, const std::string& name, const std::string& path) {
  Hid a = openAttr(sink, obj, name, path);
  if (!sink.ok()) return {};
  const std::string what = path + "@" + name;
  Hid type(H5Aget_type(a.get()), H5Tclose);
  if (!type.valid()) return sink.fail("type of attribute " + what), std::string();
  if (H5Tget_class(type.get()) != H5T_STRING) return sink.failPlain(what + " is not a string"), std::string();
  const htri_t vlen = H5Tis_variable_str(type.get());
  if (vlen < 0) return sink.fail("type of attribute " + what), std::string();
  Hid mem(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!mem.valid()) return sink.fail("copy the string type"), std::string();
  if (vlen > 0) {
    if (!sink.check(H5Tset_size(mem.get(), H5T_VARIABLE), "string size")) return {};
    sink.check(H5Tset_cset(mem.get(), H5Tget_cset(type.get())), "string character set");
    char* p = nullptr;
    if (!sink.check(H5Aread(a.get(), mem.get(), &p), "read attribute " + what)) return {};
    std::string out = p ? p : "";
    // H5free_memory frees what the library allocated for a variable-length string read.
    if (p) H5free_memory(p);
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0) return sink.fail("size of attribute " + what), std::string();
  std::string out(size, '\0');
  if (!sink.check(H5Tset_size(mem.get(), size), "string size")) return {};
  if (!sink.check(H5Aread(a.get(), mem.get(), out.data()), "read attribute " + what)) return {};
  out.resize(out.find('\0') == std::string::npos ? out.size() : out.find('\0'));
  return out;
}

template <class T>
T readAttr(Sink& sink, hid_t obj, const std::string& name, const std::string& path) {
  Hid a = openAttr(sink, obj, name, path);
  if (!sink.ok()) return T{};
  const std::string what = path + "@" + name;
  Hid type(H5Aget_type(a.get()), H5Tclose);
  if (!type.valid()) return sink.fail("type of attribute " + what), T{};
  if (H5Tget_class(type.get()) != H5Type<T>::kClass) {
    sink.failPlain(what + (H5Type<T>::kClass == H5T_FLOAT ? " is not a float" : " is not an integer"));
    return T{};
  }
  Hid space(H5Aget_space(a.get()), H5Sclose);
  if (!space.valid() || H5Sget_simple_extent_npoints(space.get()) != 1) {
    sink.failPlain(what + " is not a scalar");
    return T{};
  }
  T value{};
  sink.check(H5Aread(a.get(), H5Type<T>::mem(), &value), "read attribute " + what);
  return value;
}

template <class T>
std::vector<T> readDataset(Sink& sink, hid_t parent, const std::string& name, const std::string& path,
                           int rank, hsize_t cols, long long rows, hsize_t* rows_out) {
  if (!sink.ok()) return {};
  if (!hasChild(parent, name)) return sink.failPlain("missing dataset " + path), std::vector<T>();
  Hid d(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) return sink.fail("open dataset " + path), std::vector<T>();
  Hid type(H5Dget_type(d.get()), H5Tclose);
  if (!type.valid()) return sink.fail("type of dataset " + path), std::vector<T>();
  if (H5Tget_class(type.get()) != H5Type<T>::kClass) {
    sink.failPlain(
        path + (H5Type<T>::kClass == H5T_FLOAT ? " is not a float dataset" : " is not an integer dataset"));
    return {};
  }
  Hid space(H5Dget_space(d.get()), H5Sclose);
  if (!space.valid()) return sink.fail("dataspace of " + path), std::vector<T>();
  const int r = H5Sget_simple_extent_ndims(space.get());
  if (r != rank) {
    sink.failPlain(path + " has rank " + std::to_string(r) + ", expected " + std::to_string(rank));
    return {};
  }
  hsize_t dims[2] = {0, 0};
  if (H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0)
    return sink.fail("dims of " + path), std::vector<T>();
  if (rank == 2 && dims[1] != cols) {
    sink.failPlain(path + " has " + std::to_string(dims[1]) + " columns, expected " + std::to_string(cols));
    return {};
  }
  if (rows >= 0 && dims[0] != static_cast<hsize_t>(rows)) {
    sink.failPlain(path + " has " + std::to_string(dims[0]) + " rows, expected " + std::to_string(rows));
    return {};
  }
  if (rows_out) *rows_out = dims[0];
  std::vector<T> out(static_cast<std::size_t>(dims[0] * (rank == 2 ? dims[1] : 1)));
  if (!out.empty()) {
    sink.check(H5Dread(d.get(), H5Type<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), "read " + path);
  }
  return out;
}

template double readAttr<double>(Sink&, hid_t, const std::string&, const std::string&);
template std::int64_t readAttr<std::int64_t>(Sink&, hid_t, const std::string&, const std::string&);
template std::uint64_t readAttr<std::uint64_t>(Sink&, hid_t, const std::string&, const std::string&);
template std::uint8_t readAttr<std::uint8_t>(Sink&, hid_t, const std::string&, const std::string&);
template std::vector<double> readDataset<double>(Sink&, hid_t, const std::string&, const std::string&, int,
                                                 hsize_t, long long, hsize_t*);
template std::vector<std::int64_t> readDataset<std::int64_t>(Sink&, hid_t, const std::string&,
                                                             const std::string&, int, hsize_t, long long,
                                                             hsize_t*);
template std::vector<std::uint8_t> readDataset<std::uint8_t>(Sink&, hid_t, const std::string&,
                                                             const std::string&, int, hsize_t, long long,
                                                             hsize_t*);

}  // namespace runout::h5io::detail
