# The fuzz build: a project of its own, configured by bench/fuzz.sh with clang (libFuzzer is clang's) and
# -fsanitize=fuzzer,address,undefined into build/fuzz. It compiles only what the harnesses reach (shared/
# base, proto/, the SQLite store and runoutd's handlers), straight from the source tree: including the
# main project would drag in the engine (CGAL, Eigen) and HDF5 and minutes of compiling for nothing. The
# main build (tests.cmake beside this file) links the same harnesses to replay_main.cpp instead and
# replays the corpus with g++ in ctest.
#
#   cmake -S tests/fuzz -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ && cmake --build build/fuzz
cmake_minimum_required(VERSION 3.25)
project(runout_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  # -O1 -g: what libFuzzer's documentation recommends with ASan (fast enough, readable stacks).
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g")

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz build needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

get_filename_component(RUNOUT_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(RUNOUT_SANITIZERS "address,undefined")
# Every library object is instrumented for coverage (fuzzer-no-link) and checked by the sanitizers; only
# the harness executables link libFuzzer's main. UBSan findings abort (no -recover), so they are crashes.
add_compile_options(-fsanitize=fuzzer-no-link,${RUNOUT_SANITIZERS} -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer -Wall -Wextra)
add_compile_definitions(RUNOUT_ENABLE_ASSERTS=1 RUNOUT_VERSION="fuzz")
add_link_options(-fsanitize=${RUNOUT_SANITIZERS})

find_package(nlohmann_json 3.11 REQUIRED)
find_package(SQLite3 REQUIRED)

# What the handlers need, file by file. The globs pick up new files of shared/base, proto/ and the store
# without an edit here; runoutd's files are named because most of them need ZeroMQ and the pipeline.
file(GLOB RUNOUT_FUZZ_BASE_SOURCES CONFIGURE_DEPENDS ${RUNOUT_ROOT}/shared/src/base/*.cpp)
file(GLOB RUNOUT_FUZZ_PROTO_SOURCES CONFIGURE_DEPENDS ${RUNOUT_ROOT}/proto/src/*.cpp)
file(GLOB RUNOUT_FUZZ_STORE_SOURCES CONFIGURE_DEPENDS ${RUNOUT_ROOT}/server/store/src/*.cpp)
set(RUNOUT_FUZZ_HANDLER_SOURCES ${RUNOUT_ROOT}/server/runoutd/src/handlers.cpp
                                ${RUNOUT_ROOT}/server/runoutd/src/safe_open.cpp
                                ${RUNOUT_ROOT}/server/runoutd/src/quotas.cpp)

add_library(fuzz_proto STATIC ${RUNOUT_FUZZ_BASE_SOURCES} ${RUNOUT_FUZZ_PROTO_SOURCES})
target_include_directories(fuzz_proto PUBLIC ${RUNOUT_ROOT}/shared/include ${RUNOUT_ROOT}/proto/include)
target_link_libraries(fuzz_proto PUBLIC nlohmann_json::nlohmann_json)

add_library(fuzz_server STATIC ${RUNOUT_FUZZ_STORE_SOURCES} ${RUNOUT_FUZZ_HANDLER_SOURCES})
target_include_directories(fuzz_server PUBLIC ${RUNOUT_ROOT}/server/store/include
                                              ${RUNOUT_ROOT}/server/runoutd/include)
target_link_libraries(fuzz_server PUBLIC fuzz_proto SQLite::SQLite3)

# One executable per harness, named fuzz_<harness> (bench/fuzz.sh runs them by these names).
foreach(harness request_decoder column_config handlers)
  add_executable(fuzz_${harness} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${harness}.cpp)
  target_link_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer)
  if(harness STREQUAL "handlers")
    target_link_libraries(fuzz_${harness} PRIVATE fuzz_server)
  else()
    target_link_libraries(fuzz_${harness} PRIVATE fuzz_proto)
  endif()
endforeach()
