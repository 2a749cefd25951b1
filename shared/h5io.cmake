# shared/h5io: the results file format (results.h5 and its XDMF index, docs/results-format.md). The only
# module that links HDF5 (the serial C library; Debian puts its headers in /usr/include/hdf5/serial).
# Found through pkg-config (hdf5-serial, else hdf5): CMake's FindHDF5 needs the C language enabled, and
# this project is C++ only.
find_package(PkgConfig REQUIRED)
pkg_search_module(RUNOUT_HDF5 REQUIRED IMPORTED_TARGET GLOBAL hdf5-serial hdf5)
add_library(runout_h5io STATIC
  ${CMAKE_CURRENT_LIST_DIR}/src/h5io/hdf5_handles.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/h5io/hdf5_io.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/h5io/results_writer.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/h5io/results_reader.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/h5io/surface.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/h5io/xdmf.cpp
)
target_include_directories(runout_h5io PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
# HDF5 stays private: users of runout_h5io see plain structs, never hid_t.
target_link_libraries(runout_h5io PUBLIC runout_shared_base PRIVATE PkgConfig::RUNOUT_HDF5)
