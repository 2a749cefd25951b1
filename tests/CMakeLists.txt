# The test tree mirrors the source tree; each module's tests live in tests/<module>/tests.cmake.
find_package(GTest REQUIRED)
include(GoogleTest)

include(${CMAKE_CURRENT_LIST_DIR}/include_check.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/proto/tests.cmake)


include(${CMAKE_CURRENT_LIST_DIR}/engine/shape/tests.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/engine/tests.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/shared/tests.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/shared/h5io/tests.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/client/tests.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/server/tests.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/python/tests.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/extremes/tests.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/fuzz/tests.cmake)
