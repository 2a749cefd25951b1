# bench/: placeholder. The targets of this module are defined in bench/bench.cmake by its owner, so this file
# stays trivially valid while that work lands.
include(${CMAKE_CURRENT_LIST_DIR}/bench.cmake)
