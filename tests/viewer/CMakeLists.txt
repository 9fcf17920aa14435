unscene_test(test_viewer
  SOURCES test_cli.cpp
  LIBS sim)
add_dependencies(test_viewer unscene)
