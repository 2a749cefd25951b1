# Tests of shared/h5io (the results file) and of the results the pipeline writes. Included from
# tests/CMakeLists.txt.
#   test_h5io               round trip of every dataset and attribute, surface mesh, XDMF text, errors
#   h5io_pipeline_run       tiny columns (spheres, Voronoi, spheres on a rough floor) through runColumnJob (fixture)
#   h5io_check_results.*    results.h5 of those runs read by the documented schema with h5py
#   h5io_check_xdmf.*       results.xdmf against results.h5, and in ParaView's XDMF reader when pvpython exists
add_executable(test_h5io ${CMAKE_CURRENT_LIST_DIR}/test_h5io.cpp)
target_link_libraries(test_h5io PRIVATE runout_h5io PkgConfig::RUNOUT_HDF5 GTest::gtest_main)
gtest_discover_tests(test_h5io DISCOVERY_TIMEOUT 60)

add_executable(test_results_pipeline ${CMAKE_CURRENT_LIST_DIR}/test_results_pipeline.cpp)
target_link_libraries(test_results_pipeline PRIVATE runout_pipeline runout_h5io GTest::gtest_main)
set(RUNOUT_RESULTS_TEST_DIR ${CMAKE_CURRENT_BINARY_DIR}/h5io_results)
add_test(NAME h5io_pipeline_run COMMAND test_results_pipeline)
set_tests_properties(h5io_pipeline_run PROPERTIES FIXTURES_SETUP h5io_results TIMEOUT 120
                     ENVIRONMENT "RUNOUT_RESULTS_DIR=${RUNOUT_RESULTS_TEST_DIR}")

# Debian's h5py is installed for the system interpreter (python3-h5py), not for a pyenv or venv python
# that CMake may find first; the checks exit 77 (skipped) without h5py.
find_program(RUNOUT_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT RUNOUT_SYSTEM_PYTHON3)
  find_program(RUNOUT_SYSTEM_PYTHON3 NAMES python3)
endif()
if(RUNOUT_SYSTEM_PYTHON3)
  foreach(model sphere voronoi rough)
    add_test(NAME h5io_check_results.${model}
             COMMAND ${RUNOUT_SYSTEM_PYTHON3} ${CMAKE_CURRENT_LIST_DIR}/check_results.py
                     ${RUNOUT_RESULTS_TEST_DIR}/${model})
    add_test(NAME h5io_check_xdmf.${model}
             COMMAND ${RUNOUT_SYSTEM_PYTHON3} ${CMAKE_CURRENT_LIST_DIR}/check_xdmf.py
                     ${RUNOUT_RESULTS_TEST_DIR}/${model})
    set_tests_properties(h5io_check_results.${model} h5io_check_xdmf.${model} PROPERTIES
                         FIXTURES_REQUIRED h5io_results SKIP_RETURN_CODE 77 TIMEOUT 120)
  endforeach()
endif()
