unscene_test(test_viewer
  SOURCES test_cli.cpp test_run.cpp test_video.cpp test_web.cpp test_web_safety.cpp test_tables.cpp
    test_figures.cpp test_train_all.cpp test_kill.cpp test_scale.cpp test_exec_agent.cpp
    test_recorder.cpp test_recording.cpp test_planner_panels.cpp test_training_curves.cpp
    helpers.cpp ../sim/fixtures.cpp
  LIBS viewer sim nlohmann_json::nlohmann_json ${OpenCV_LIBS} PkgConfig::HTTPLIB)
target_include_directories(test_viewer SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(test_viewer unscene)

# The viewer in a real browser: Debian's chromium driven by playwright-core (tests/e2e).
add_test(NAME ViewerBrowser.FailuresEpisodeTenSteps
         COMMAND ${PROJECT_SOURCE_DIR}/tests/e2e/run.sh $<TARGET_FILE:unscene> ${CMAKE_BINARY_DIR}/test-artifacts/viewer-e2e)
set_tests_properties(ViewerBrowser.FailuresEpisodeTenSteps PROPERTIES TIMEOUT 180)

# The C++ example agent of docs/agents.md, run by ExecAgentTest.
add_executable(walker_agent ${PROJECT_SOURCE_DIR}/tests/data/agents/walker.cpp)
add_dependencies(test_viewer walker_agent)
target_compile_definitions(test_viewer PRIVATE UNSCENE_WALKER_AGENT="$<TARGET_FILE:walker_agent>")

# Live episodes (viewer/web/live_session.h): the sessions and the /api/live/ endpoints.
unscene_test(test_viewer_live
  SOURCES test_live.cpp helpers.cpp ../sim/fixtures.cpp
  LIBS viewer sim nlohmann_json::nlohmann_json PkgConfig::HTTPLIB)
add_dependencies(test_viewer_live unscene)
