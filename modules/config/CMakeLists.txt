# Strict INI reading and writing on top of MRPT's CConfigFile, and the
# project's exception for bad user input.
amm_add_module(config
  SOURCES src/IniReader.cpp
  DEPS mrpt::config)
amm_add_tests(config SOURCES tests/IniReader_test.cpp DEPS amm_config)
