unscene_test(test_agent
  SOURCES test_agents.cpp ../sim/fixtures.cpp
  LIBS agent sim)
