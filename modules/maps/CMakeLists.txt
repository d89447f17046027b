# MRPT's metric maps for the sensor models and the laser simulator: the map
# sections of pf-localization's INI ([MetricMap], read by MRPT itself and
# checked strictly) and the map files it loads (.simplemap, .gridmap, images,
# ROS map_server YAML). The only module that includes mrpt/maps headers.
amm_add_module(maps
  SOURCES src/MetricMapConfig.cpp src/MetricMap.cpp
  DEPS amm_core amm_config amm_io mrpt::maps mrpt::obs mrpt::vision)
amm_add_tests(maps SOURCES tests/MetricMapConfig_test.cpp tests/MetricMap_test.cpp DEPS amm_maps)
