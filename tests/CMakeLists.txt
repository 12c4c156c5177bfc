# SPDX-License-Identifier: MIT
# Process-level tests: the real executables over real DDS (loopback, or network
# namespaces the test creates). Each test runs in a DDS domain of the pool of
# cmake/LpzTestDomains.cmake, so that ctest may run tests in parallel without cross-talk.
set(LPZ_TEST_ENV "LPZ_BUILD_DIR=${CMAKE_BINARY_DIR};LPZ_SOURCE_DIR=${CMAKE_SOURCE_DIR}")

# lpz_process_test(<name> <unittest id> [TIMEOUT s] [DEPENDS targets...])
function(lpz_process_test name test_id)
  cmake_parse_arguments(ARG "" "TIMEOUT" "" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_test(NAME ${name} COMMAND /usr/bin/python3 -m unittest -v ${test_id}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS "process" TIMEOUT ${ARG_TIMEOUT})
  lpz_test_domain(${name} "${LPZ_TEST_ENV}")
endfunction()

# lpz_file_test(<name> <unittest id> [TIMEOUT s]): a test that takes no DDS domain of the tests' (it opens none, or
# only those of the file it runs: the tutorial's experiment uses configs/interactive_sox.yaml's own).
function(lpz_file_test name test_id)
  cmake_parse_arguments(ARG "" "TIMEOUT" "" ${ARGN})
  add_test(NAME ${name} COMMAND /usr/bin/python3 -m unittest -v ${test_id} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS "process" TIMEOUT ${ARG_TIMEOUT} ENVIRONMENT "${LPZ_TEST_ENV}")
endfunction()

lpz_file_test(check test_check TIMEOUT 180)
lpz_file_test(tutorial test_tutorial TIMEOUT 400)
lpz_file_test(spdx test_spdx TIMEOUT 60)
lpz_file_test(qprimitives_offline test_qprimitives.OfflineRunner TIMEOUT 300)

lpz_process_test(loop_fastdds_fastdds test_loop.Loop.test_fastdds_to_fastdds)
lpz_process_test(loop_cyclone_cyclone test_loop.Loop.test_cyclone_to_cyclone)
lpz_process_test(loop_fastdds_sim_cyclone_agent test_loop.Loop.test_fastdds_sim_cyclone_agent)
lpz_process_test(loop_cyclone_sim_fastdds_agent test_loop.Loop.test_cyclone_sim_fastdds_agent)
lpz_process_test(late_join_cyclone test_late_join.LateJoin.test_cyclone)
lpz_process_test(late_join_mixed test_late_join.LateJoin.test_mixed)
lpz_process_test(late_logger_cyclone test_late_join.LateLogger.test_cyclone)
lpz_process_test(late_logger_fastdds test_late_join.LateLogger.test_fastdds)
lpz_process_test(two_hosts test_two_hosts)
lpz_process_test(bad_input test_bad_input)
lpz_process_test(examples test_examples TIMEOUT 400)
lpz_process_test(install test_install TIMEOUT 300)
lpz_process_test(runtime test_runtime TIMEOUT 400)
lpz_process_test(emergence test_emergence TIMEOUT 600)
lpz_process_test(guided test_guided TIMEOUT 200)
lpz_process_test(qprimitives test_qprimitives.QPrimitivesOverDds TIMEOUT 200)
lpz_process_test(experts test_experts TIMEOUT 200)
lpz_process_test(sweep_file test_sweep.SweepFile TIMEOUT 60)
lpz_process_test(sweep_isolation test_sweep.Isolation)
lpz_process_test(sweep_resume test_sweep.Resume)
lpz_process_test(sweep_failing_run test_sweep.FailingRun)
lpz_process_test(sweep_determinism test_sweep.Determinism)
lpz_process_test(sweep_metrics test_sweep.Metrics)
lpz_process_test(logger_crash test_logger_crash)
lpz_process_test(agent_host_one_process test_agent_host.OneProcess)
lpz_process_test(agent_host_bad_arguments test_agent_host.BadArguments TIMEOUT 60)
lpz_process_test(flow_control test_flow_control TIMEOUT 300)
# A clean stop on SIGINT and SIGTERM, one test per kind of process signalled (each sends both signals).
lpz_process_test(stop_sim test_stop.StopSim TIMEOUT 120)
lpz_process_test(stop_agent test_stop.StopAgent TIMEOUT 120)
lpz_process_test(stop_agent_sim_waits test_stop.StopAgentWithTheSimWaiting TIMEOUT 120)
lpz_process_test(stop_logger test_stop.StopLogger TIMEOUT 120)
lpz_process_test(stop_all test_stop.StopAll TIMEOUT 120)
lpz_process_test(stop_bridge test_stop.StopBridge TIMEOUT 120)
lpz_process_test(cli_list test_cli.List)
lpz_process_test(cli_echo test_cli.Echo)
lpz_process_test(cli_param test_cli.Param)
lpz_process_test(cli_sim test_cli.Sim)
lpz_process_test(cli_console test_cli.Console)
lpz_process_test(security_loop_fastdds_fastdds test_security.SecureLoop.test_fastdds_fastdds)
lpz_process_test(security_loop_cyclone_cyclone test_security.SecureLoop.test_cyclone_cyclone)
lpz_process_test(security_loop_fastdds_sim_cyclone_agent test_security.SecureLoop.test_fastdds_sim_cyclone_agent)
lpz_process_test(security_loop_cyclone_sim_fastdds_agent test_security.SecureLoop.test_cyclone_sim_fastdds_agent)
lpz_process_test(security_refusal test_security.Refusal)
lpz_process_test(security_no_plaintext test_security.NoPlaintext)
lpz_process_test(security_viewer test_security.Viewer TIMEOUT 200)
# Slurm backend of the sweeps: each class starts and stops its own one-node Slurm (skipped, saying why, where
# Slurm is not installed); ports derive from the test's domain, so two of them may run at once.
lpz_process_test(sweep_slurm_offline test_sweep_slurm.SlurmOffline TIMEOUT 60)
lpz_process_test(sweep_slurm_array test_sweep_slurm.SlurmSweep TIMEOUT 180)
lpz_process_test(sweep_slurm_failures test_sweep_slurm.SlurmFailures TIMEOUT 180)
lpz_process_test(sweep_slurm_cancel_resume test_sweep_slurm.SlurmCancelResume TIMEOUT 180)
lpz_process_test(sweep_slurm_time_limit test_sweep_slurm.SlurmTimeLimit TIMEOUT 240)
lpz_process_test(sweep_slurm_as_user test_sweep_slurm.SlurmAsUser TIMEOUT 180)
set_tests_properties(sweep_slurm_array sweep_slurm_failures sweep_slurm_cancel_resume sweep_slurm_time_limit
                     sweep_slurm_as_user PROPERTIES
                     SKIP_REGULAR_EXPRESSION "skipped 'Slurm is not installed|skipped 'slurmd must run as root|skipped '.* is not readable by another user")
# The viewer's page in headless Chromium (DevTools protocol), against the real viewer, sim, agent and logger.
lpz_process_test(viewer_page_live test_viewer_page.LivePage TIMEOUT 300)
lpz_process_test(viewer_page_drive test_viewer_page.LiveDrive TIMEOUT 120)
lpz_process_test(viewer_page_replay test_viewer_page.ReplayPage TIMEOUT 300)
lpz_process_test(viewer_page_replay_drive test_viewer_page.ReplayDrive TIMEOUT 200)
lpz_process_test(viewer_page_drawing test_viewer_page.PageDrawing TIMEOUT 300)
lpz_process_test(viewer_page_reconnect test_viewer_page.Reconnect TIMEOUT 120)
lpz_process_test(viewer_page_render test_viewer_page.Render TIMEOUT 400)
lpz_process_test(scene_recording test_scene TIMEOUT 120)
# Agents and a logger in the sim_server's process (--agents, --logger).
lpz_process_test(container_same_recording test_container.SameRecording TIMEOUT 240)
lpz_process_test(container_remote test_container.Remote TIMEOUT 240)
lpz_process_test(container_sweep test_container.Sweep TIMEOUT 240)
lpz_process_test(container_bad_arguments test_container.BadArguments TIMEOUT 60)
lpz_process_test(worker_same_as_alone test_worker.SameAsAlone TIMEOUT 240)
lpz_process_test(worker_failures test_worker.Failures TIMEOUT 120)
lpz_process_test(worker_stop test_worker.Stop TIMEOUT 120)
# A lossy, slow link between two hosts (network namespaces and a user-space netem of the test's own).
lpz_process_test(netem_lossy_fastdds test_netem.LossyLink.test_lossy_fastdds)
lpz_process_test(netem_lossy_cyclone test_netem.LossyLink.test_lossy_cyclone)
lpz_process_test(netem_lossy_mixed test_netem.LossyLink.test_lossy_mixed)
lpz_process_test(netem_outage_cyclone test_netem.LossyLink.test_outage_cyclone)
lpz_process_test(netem_outage_fastdds test_netem.LossyLink.test_outage_fastdds)
lpz_process_test(netem_far_logger_body_poses test_netem.LossyLink.test_far_logger_takes_every_body_pose TIMEOUT 200)
lpz_process_test(netem_outage_mixed test_netem.LossyLink.test_outage_mixed)
lpz_process_test(netem_outage_mixed_far_logger test_netem.LossyLink.test_outage_mixed_far_logger)
# A laptop that sleeps: an agent, then the sim, stopped for 2 s and continued (loopback).
lpz_process_test(sleep_agent_fastdds test_sleep.Sleep.test_agent_sleeps_fastdds)
lpz_process_test(sleep_agent_cyclone test_sleep.Sleep.test_agent_sleeps_cyclone)
lpz_process_test(sleep_agent_mixed test_sleep.Sleep.test_agent_sleeps_mixed)
lpz_process_test(sleep_sim_fastdds test_sleep.Sleep.test_sim_sleeps_fastdds)
lpz_process_test(sleep_sim_cyclone test_sleep.Sleep.test_sim_sleeps_cyclone)
# A second experiment started by mistake in the same domain: refused, the first undisturbed.
lpz_process_test(second_sim_fastdds test_second_sim.SecondExperiment.test_same_file_twice_fastdds)
lpz_process_test(second_sim_cyclone test_second_sim.SecondExperiment.test_same_file_twice_cyclone)
lpz_process_test(second_sim_mixed test_second_sim.SecondExperiment.test_same_file_twice_mixed)
lpz_process_test(second_sim_other_id test_second_sim.SecondExperiment.test_another_server_of_the_same_robots)
# The logger on a full disk and in a read-only folder (a tmpfs and a bind mount in a mount namespace of its own).
lpz_process_test(storage test_storage.Storage TIMEOUT 300)
lpz_process_test(storage_second_logger test_storage.SecondLogger TIMEOUT 120)
# The sweep-file fuzzer (Python; the C++ parsers' libFuzzer targets are in fuzz/, built by scripts/fuzz.sh).
add_test(NAME fuzz_sweep_spec
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_sweep_spec.py --seconds 15 --seed 1
                 --artifacts ${CMAKE_BINARY_DIR}/fuzz_artifacts)
set_tests_properties(fuzz_sweep_spec PROPERTIES LABELS "unit;fuzz" TIMEOUT 120)
# The soak's short version (scripts/soak.py; the long run is by hand, docs/robustness.md): 60 s of agents,
# a logger and a sim killed and restarted, hot swaps and parameter changes; memory only for gross leaks.
add_test(NAME soak_short COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/soak.py --seconds 60 --rss-growth 100)
set_tests_properties(soak_short PROPERTIES LABELS "process" TIMEOUT 300)
lpz_test_domain(soak_short "${LPZ_TEST_ENV}")
