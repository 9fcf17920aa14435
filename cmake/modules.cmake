# One static library per module. Project code is compiled with warnings on; includes are
# rooted at the repository root. unscene_module() also enforces the module DAG of
# docs/architecture.md: a module's sources may include only the modules it lists.

set(UNSCENE_MODULES sim render agent viewer)

function(unscene_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;MODULES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_link_libraries(${name} PUBLIC ${ARG_MODULES} ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS})

  set(allowed ${name} ${ARG_MODULES})
  foreach(src ${ARG_SOURCES})
    if(IS_ABSOLUTE ${src})
      continue()  # generated sources
    endif()
    file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/${src} includes REGEX "^#include \"[a-z]+/")
    foreach(line ${includes})
      string(REGEX REPLACE "^#include \"([a-z]+)/.*" "\\1" used "${line}")
      if(used IN_LIST UNSCENE_MODULES AND NOT used IN_LIST allowed)
        message(FATAL_ERROR "${name}/${src} includes ${used}/, which ${name} may not depend on")
      endif()
    endforeach()
  endforeach()
endfunction()
