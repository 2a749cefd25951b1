# Unit tests of proto/ (the JSON codecs). Included from tests/CMakeLists.txt.
add_executable(test_proto
  ${CMAKE_CURRENT_LIST_DIR}/test_column_config.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_messages.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_presets.cpp
)
target_link_libraries(test_proto PRIVATE runout_proto GTest::gtest_main)
# The example configs in examples/ are decoded by the tests.
target_compile_definitions(test_proto PRIVATE RUNOUT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(test_proto DISCOVERY_TIMEOUT 60)

# proto/schemas/ against the meta-schema, PROTOCOL.md's examples and examples/*.json against the schemas.
# Needs Python's jsonschema (python3-jsonschema); skipped (exit 77) without it.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME proto_schemas
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/check_schemas.py ${CMAKE_SOURCE_DIR})
  set_tests_properties(proto_schemas PROPERTIES SKIP_RETURN_CODE 77)
endif()
