# The DEM library. runout_shape (shape.cmake) holds the grain geometry and the only CGAL code;
# runout_engine holds the step.
include(${CMAKE_CURRENT_LIST_DIR}/shape.cmake)

add_library(runout_engine STATIC
  src/world/world.cpp
  src/world/world_builder.cpp
  src/world/solver.cpp
  src/collision/verlet_lists.cpp
  src/contact/contact_law.cpp
  src/contact/contacts.cpp
  src/narrow/patch.cpp
  src/scene/column.cpp
  src/scene/run_recorder.cpp
)
target_include_directories(runout_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(runout_engine PUBLIC runout_shape Eigen3::Eigen Threads::Threads)
