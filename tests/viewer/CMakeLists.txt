unscene_test(test_viewer
  SOURCES test_cli.cpp test_run.cpp ../sim/fixtures.cpp
  LIBS viewer sim nlohmann_json::nlohmann_json)
add_dependencies(test_viewer unscene)
