# Sensor models of the particle filter over known maps: ranges to beacons and
# range-bearing to landmarks (filter::SensorModel).
amm_add_module(sensors
  SOURCES src/RangeSensors.cpp
  DEPS amm_core amm_config amm_filter amm_data amm_io)
amm_add_tests(sensors SOURCES tests/RangeSensors_test.cpp DEPS amm_sensors)
