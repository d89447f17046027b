# The simulated world of the thesis (§4.1) with scheduled changes (§4.2).
amm_add_module(sim
  SOURCES src/SimConfig.cpp src/SurveyPlan.cpp src/Simulator.cpp src/Summary.cpp src/LaserWorld.cpp
  DEPS amm_core amm_data amm_motion amm_io amm_maps mrpt::obs nlohmann_json::nlohmann_json)
target_compile_definitions(amm_sim PRIVATE AMM_PROJECT_VERSION="${PROJECT_VERSION}")
amm_add_tests(sim
  SOURCES tests/SimConfig_test.cpp tests/SurveyPlan_test.cpp tests/Simulator_test.cpp tests/amm_simulate_test.cpp tests/SimRobustness_test.cpp
          tests/LaserWorld_test.cpp
  DEPS amm_sim)
