# The web app is compiled in: viewer/web/ becomes web_assets.cpp.
file(GLOB WEB_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*)
list(JOIN WEB_FILES "|" WEB_FILE_LIST)  # a list would split into several arguments
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp "-DFILES=${WEB_FILE_LIST}"
          -DBASE=${CMAKE_CURRENT_SOURCE_DIR}/web -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${WEB_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding the web viewer"
  VERBATIM)

unscene_module(viewer
  SOURCES
    cli.h cli.cpp cli_options.h progress.h progress.cpp
    houses_command.h houses_command.cpp demo_command.h demo_command.cpp
    bench_command.h bench_command.cpp
    run_driver.h run_driver.cpp run_files.h run_files.cpp task_commands.h task_commands.cpp
    snapshot_command.h snapshot_command.cpp train_command.h train_command.cpp
    train_support.h train_anticipation_command.h train_anticipation_command.cpp
    train_all_command.h train_all_command.cpp
    eval_command.h eval_command.cpp tables.h tables.cpp
    figure_command.h figure_command.cpp figures.h figures.cpp figure_canvas.h figure_canvas.cpp
    room_priors.h room_priors.cpp pose_option.h pose_option.cpp
    record.h record.cpp recorder.h recorder.cpp frame.h rasterizer.h rasterizer.cpp composer.h composer.cpp
    video_writer.h video_writer.cpp render_episode.h render_episode.cpp
    web_assets.h http_request.h http_request.cpp web_server.h web_server.cpp
    view_command.h view_command.cpp mpi_world.h mpi_world.cpp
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

add_executable(unscene main.cpp)
target_compile_options(unscene PRIVATE -Wall -Wextra)
target_link_libraries(unscene PRIVATE viewer)

if(UNSCENE_PYTHON)
  add_subdirectory(python)
endif()
