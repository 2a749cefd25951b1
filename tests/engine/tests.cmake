# test_engine: included by tests/CMakeLists.txt after find_package(GTest) and include(GoogleTest).
# The files mirror the engine's sources (tests/engine/<folder>/test_<source>[_<aspect>].cpp): physics
# against closed forms (docs/engine.md 5-8), contact geometry edge cases, the golden trajectories, the
# same bits on any thread count, the numerical guard and the records of a column run.
add_executable(test_engine
  ${CMAKE_CURRENT_LIST_DIR}/broad/test_verlet_list.cpp
  ${CMAKE_CURRENT_LIST_DIR}/contact/law/test_damping.cpp
  ${CMAKE_CURRENT_LIST_DIR}/contact/law/test_mechsys.cpp
  ${CMAKE_CURRENT_LIST_DIR}/contact/law/test_tangential.cpp
  ${CMAKE_CURRENT_LIST_DIR}/contact/test_grain_contacts.cpp
  ${CMAKE_CURRENT_LIST_DIR}/contact/test_patch_contacts.cpp
  ${CMAKE_CURRENT_LIST_DIR}/contact/test_rough_floor.cpp
  ${CMAKE_CURRENT_LIST_DIR}/contact/test_rough_floor_voronoi.cpp
  ${CMAKE_CURRENT_LIST_DIR}/narrow/test_distance.cpp
  ${CMAKE_CURRENT_LIST_DIR}/narrow/test_feature_pair.cpp
  ${CMAKE_CURRENT_LIST_DIR}/step/test_integrate_energy.cpp
  ${CMAKE_CURRENT_LIST_DIR}/step/test_integrate_rotation.cpp
  ${CMAKE_CURRENT_LIST_DIR}/step/test_sleep.cpp
  ${CMAKE_CURRENT_LIST_DIR}/step/test_solver_golden.cpp
  ${CMAKE_CURRENT_LIST_DIR}/step/test_solver_threads.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene/test_column.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene/test_column_progress.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene/test_poured_column.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene/test_record.cpp)
# engine/src: the law tests call the law slots (private headers) directly.
target_include_directories(test_engine PRIVATE ${CMAKE_SOURCE_DIR}/engine/src)
target_link_libraries(test_engine PRIVATE runout_engine GTest::gtest_main)
# The prefix lets `ctest -R test_engine` select this suite. OMP_WAIT_POLICY=PASSIVE: the thread tests run
# 2, 3 and 8 threads while ctest runs two tests at once on a 2-core machine, and libgomp's default spinning
# at each barrier then costs a time slice per region (Threads.SpheresGoldenOnAnyThreadCount took 32.7 s in a
# clean-clone .ci/run, 4.7 s alone at load 3, 1.6 s passive). The bits do not depend on the wait policy.
gtest_discover_tests(test_engine TEST_PREFIX "test_engine." PROPERTIES TIMEOUT 600 ENVIRONMENT
                     "OMP_WAIT_POLICY=PASSIVE")

# test_patch: the contact geometry of the patch law (engine/src/narrow/patch.h, a private header), alone so it
# builds and runs without the solver tests.
add_executable(test_patch ${CMAKE_CURRENT_LIST_DIR}/narrow/test_patch.cpp ${CMAKE_CURRENT_LIST_DIR}/narrow/alloc_counter.cpp)
target_include_directories(test_patch PRIVATE ${CMAKE_SOURCE_DIR}/engine/src)
target_link_libraries(test_patch PRIVATE runout_engine GTest::gtest_main)
gtest_discover_tests(test_patch TEST_PREFIX "test_patch.")

# test_patch_front: the diagnostics of the R95 question (docs/patch-contacts.md 11), run by hand and not
# registered with ctest (minutes; they print measurements rather than assert them).
add_executable(test_patch_front ${CMAKE_CURRENT_LIST_DIR}/contact/test_patch_front.cpp)
target_include_directories(test_patch_front PRIVATE ${CMAKE_SOURCE_DIR}/engine/src)
target_link_libraries(test_patch_front PRIVATE runout_engine GTest::gtest_main)
