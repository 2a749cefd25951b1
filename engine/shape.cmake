# runout_shape: convex polyhedron geometry and Voronoi grain generation. Included by engine/CMakeLists.txt.
# CGAL (header-only in Debian's 5.5; it brings gmp and mpfr) is private: only voronoi_column.cpp sees it.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL REQUIRED)
find_package(Threads REQUIRED)
if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
endif()

add_library(runout_shape STATIC
  ${CMAKE_CURRENT_LIST_DIR}/src/shape/polyhedron_ops.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/shape/voronoi_column.cpp)
target_include_directories(runout_shape PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
target_compile_features(runout_shape PUBLIC cxx_std_20)
target_link_libraries(runout_shape PUBLIC Eigen3::Eigen PRIVATE CGAL::CGAL Threads::Threads)
