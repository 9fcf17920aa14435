
unscene_module(render
  SOURCES
    room_palette.h plan_image.h plan_image.cpp
    camera.h camera.cpp shading.h shading.cpp renderer.h renderer.cpp
    embree_scene.h embree_scene.cpp embree_renderer.h embree_renderer.cpp
    gl_renderer.h gl_renderer.cpp fog_of_war.h fog_of_war.cpp
    map_image.h map_image.cpp png.h png.cpp run_deflate.h run_deflate.cpp
  MODULES sim
  PRIVATE_LIBS ${OpenCV_LIBS} embree PkgConfig::OSMESA Threads::Threads ZLIB::ZLIB)
target_include_directories(render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
