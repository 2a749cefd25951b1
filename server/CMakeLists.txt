# server/: placeholder. The targets of this module are defined in server/server.cmake by its owner, so this file
# stays trivially valid while that work lands.
include(${CMAKE_CURRENT_LIST_DIR}/server.cmake)
