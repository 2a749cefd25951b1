# The fuzz harnesses of tests/fuzz/ in the main build (docs/fuzzing.md). Included from tests/CMakeLists.txt.
#   fuzz_replay.NAME  the harness linked to replay_main.cpp (g++, no libFuzzer): runs every seed of
#                     corpus/NAME and every saved crash of regressions/NAME once, with the harness's
#                     invariants; under the asan preset with the sanitizers too
#   fuzz_smoke        bench/fuzz.sh: the libFuzzer build (clang, build/ci/fuzz) and 20 s of fuzzing per
#                     harness; skipped (77) without clang's libFuzzer outside CI
#   soak_short        bench/soak.py for 2 minutes against a real runoutd (the 30-minute soak is a bench run)
set(RUNOUT_FUZZ_DIR ${CMAKE_CURRENT_LIST_DIR})
foreach(harness request_decoder column_config handlers)
  add_executable(fuzz_replay_${harness} ${RUNOUT_FUZZ_DIR}/fuzz_${harness}.cpp ${RUNOUT_FUZZ_DIR}/replay_main.cpp)
  if(harness STREQUAL "handlers")
    # The harness resets its store with SQLite's backup API itself (fuzz_handlers.cpp, World::reset).
    find_package(SQLite3 REQUIRED)
    target_link_libraries(fuzz_replay_${harness} PRIVATE runout_runoutd SQLite::SQLite3)
  else()
    target_link_libraries(fuzz_replay_${harness} PRIVATE runout_proto)
  endif()
  add_test(NAME fuzz_replay.${harness}
           COMMAND fuzz_replay_${harness} ${RUNOUT_FUZZ_DIR}/corpus/${harness} ${RUNOUT_FUZZ_DIR}/regressions/${harness})
  set_tests_properties(fuzz_replay.${harness} PROPERTIES TIMEOUT 300)
endforeach()

add_test(NAME fuzz_smoke COMMAND bash ${CMAKE_SOURCE_DIR}/bench/fuzz.sh --seconds 20 --build-dir ${CMAKE_BINARY_DIR}/fuzz)
set_tests_properties(fuzz_smoke PROPERTIES TIMEOUT 1800 SKIP_RETURN_CODE 77)

# 20 jobs in 2 minutes (the full soak's pace, 1,000 in 30 minutes, would be 67) and up to 5 minutes to
# finish them: its verdict includes every job completing, and a loaded machine ran these jobs at 28 s
# each. Before the clock starts it stores 3,000 finished cache-hit jobs (--prefill-jobs, about 40 s on the
# loaded VM) so that the server's bounded caches are full (docs/fuzzing.md, "The soak"). Alone
# (RUN_SERIAL): its 70 clients load both cores.
add_test(NAME soak_short COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/bench/soak.py --minutes 2 --jobs 20
                                 --drain-s 300 --runoutd $<TARGET_FILE:runoutd>)
set_tests_properties(soak_short PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
