find_package(nlohmann_json 3.10 REQUIRED)
add_library(runout_pipeline STATIC
  ${CMAKE_CURRENT_LIST_DIR}/pipeline/src/column_job.cpp
  ${CMAKE_CURRENT_LIST_DIR}/pipeline/src/job_analysis.cpp
  ${CMAKE_CURRENT_LIST_DIR}/pipeline/src/results_file.cpp
)
target_include_directories(runout_pipeline PUBLIC ${CMAKE_CURRENT_LIST_DIR}/pipeline/include)
target_link_libraries(runout_pipeline PUBLIC runout_engine runout_proto runout_analysis runout_shared_base
                      nlohmann_json::nlohmann_json PRIVATE runout_h5io)

# Job store (SQLite) and the rest of runoutd are defined in their own files as they land.
include(${CMAKE_CURRENT_LIST_DIR}/store/store.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/runoutd/runoutd.cmake)
