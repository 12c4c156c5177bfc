# SPDX-License-Identifier: MIT
# sim_server: the pure simulation core on double-precision Bullet (lpz_sim), its tests and
# benchmark, and the DDS shell (sim_server executable, written by the lead).

file(GLOB LPZ_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/core/src/robots/*.cpp)
add_library(lpz_sim STATIC ${LPZ_SIM_SOURCES})
target_include_directories(lpz_sim PUBLIC core/include)
# PkgConfig::BULLET brings -DBT_USE_DOUBLE_PRECISION; headers and libraries must agree.
target_link_libraries(lpz_sim PUBLIC PkgConfig::BULLET lpz_config)
lpz_warnings(lpz_sim)

file(GLOB LPZ_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/test/*.cpp)
add_executable(lpz_sim_test ${LPZ_SIM_TESTS})
target_link_libraries(lpz_sim_test PRIVATE lpz_sim GTest::gtest_main)
target_compile_definitions(lpz_sim_test PRIVATE LPZ_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/..")
lpz_warnings(lpz_sim_test)
include(GoogleTest)
gtest_discover_tests(lpz_sim_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "unit")

add_executable(lpz_sim_bench bench/sim_bench.cpp)
target_link_libraries(lpz_sim_bench PRIVATE lpz_sim)
lpz_warnings(lpz_sim_bench)

# The compute bound of a run: physics + controller + recording in a plain loop, no DDS (docs/benchmarks.md).
add_executable(lpz_compute_bound bench/compute_bound.cpp)
target_link_libraries(lpz_compute_bound PRIVATE lpz_sim lpz_controllers lpz_logstore CLI11::CLI11)
lpz_warnings(lpz_compute_bound)

# --- The lead's DDS shell (sim_server/main.cpp, server.*) ---
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  # The shell as a library too: `lpz check` reads the sim section through ServerConfig::from_yaml.
  add_library(lpz_sim_server STATIC server.cpp)
  target_include_directories(lpz_sim_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(lpz_sim_server PUBLIC lpz_sim lpz_common)
  lpz_warnings(lpz_sim_server)
  # container.*: agents and a logger in the server's process (--agents, --logger), from their shells' libraries.
  add_executable(sim_server main.cpp serve.cpp worker.cpp container.cpp)
  target_link_libraries(sim_server PRIVATE lpz_sim_server lpz_agent_shell lpz_logger_shell CLI11::CLI11)
  lpz_warnings(sim_server)
endif()
