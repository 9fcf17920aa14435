unscene_module(viewer
  SOURCES
    cli.h cli.cpp progress.h progress.cpp
    houses_command.h houses_command.cpp demo_command.h demo_command.cpp
    bench_command.h bench_command.cpp
    run_driver.h run_driver.cpp task_commands.h task_commands.cpp
    snapshot_command.h snapshot_command.cpp
    record.h record.cpp frame.h rasterizer.h rasterizer.cpp composer.h composer.cpp
    video_writer.h video_writer.cpp render_episode.h render_episode.cpp
  MODULES sim render agent
  PUBLIC_LIBS CLI11::CLI11
  PRIVATE_LIBS benchmark::benchmark nlohmann_json::nlohmann_json Threads::Threads ${OpenCV_LIBS}
    PkgConfig::LIBAV)
target_include_directories(viewer SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

add_executable(unscene main.cpp)
target_compile_options(unscene PRIVATE -Wall -Wextra)
target_link_libraries(unscene PRIVATE viewer)
