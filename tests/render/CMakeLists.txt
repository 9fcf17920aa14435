unscene_test(test_render
  SOURCES test_plan_image.cpp test_sensors.cpp test_maps.cpp test_gl_threads.cpp test_png.cpp test_embree_shading.cpp
    ../sim/fixtures.cpp
  LIBS render sim embree ZLIB::ZLIB ${OpenCV_LIBS})
target_include_directories(test_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
