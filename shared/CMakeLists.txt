# shared/: code both server and client use. base/ has no dependencies beyond the standard library.

add_library(runout_shared_base
  src/base/status.cpp
  src/base/hex.cpp
)
target_include_directories(runout_shared_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(runout_shared_base PUBLIC cxx_std_20)

# ---------------------------------------------------------------------------------------------------
# shared/analysis: the target runout_analysis (run-out, fits, correlation, finite-size scaling) is
# defined in shared/analysis.cmake by its owner; it links runout_shared_base. Add it there, not here.
include(${CMAKE_CURRENT_LIST_DIR}/analysis.cmake)
# ---------------------------------------------------------------------------------------------------

# shared/h5io: the results file format (target runout_h5io); HDF5 is linked there only.
include(${CMAKE_CURRENT_LIST_DIR}/h5io.cmake)
