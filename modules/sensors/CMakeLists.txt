# Sensor models of the particle filter (filter::SensorModel): ranges to beacons
# and range-bearing to landmarks over a known map, and any observation MRPT's
# metric maps score (laser scans on a grid, …).
amm_add_module(sensors
  SOURCES src/RangeSensors.cpp src/MetricMapSensor.cpp
  DEPS amm_core amm_config amm_filter amm_data amm_io amm_maps)
amm_add_tests(sensors SOURCES tests/RangeSensors_test.cpp tests/MetricMapSensor_test.cpp DEPS amm_sensors)
