unscene_module(sim
  SOURCES
    error.h io.h io.cpp log.h log.cpp random.h rounding.h
    geometry.h geometry.cpp map_grid.h room_types.h room_types.cpp
    house_plan.h house_plan.cpp house_generator.h house_generator.cpp label_grid.h label_grid.cpp
    plan_import.h plan_import.cpp
    furnishing.h furnishing.cpp house_stats.h house_stats.cpp
    scene.h scene.cpp scene_glb.h scene_glb.cpp navmesh.h navmesh.cpp motion.h motion.cpp
    distance_field.h distance_field.cpp house.h house.cpp gzip.h gzip.cpp episode.h episode.cpp
    episode_generator.h episode_generator.cpp observation.h ground_truth.h ground_truth.cpp
    metrics.h metrics.cpp env.h env.cpp topdown.h topdown.cpp episode_frame.h
    habitat_navmesh.h habitat_navmesh.cpp mp3d_house.h mp3d_house.cpp mp3d_scene.h mp3d_scene.cpp
    roomnav_dataset.h roomnav_dataset.cpp
  PUBLIC_LIBS Eigen3::Eigen spdlog::spdlog
  PRIVATE_LIBS nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF recastnavigation ZLIB::ZLIB)
