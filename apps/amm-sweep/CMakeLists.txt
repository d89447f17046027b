add_executable(amm-sweep main.cpp)
target_link_libraries(amm-sweep PRIVATE amm_app)
