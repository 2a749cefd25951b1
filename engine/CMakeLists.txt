# The DEM library. runout_shape (shape.cmake) holds the grain geometry and the only CGAL code;
# runout_engine holds the step. Its sources are split by concept (docs/engine.md, "Map"): src/step
# (orchestration, integrator, sleep, checks), src/broad (cell grid, Verlet list), src/narrow (feature
# distances), src/contact (store, law, kernel, walls), src/diagnostics (energy account), src/scene (the
# column). engine/src is a private include root: the folders include each other as "broad/...", never
# from outside the engine; deploy/check_includes.sh keeps the layers in order.
include(${CMAKE_CURRENT_LIST_DIR}/shape.cmake)

# OpenMP for the thread split (src/base/parallel.h says why OpenMP): libgomp comes with Debian's g++.
find_package(OpenMP REQUIRED COMPONENTS CXX)

add_library(runout_engine STATIC
  src/world/world.cpp
  src/world/world_builder.cpp
  src/world/rough_floor.cpp
  src/broad/cell_grid.cpp
  src/broad/verlet_list.cpp
  src/contact/contact_law.cpp
  src/contact/grain_contacts.cpp
  src/contact/overlap_message.cpp
  src/contact/patch_contacts.cpp
  src/contact/wall_contacts.cpp
  src/contact/rough_floor_contacts.cpp
  src/diagnostics/energy_account.cpp
  src/narrow/patch.cpp
  src/step/checks.cpp
  src/step/integrate.cpp
  src/step/sleep.cpp
  src/step/solver.cpp
  src/scene/column.cpp
  src/scene/poured_column.cpp
  src/scene/run_recorder.cpp
)
target_include_directories(runout_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(runout_engine PUBLIC runout_shape Eigen3::Eigen Threads::Threads OpenMP::OpenMP_CXX)
