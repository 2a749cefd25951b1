# client/: runout, the command-line client. runout_client holds everything but main() so the tests link it.
find_package(CLI11 REQUIRED)
find_package(cppzmq REQUIRED)
add_library(runout_client STATIC
  ${CMAKE_CURRENT_LIST_DIR}/src/analyze.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/args.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/fetch.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/keys.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/plot.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/printing.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/progress_bar.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/run_local.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/server_cmd.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/transport.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/watch.cpp
)
target_include_directories(runout_client PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
target_link_libraries(runout_client PUBLIC runout_proto runout_pipeline runout_analysis runout_h5io cppzmq)
add_executable(runout ${CMAKE_CURRENT_LIST_DIR}/src/main.cpp)
target_link_libraries(runout PRIVATE runout_client CLI11::CLI11)
# GCC 12 at -O3 reports a false -Wrestrict inside std::string's operator+ ("literal" + string; GCC bug
# 105329, fixed in GCC 13). The client builds many messages that way; the warning stays on elsewhere.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(runout_client PRIVATE -Wno-restrict)
  target_compile_options(runout PRIVATE -Wno-restrict)
endif()
