# The viewer's code, by part: cli/ (one file per command), run/ (the run driver, records, the
# recorder), video/ (frame descriptions, composer, rasteriser, writer), figures/ (figures,
# tables, priors), web/ (the server; the app it serves in web/app/), python/ (the module).
# The web app is compiled in: viewer/web/app/ becomes web_assets.cpp.
file(GLOB WEB_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/app/*)
list(JOIN WEB_FILES "|" WEB_FILE_LIST)  # a list would split into several arguments
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp "-DFILES=${WEB_FILE_LIST}"
          -DBASE=${CMAKE_CURRENT_SOURCE_DIR}/web/app -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${WEB_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding the web viewer"
  VERBATIM)

unscene_module(viewer
  SOURCES
    cli/cli.h cli/cli.cpp cli/cli_options.h cli/progress.h cli/progress.cpp
    cli/pose_option.h cli/pose_option.cpp
    cli/houses_command.h cli/houses_command.cpp cli/demo_command.h cli/demo_command.cpp
    cli/bench_command.h cli/bench_command.cpp cli/task_commands.h cli/task_commands.cpp
    cli/snapshot_command.h cli/snapshot_command.cpp cli/train_command.h cli/train_command.cpp
    cli/train_support.h cli/train_anticipation_command.h cli/train_anticipation_command.cpp
    cli/train_all_command.h cli/train_all_command.cpp
    cli/train_policy_command.h cli/train_policy_command.cpp cli/eval_command.h cli/eval_command.cpp
    cli/figure_command.h cli/figure_command.cpp cli/view_command.h cli/view_command.cpp
    run/run_driver.h run/run_driver.cpp run/run_files.h run/run_files.cpp
    run/record.h run/record.cpp run/recorder.h run/recorder.cpp run/mpi_world.h run/mpi_world.cpp
    video/frame.h video/frame_layout.h video/planner_replay.h
    video/planner_replay.cpp video/map_svg.h video/map_svg.cpp video/rasterizer.h video/rasterizer.cpp video/composer.h video/composer.cpp
    video/video_writer.h video/video_writer.cpp video/render_episode.h video/render_episode.cpp
    figures/tables.h figures/tables.cpp figures/figures.h figures/figures.cpp
    figures/figure_canvas.h figures/figure_canvas.cpp figures/room_priors.h figures/room_priors.cpp
    figures/training_curves.h figures/training_curves.cpp
    web/web_assets.h web/http_request.h web/http_request.cpp web/web_server.h web/web_server.cpp
    web/live_session.h web/live_session.cpp
    ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  MODULES sim render agent
  PUBLIC_LIBS CLI11::CLI11
  PRIVATE_LIBS benchmark::benchmark nlohmann_json::nlohmann_json Threads::Threads ${OpenCV_LIBS}
    PkgConfig::LIBAV PkgConfig::CAIRO)
target_include_directories(viewer SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
if(UNSCENE_MPI)
  target_link_libraries(viewer PRIVATE MPI::MPI_CXX)
  target_compile_definitions(viewer PRIVATE UNSCENE_HAVE_MPI)
endif()

# The hash of the code a run is made with, for its configuration binding: made at every build.
add_custom_target(code_hash
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/generated/code_hash.h
          -P ${PROJECT_SOURCE_DIR}/cmake/code_hash.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/generated/code_hash.h
  COMMENT "Hashing the sources a run depends on"
  VERBATIM)
add_dependencies(viewer code_hash)
target_include_directories(viewer PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# bench_live.cpp holds only benchmark registrations: compiled into the executable, since the
# linker would leave such a file out of the static viewer library.
add_executable(unscene cli/main.cpp cli/bench_live.cpp)
target_compile_options(unscene PRIVATE -Wall -Wextra)
target_link_libraries(unscene PRIVATE viewer benchmark::benchmark)

if(UNSCENE_PYTHON)
  add_subdirectory(python)
endif()
