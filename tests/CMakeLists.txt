include(GoogleTest)

function(unscene_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    UNSCENE_BINARY="$<TARGET_FILE:unscene>" UNSCENE_TEST_TMP="${CMAKE_BINARY_DIR}/test-tmp"
    UNSCENE_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(sim)
add_subdirectory(scenes)
add_subdirectory(render)
add_subdirectory(agent)
add_subdirectory(viewer)
add_subdirectory(fuzz)
if(UNSCENE_PYTHON)
  add_subdirectory(python)
endif()
