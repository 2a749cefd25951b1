# runout_store: the durable SQLite job store of runoutd (docs/job-store.md). Included from server/server.cmake.
find_package(SQLite3 REQUIRED)
add_library(runout_store STATIC
  ${CMAKE_CURRENT_LIST_DIR}/src/job_store.cpp
)
target_include_directories(runout_store PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
target_link_libraries(runout_store PUBLIC runout_proto runout_shared_base PRIVATE SQLite::SQLite3)
