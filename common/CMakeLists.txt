# SPDX-License-Identifier: MIT
# lpz_common: the shared layer (vendor-neutral DDS, topics, configuration, logging setup).
configure_file(src/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
# lpz_config: YAML reading with file:line:key errors; the pure cores use only this.
add_library(lpz_config STATIC src/config.cpp)
target_include_directories(lpz_config PUBLIC include)
target_link_libraries(lpz_config PUBLIC yaml-cpp)
lpz_warnings(lpz_config)

# lpz_version: version and git revision (every executable's --version, every run's record).
add_library(lpz_version STATIC ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
target_include_directories(lpz_version PUBLIC include)
lpz_warnings(lpz_version)

# lpz_process: what every main shares (stop request on SIGINT/SIGTERM, errors, exit codes, noticing it slept); no DDS.
add_library(lpz_process STATIC src/process.cpp src/sleep_watch.cpp)
target_include_directories(lpz_process PUBLIC include)
target_link_libraries(lpz_process PUBLIC lpz_config Threads::Threads)
lpz_warnings(lpz_process)

# lpz_drive: who drives a robot (attach, refuse, take over, detach, a dead driver), for every server of robots; no DDS.
add_library(lpz_drive STATIC src/drive.cpp)
target_include_directories(lpz_drive PUBLIC include)
lpz_warnings(lpz_drive)

add_library(lpz_common STATIC
  src/topics.cpp
  src/experiment.cpp
  src/status.cpp
  src/parameter_server.cpp
  src/network.cpp
  src/participant.cpp
  src/dds/fastdds_participant.cpp
  src/dds/cyclone_participant.cpp)
target_include_directories(lpz_common PUBLIC include PRIVATE src)
target_link_libraries(lpz_common
  PUBLIC lpz_config lpz_version lpz_process lpz_drive spdlog::spdlog Threads::Threads CLI11::CLI11
  PRIVATE lpz_idl_fastdds lpz_idl_cyclone)
lpz_warnings(lpz_common)

# lpz_scene_json: the scene types as JSON (the logger's recording, the viewer's page); no DDS.
find_package(nlohmann_json 3 REQUIRED)
add_library(lpz_scene_json STATIC src/scene_json.cpp)
target_include_directories(lpz_scene_json PUBLIC include)
target_link_libraries(lpz_scene_json PUBLIC nlohmann_json::nlohmann_json)
lpz_warnings(lpz_scene_json)

add_executable(lpz_common_test
  test/config_test.cpp
  test/network_test.cpp
  test/participant_test.cpp
  test/inproc_test.cpp
  test/process_test.cpp
  test/drive_test.cpp
  test/topic_types_test.cpp
  test/scene_json_test.cpp)
target_link_libraries(lpz_common_test PRIVATE lpz_common lpz_drive lpz_scene_json GTest::gtest_main)
# The in-process delivery tests see the layer's private header and spawn a peer process;
# dds/fields.hpp is checked against the IDL.
target_include_directories(lpz_common_test PRIVATE src)
target_compile_definitions(lpz_common_test PRIVATE LPZ_IDL_FILE="${CMAKE_SOURCE_DIR}/idl/lpzdds.idl")
add_executable(lpz_inproc_peer test/inproc_peer.cpp)
target_link_libraries(lpz_inproc_peer PRIVATE lpz_common)
lpz_warnings(lpz_inproc_peer)
add_dependencies(lpz_common_test lpz_inproc_peer)
target_compile_definitions(lpz_common_test PRIVATE LPZ_INPROC_PEER="$<TARGET_FILE:lpz_inproc_peer>")
lpz_warnings(lpz_common_test)
include(GoogleTest)
# Its DDS tests use the fixed domains 110..130, as does VendorPairing_through_dds: one lock keeps them apart.
gtest_discover_tests(lpz_common_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "unit" RESOURCE_LOCK lpz_unit_domains)
# The same pairings with in-process delivery off: in one process they then meet
# through DDS, so the wire of each vendor to itself stays tested too.
add_test(NAME VendorPairing_through_dds COMMAND lpz_common_test --gtest_filter=*VendorPairing*:Participant.*)
set_tests_properties(VendorPairing_through_dds PROPERTIES ENVIRONMENT LPZ_INPROC=0 LABELS "unit"
                     RESOURCE_LOCK lpz_unit_domains)

# The benchmark floor: round trips of the loop's payload on this DDS layer.
add_executable(lpz_pingpong tools/pingpong.cpp)
target_link_libraries(lpz_pingpong PRIVATE lpz_common CLI11::CLI11)
lpz_warnings(lpz_pingpong)

# What the lpz tool and the viewer share. lpz_channels: channel patterns and
# text formatting (no DDS); lpz_tools: the experiment graph, the parameter client.
add_library(lpz_channels STATIC tools/lpz/channels.cpp tools/lpz/text.cpp)
target_include_directories(lpz_channels PUBLIC tools)
lpz_warnings(lpz_channels)
add_library(lpz_tools STATIC tools/lpz/graph.cpp tools/lpz/parameter_client.cpp)
target_link_libraries(lpz_tools PUBLIC lpz_channels lpz_common)
lpz_warnings(lpz_tools)

# lpz: the command-line tool and console (docs/cli.md). The console needs GNU
# readline (libreadline-dev); without it the rest of the project still builds.
pkg_check_modules(READLINE IMPORTED_TARGET readline)
if(READLINE_FOUND)
  add_executable(lpz
    tools/lpz/main.cpp
    tools/lpz/session.cpp
    tools/lpz/sim_control.cpp
    tools/lpz/list.cpp
    tools/lpz/echo.cpp
    tools/lpz/params.cpp
    tools/lpz/console.cpp
    tools/lpz/line_reader.cpp
    tools/lpz/check.cpp)
  # lpz check reads every section with the processes' own readers.
  target_link_libraries(lpz PRIVATE lpz_tools lpz_common CLI11::CLI11 PkgConfig::READLINE
    lpz_sim_server lpz_controllers lpz_logstore lpz_bridge)
  target_compile_definitions(lpz PRIVATE LPZ_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  lpz_warnings(lpz)
else()
  message(WARNING "lpz (the command-line tool) is not built: GNU readline not found (apt install libreadline-dev)")
endif()
