find_package(CLI11 REQUIRED)
add_executable(runout ${CMAKE_CURRENT_LIST_DIR}/src/main.cpp)
target_include_directories(runout PRIVATE ${CMAKE_CURRENT_LIST_DIR}/include)
target_link_libraries(runout PRIVATE runout_pipeline CLI11::CLI11)
