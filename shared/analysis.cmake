add_library(runout_analysis STATIC
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/runout.cpp
)
target_include_directories(runout_analysis PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
