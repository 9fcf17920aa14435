unscene_module(agent
  SOURCES
    agent.h belief_maps.h random_agent.h geodesic_follower.h geodesic_follower.cpp
    navigator.h oracle_navigator.h depth_planner.h depth_planner.cpp
    mapper.h mapper.cpp point_predictor.h room_nav_agent.h room_nav_agent.cpp
    dataset.h dataset.cpp nets.h nets.cpp learned.h learned.cpp training.h training.cpp
    presets.h presets.cpp exec_agent.h exec_agent.cpp
    model_header.h model_header.cpp model_file.h model_file.cpp evidence_map.h evidence_map.cpp
    completion_data.h completion_data.cpp anticipation.h anticipation.cpp
    distributed.h distributed.cpp policy_net.h policy.h policy.cpp ppo.h ppo.cpp
  MODULES sim
  PRIVATE_LIBS ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)
target_compile_definitions(agent PRIVATE UNSCENE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
