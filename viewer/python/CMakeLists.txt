# The Python module `unscene`: the native part (_native, pybind11) and the pure Python package
# around it, laid out in build/python/unscene/ so that PYTHONPATH=build/python imports it, and
# installed by `cmake --install build --prefix PREFIX` (docs/python.md).
pybind11_add_module(unscene_python MODULE NO_EXTRAS module.cpp)
set_target_properties(unscene_python PROPERTIES
  OUTPUT_NAME _native
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/unscene)
target_compile_options(unscene_python PRIVATE -Wall -Wextra)
target_link_libraries(unscene_python PRIVATE viewer)

file(GLOB PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unscene/*.py)
set(PYTHON_COPIES)
foreach(source ${PYTHON_SOURCES})
  get_filename_component(name ${source} NAME)
  set(copy ${CMAKE_BINARY_DIR}/python/unscene/${name})
  add_custom_command(OUTPUT ${copy}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source} ${copy}
    DEPENDS ${source} VERBATIM)
  list(APPEND PYTHON_COPIES ${copy})
endforeach()
add_custom_target(unscene_python_package ALL DEPENDS ${PYTHON_COPIES})
add_dependencies(unscene_python unscene_python_package)

set(UNSCENE_PYTHON_INSTALL_DIR
  "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
  CACHE STRING "Where `cmake --install` puts the package, under the prefix")
install(TARGETS unscene_python LIBRARY DESTINATION ${UNSCENE_PYTHON_INSTALL_DIR}/unscene)
install(FILES ${PYTHON_SOURCES} DESTINATION ${UNSCENE_PYTHON_INSTALL_DIR}/unscene)
