# runoutd (the job service), runout-worker (one job attempt per process) and runout_service_bench.
# Included from server/server.cmake. docs/server.md describes them.
find_package(cppzmq REQUIRED)

add_library(runout_runoutd STATIC
  ${CMAKE_CURRENT_LIST_DIR}/src/auth/authorize.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/auth/users_file.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/auth/zap_handler.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/data_dir.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/safe_open.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/server_auth.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/settle.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/worker_auth.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/attempts.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/backends.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/local_backend.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/remote_backend.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/remote_protocol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/upload_receiver.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/slurm_backend.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/slurm_state.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/handlers.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/inbound.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/options.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/outbound.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/peers.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/process.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/quotas.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/scheduler.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/server.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/watchers.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/worker_protocol.cpp
)
target_include_directories(runout_runoutd PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_LIST_DIR}/src)
# libsodium: SHA-256 of upload chunks and files (it is libzmq's CURVE library, installed with it).
find_library(SODIUM_LIBRARY sodium REQUIRED)
target_link_libraries(runout_runoutd PUBLIC runout_store runout_proto runout_pipeline cppzmq Threads::Threads
                                            ${SODIUM_LIBRARY})

add_executable(runoutd ${CMAKE_CURRENT_LIST_DIR}/src/runoutd_main.cpp)
target_link_libraries(runoutd PRIVATE runout_runoutd)

add_executable(runout-worker ${CMAKE_CURRENT_LIST_DIR}/src/worker_main.cpp
                             ${CMAKE_CURRENT_LIST_DIR}/src/remote_worker.cpp)
target_link_libraries(runout-worker PRIVATE runout_runoutd)
# runoutd finds runout-worker beside itself.
add_dependencies(runoutd runout-worker)

# Status latency and submit throughput against a real runoutd (not a test: numbers depend on the machine).
add_executable(runout_service_bench ${CMAKE_SOURCE_DIR}/bench/service_bench.cpp)
target_link_libraries(runout_service_bench PRIVATE runout_proto cppzmq Threads::Threads)
target_compile_definitions(runout_service_bench PRIVATE RUNOUTD_PATH="$<TARGET_FILE:runoutd>")
add_dependencies(runout_service_bench runoutd)
