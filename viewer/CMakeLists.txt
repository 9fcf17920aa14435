unscene_module(viewer
  SOURCES
    cli.h cli.cpp progress.h progress.cpp
    houses_command.h houses_command.cpp demo_command.h demo_command.cpp
    bench_command.h bench_command.cpp
    run_driver.h run_driver.cpp task_commands.h task_commands.cpp
    snapshot_command.h snapshot_command.cpp
  MODULES sim render agent
  PUBLIC_LIBS CLI11::CLI11
  PRIVATE_LIBS benchmark::benchmark nlohmann_json::nlohmann_json Threads::Threads)

add_executable(unscene main.cpp)
target_compile_options(unscene PRIVATE -Wall -Wextra)
target_link_libraries(unscene PRIVATE viewer)
