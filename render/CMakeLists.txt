unscene_module(render
  SOURCES
    room_palette.h plan_image.h plan_image.cpp
  MODULES sim
  PRIVATE_LIBS ${OpenCV_LIBS})
target_include_directories(render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
