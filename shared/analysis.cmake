add_library(runout_analysis STATIC
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/runout.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/fits.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/correlation.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/profile.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/energy.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/force_network.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/scaling.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/replicates.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/study.cpp
)
target_include_directories(runout_analysis PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
target_link_libraries(runout_analysis PUBLIC Eigen3::Eigen)
