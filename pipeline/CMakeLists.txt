# pipeline/: one column job from its config to its files (build, settle, collapse, analyse, write). Its
# own module because three programs run it: runout-worker (server/runoutd), `runout run` (client/) and the
# benches (bench/). Depends on the engine, proto, shared/analysis and shared/h5io; never on server/,
# client/ or ZeroMQ (deploy/check_includes.sh).
find_package(nlohmann_json 3.10 REQUIRED)
add_library(runout_pipeline STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/src/column_job.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/job_analysis.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/results_file.cpp
)
target_include_directories(runout_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(runout_pipeline PUBLIC runout_engine runout_proto runout_analysis runout_shared_base
                      nlohmann_json::nlohmann_json PRIVATE runout_h5io)
