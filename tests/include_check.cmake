# Fails when a source file includes against the module dependency direction (see ARCHITECTURE.md).
add_test(NAME include_direction COMMAND bash ${CMAKE_SOURCE_DIR}/deploy/check_includes.sh ${CMAKE_SOURCE_DIR})
# Fails when a tracked C++ file differs from .clang-format (STYLE.md: one enforced format).
add_test(NAME format_check COMMAND bash ${CMAKE_SOURCE_DIR}/deploy/check_format.sh ${CMAKE_SOURCE_DIR})
