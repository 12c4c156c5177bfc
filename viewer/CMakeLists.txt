# SPDX-License-Identifier: MIT
# viewer: a web page of an experiment, live or replayed (docs/viewer.md).
# A pure core (lpz_viewer_core: the scene model, the replay; no DDS) with a thin
# DDS shell (live_feed) and the HTTP/WebSocket server (websocketpp on asio).
find_package(nlohmann_json 3 REQUIRED)
find_path(WEBSOCKETPP_INCLUDE_DIR websocketpp/server.hpp REQUIRED)
find_path(ASIO_INCLUDE_DIR asio.hpp REQUIRED)

add_library(lpz_viewer_core STATIC scene_model.cpp frame_codec.cpp replay.cpp)
target_include_directories(lpz_viewer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# (lpz_common for the topic types' helpers in topics.cpp; the core itself uses no DDS)
target_link_libraries(lpz_viewer_core PUBLIC lpz_scene_json lpz_channels lpz_common lpz_logstore nlohmann_json::nlohmann_json)
lpz_warnings(lpz_viewer_core)

add_executable(viewer main.cpp live_feed.cpp web_server.cpp)
target_include_directories(viewer SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE_DIR} ${ASIO_INCLUDE_DIR})
target_compile_definitions(viewer PRIVATE LPZ_VIEWER_SOURCE_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web")
target_link_libraries(viewer PRIVATE lpz_viewer_core lpz_tools lpz_common CLI11::CLI11)
lpz_warnings(viewer)
# asio's reactor trips GCC 12's -Wnull-dereference in inlined code of its own.
set_source_files_properties(web_server.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
# ... and so does nlohmann::json inlined into the DevTools client.
set_source_files_properties(devtools.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
install(TARGETS viewer RUNTIME DESTINATION bin)
install(DIRECTORY web/ DESTINATION share/lpzdds/viewer/web OPTIONAL)

# lpz_render: `lpz_log render` (a replay viewer, headless Chromium over its DevTools pipe, ffmpeg).
add_library(lpz_render STATIC video.cpp devtools.cpp child_process.cpp)
target_link_libraries(lpz_render PUBLIC lpz_viewer_core nlohmann_json::nlohmann_json)
lpz_warnings(lpz_render)
target_link_libraries(lpz_log PRIVATE lpz_render)
target_compile_definitions(lpz_log PRIVATE LPZ_VIEWER_EXECUTABLE="$<TARGET_FILE:viewer>")
add_dependencies(lpz_log viewer)

add_executable(lpz_viewer_test test/scene_model_test.cpp test/frame_codec_test.cpp test/replay_test.cpp test/render_test.cpp)
target_link_libraries(lpz_viewer_test PRIVATE lpz_viewer_core lpz_render GTest::gtest_main)
lpz_warnings(lpz_viewer_test)
include(GoogleTest)
gtest_discover_tests(lpz_viewer_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "unit")

# Process tests of the server (tests/test_viewer.py): real viewer, sim, agent over loopback DDS.
set(LPZ_VIEWER_TEST_ENV "LPZ_BUILD_DIR=${CMAKE_BINARY_DIR};LPZ_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
foreach(suite Replay BadInput Live)
  add_test(NAME viewer_${suite} COMMAND /usr/bin/python3 -m unittest -v test_viewer.${suite}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests)
  set_tests_properties(viewer_${suite} PROPERTIES LABELS "process" TIMEOUT 300)
  lpz_test_domain(viewer_${suite} "${LPZ_VIEWER_TEST_ENV}")
endforeach()
