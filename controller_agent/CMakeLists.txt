# SPDX-License-Identifier: MIT
# controller_agent: the homeokinetic controller family (pure core, no DDS) and the agent.

# lpz_controllers: controllers, wiring, noise, AgentCore; Eigen only (plus the config reader).
add_library(lpz_controllers STATIC
  core/src/linalg.cpp
  core/src/controller.cpp
  core/src/sox.cpp
  core/src/sos.cpp
  core/src/invertmotornstep.cpp
  core/src/dep.cpp
  core/src/simple.cpp
  core/src/factory.cpp
  core/src/wiring.cpp
  core/src/agent_core.cpp
  core/src/worlds.cpp
  core/src/cross_motor.cpp
  core/src/reward.cpp
  core/src/qlearning.cpp
  core/src/qprimitives.cpp
  core/src/qprimitives_config.cpp
  core/src/experts.cpp)
target_include_directories(lpz_controllers PUBLIC core/include)
target_link_libraries(lpz_controllers PUBLIC Eigen3::Eigen lpz_config)
# Never fuse a*b+c into one FMA (even with -march=native): it rounds once instead of twice and the
# trajectories would leave the reference's (docs/controllers.md, "Reference agreement").
target_compile_options(lpz_controllers PUBLIC $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
lpz_warnings(lpz_controllers)

# Unit tests of the core.
add_executable(lpz_controllers_test
  core/test/drand48_test.cpp
  core/test/linalg_test.cpp
  core/test/sox_test.cpp
  core/test/controllers_test.cpp
  core/test/wiring_test.cpp
  core/test/agent_core_test.cpp
  core/test/cross_motor_test.cpp
  core/test/reward_test.cpp
  core/test/qlearning_test.cpp
  core/test/qprimitives_test.cpp
  core/test/experts_test.cpp)
# offline.cpp is compiled into the test too (its CSV output is tested).
target_sources(lpz_controllers_test PRIVATE core/test/offline_test.cpp offline.cpp)
target_include_directories(lpz_controllers_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lpz_controllers_test PRIVATE lpz_controllers CLI11::CLI11 GTest::gtest_main)
lpz_warnings(lpz_controllers_test)
include(GoogleTest)
gtest_discover_tests(lpz_controllers_test PROPERTIES LABELS "unit")

# No heap allocation per step: a separate binary, because it replaces the global operator new.
add_executable(lpz_controllers_alloc_test core/test/alloc_test.cpp)
target_link_libraries(lpz_controllers_alloc_test PRIVATE lpz_controllers GTest::gtest_main)
lpz_warnings(lpz_controllers_alloc_test)
gtest_discover_tests(lpz_controllers_alloc_test PROPERTIES LABELS "unit")

# Microseconds per controller step (docs/controllers.md, "Benchmark").
add_executable(lpz_controllers_bench bench/controllers_bench.cpp)
target_link_libraries(lpz_controllers_bench PRIVATE lpz_controllers benchmark::benchmark)
lpz_warnings(lpz_controllers_bench)

# ---- controller_agent executable (the DDS shell) -------------------------------------------
# The lead adds main.cpp (and any further shell sources to this list); the tree builds
# without it until then.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  # The agent shell as a library: controller_agent and a sim_server hosting agents (--agents) link it.
  add_library(lpz_agent_shell STATIC agent.cpp agent_plan.cpp)
  target_include_directories(lpz_agent_shell PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(lpz_agent_shell PUBLIC lpz_controllers lpz_common)
  lpz_warnings(lpz_agent_shell)
  add_executable(controller_agent main.cpp offline.cpp)
  target_link_libraries(controller_agent PRIVATE lpz_agent_shell CLI11::CLI11)
  lpz_warnings(controller_agent)
endif()
# ---------------------------------------------------------------------------------------------

# The guided self-organisation experiments in a plain loop (simulator core + agent core, no DDS).
add_executable(lpz_guided_runner experiments/guided_runner.cpp)
target_link_libraries(lpz_guided_runner PRIVATE lpz_controllers lpz_sim CLI11::CLI11)
lpz_warnings(lpz_guided_runner)
