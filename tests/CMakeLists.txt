# The test tree mirrors the source tree; each module's tests live in tests/<module>/tests.cmake.
find_package(GTest REQUIRED)
include(GoogleTest)

include(${CMAKE_CURRENT_LIST_DIR}/include_check.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/proto/tests.cmake)

# Filled in by the owners of these modules.
include(${CMAKE_CURRENT_LIST_DIR}/engine/shape/tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_LIST_DIR}/engine/tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_LIST_DIR}/shared/tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_LIST_DIR}/shared/h5io/tests.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/client/tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_LIST_DIR}/server/tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_LIST_DIR}/extremes/tests.cmake)
