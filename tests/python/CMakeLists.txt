# The Python module's tests (viewer/python), with Debian's interpreter and the module built
# into build/python. Each file is one ctest test.
foreach(name module example foreign_record)
  add_test(NAME Python.${name}
    COMMAND ${UNSCENE_PYTHON_EXECUTABLE} -m unittest -v test_${name}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(Python.${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;UNSCENE_BINARY=$<TARGET_FILE:unscene>;UNSCENE_TEST_TMP=${CMAKE_BINARY_DIR}/test-tmp;UNSCENE_EXAMPLES=${PROJECT_SOURCE_DIR}/viewer/python/examples;OMP_NUM_THREADS=1"
    TIMEOUT 600)
endforeach()
