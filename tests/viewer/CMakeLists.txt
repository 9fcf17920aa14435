unscene_test(test_viewer
  SOURCES test_cli.cpp test_run.cpp test_video.cpp ../sim/fixtures.cpp
  LIBS viewer sim nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(test_viewer SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(test_viewer unscene)
