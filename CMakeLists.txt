cmake_minimum_required(VERSION 3.20)
project(unscene LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# The Python module (viewer/python) links the static modules into a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(UNSCENE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(UNSCENE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

option(UNSCENE_FUZZ "Build only the libFuzzer targets of tests/fuzz (clang; make fuzz)" OFF)

# What sim needs: enough for the fuzz build.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(ZLIB REQUIRED)
# Recast/Detour ship neither a CMake config nor a pkg-config file on Debian.
find_path(RECAST_INCLUDE_DIR Recast.h PATH_SUFFIXES recastnavigation REQUIRED)
find_library(RECAST_LIBRARY Recast REQUIRED)
find_library(DETOUR_LIBRARY Detour REQUIRED)
add_library(recastnavigation INTERFACE)
target_include_directories(recastnavigation SYSTEM INTERFACE ${RECAST_INCLUDE_DIR})
target_link_libraries(recastnavigation INTERFACE ${DETOUR_LIBRARY} ${RECAST_LIBRARY})

# The fuzz build: sim and the torch-free parsers under ASan, UBSan and libFuzzer's coverage
# instrumentation, and one executable per tests/fuzz/fuzz_*.cpp; nothing else.
if(UNSCENE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "UNSCENE_FUZZ needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # A UBSan report must stop the run, so that libFuzzer keeps the input as a crash.
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
  include(cmake/modules.cmake)
  add_subdirectory(sim)
  add_subdirectory(tests/fuzz)
  return()
endif()

find_package(CLI11 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs freetype)
find_package(benchmark REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
find_package(embree 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# MPI shares runs out over processes (mpirun, srun; docs/scale.md); without it the same
# commands run in one process, and --shard I/N with `unscene merge` still scale out.
set(MPI_CXX_SKIP_MPICXX ON)  # the C API from C++, not the deprecated C++ bindings
find_package(MPI COMPONENTS CXX QUIET)
option(UNSCENE_MPI "Run, eval and collect over MPI processes (needs libopenmpi-dev)" ${MPI_CXX_FOUND})
if(UNSCENE_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "UNSCENE_MPI is ON but no MPI was found: install libopenmpi-dev")
endif()

# LibTorch (Debian's libtorch-dev, CPU): kept inside agent/.
find_package(Torch REQUIRED)
set_target_properties(torch PROPERTIES SYSTEM TRUE)

# The Python module (viewer/python): pybind11 against Debian's interpreter, the one that has
# python3-numpy and python3-torch; another python3 may come first on PATH.
option(UNSCENE_PYTHON "Build the Python module unscene (needs pybind11-dev, python3-dev)" ON)
if(UNSCENE_PYTHON)
  set(UNSCENE_PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The interpreter of the module")
  set(Python_EXECUTABLE ${UNSCENE_PYTHON_EXECUTABLE})
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
endif()

include(cmake/modules.cmake)

add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(agent)

add_subdirectory(viewer)

enable_testing()
add_subdirectory(tests)
