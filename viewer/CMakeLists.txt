unscene_module(viewer
  SOURCES
    cli.h cli.cpp progress.h progress.cpp
    houses_command.h houses_command.cpp demo_command.h demo_command.cpp
    bench_command.h bench_command.cpp
  MODULES sim render
  PUBLIC_LIBS CLI11::CLI11
  PRIVATE_LIBS benchmark::benchmark)

add_executable(unscene main.cpp)
target_compile_options(unscene PRIVATE -Wall -Wextra)
target_link_libraries(unscene PRIVATE viewer)
