cmake_minimum_required(VERSION 3.25)
project(runout VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(RUNOUT_WERROR "Treat warnings as errors" OFF)
option(RUNOUT_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(RUNOUT_BUILD_TESTS "Build the GoogleTest suite" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
# Pinned arithmetic: no fused multiply-add contraction and no fast-math, for every target, so a result
# (and the golden trajectory hashes of tests/engine/step/test_solver_golden.cpp) does not depend on
# which instructions a compiler chose. -fno-fast-math undoes a fast-math a user might add to CXXFLAGS.
add_compile_options(-ffp-contract=off -fno-fast-math)
if(RUNOUT_WERROR)
  add_compile_options(-Werror)
endif()
if(RUNOUT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# Debug and test builds keep RUNOUT_ASSERT on; release builds compile it out.
add_compile_definitions($<$<CONFIG:Debug>:RUNOUT_ENABLE_ASSERTS=1>)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

add_compile_definitions(RUNOUT_VERSION="${PROJECT_VERSION}")

add_subdirectory(shared)
add_subdirectory(engine)
add_subdirectory(proto)
add_subdirectory(pipeline)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(bench)

if(RUNOUT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
