unscene_test(test_agent
  SOURCES test_agents.cpp test_planner.cpp test_learned.cpp test_anticipation.cpp test_policy.cpp test_distributed.cpp
    ../sim/fixtures.cpp
  LIBS agent sim render ${TORCH_LIBRARIES})
