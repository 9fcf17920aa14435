unscene_module(agent
  SOURCES
    agent.h random_agent.h geodesic_follower.h geodesic_follower.cpp presets.h presets.cpp
  MODULES sim)
