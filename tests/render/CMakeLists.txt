unscene_test(test_render
  SOURCES test_plan_image.cpp ../sim/fixtures.cpp
  LIBS render sim ${OpenCV_LIBS})
target_include_directories(test_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
