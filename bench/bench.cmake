# runout_bench: throughput of the engine on the example column (bench/column_bench.cpp). A tool, not a
# ctest test: timings depend on the machine. Included by bench/CMakeLists.txt. bench/compare_peers.sh runs
# it against the LIGGGHTS peer (bench/peers/run_liggghts.sh).
add_executable(runout_bench ${CMAKE_CURRENT_LIST_DIR}/column_bench.cpp)
# runout_pipeline brings the engine and, for --config, the JSON codec and the config -> ColumnDef mapping.
target_link_libraries(runout_bench PRIVATE runout_pipeline)
