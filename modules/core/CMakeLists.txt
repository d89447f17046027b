# Header-only basics every module shares: the project's random generator and
# its independent streams, the warning logger, numeric constants.
add_library(amm_core INTERFACE)
target_include_directories(amm_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
amm_add_tests(core SOURCES tests/Random_test.cpp tests/Log_test.cpp DEPS amm_core)
