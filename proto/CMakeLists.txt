# proto/: the wire contract. Depends on shared/base and nlohmann-json only (never the engine or ZeroMQ;
# deploy/check_includes.sh enforces that).
find_package(nlohmann_json 3.11 REQUIRED)

add_library(runout_proto
  src/column_config.cpp
  src/envelope.cpp
  src/job_state.cpp
  src/key_file.cpp
  src/json_fields.cpp
  src/messages.cpp
  src/replies.cpp
  src/sweep.cpp
)
target_include_directories(runout_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# nlohmann-json is public: the message and envelope headers carry JSON values.
target_link_libraries(runout_proto
  PUBLIC runout_shared_base nlohmann_json::nlohmann_json
)
target_compile_features(runout_proto PUBLIC cxx_std_20)
