unscene_test(test_scenes
  SOURCES
    ../sim/fixtures.h ../sim/fixtures.cpp
    test_mp3d_scenes.cpp test_roomnav_dataset.cpp
  LIBS sim TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
