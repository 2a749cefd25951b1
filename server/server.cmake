# server/: the job store (SQLite) and runoutd. The pipeline they run is the module pipeline/.
include(${CMAKE_CURRENT_LIST_DIR}/store/store.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/runoutd/runoutd.cmake)
