unscene_test(test_sim
  SOURCES
    fixtures.h fixtures.cpp
    test_geometry.cpp test_house_plan.cpp test_house_generator.cpp
    test_scene.cpp test_navmesh.cpp test_motion.cpp test_episodes.cpp test_env.cpp
    test_plan_import.cpp
  LIBS sim TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
