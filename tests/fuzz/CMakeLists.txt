# Two builds use this folder.
#  - UNSCENE_FUZZ=ON (clang, build-fuzz, `make fuzz`): every fuzz_*.cpp here becomes a
#    libFuzzer executable, linked with -fsanitize=fuzzer,address,undefined against sim and
#    the torch-free parser sources below (compiled, like sim, with
#    -fsanitize=address,undefined,fuzzer-no-link; see the top-level CMakeLists.txt).
#  - The normal build (g++, `make test`): test_fuzz_corpus replays corpus/ and
#    regressions/ through the same parsers, so the corpora are exercised without clang.

if(UNSCENE_FUZZ)
  # The parsers beyond sim that the targets reach, none of which needs LibTorch, OpenCV,
  # Embree or libav. A target whose parser lives elsewhere adds its source here.
  set(UNSCENE_FUZZ_SOURCES
      ${PROJECT_SOURCE_DIR}/viewer/run/record.cpp
      ${PROJECT_SOURCE_DIR}/viewer/run/run_files.cpp
      ${PROJECT_SOURCE_DIR}/agent/model_header.cpp
      ${PROJECT_SOURCE_DIR}/viewer/web/http_request.cpp
      ${CMAKE_CURRENT_SOURCE_DIR}/targets.cpp)
  add_library(fuzz_parsers STATIC ${UNSCENE_FUZZ_SOURCES})
  target_link_libraries(fuzz_parsers PUBLIC sim nlohmann_json::nlohmann_json)
  file(GLOB targets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
  foreach(source ${targets})
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE fuzz_parsers)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  endforeach()
else()
  unscene_test(test_fuzz_corpus
    SOURCES test_corpus.cpp targets.h targets.cpp
    LIBS viewer agent sim nlohmann_json::nlohmann_json)
  target_compile_definitions(test_fuzz_corpus PRIVATE
    UNSCENE_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
endif()
