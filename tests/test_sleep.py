# SPDX-License-Identifier: MIT
"""A laptop that sleeps: a process stopped (SIGSTOP) for 2 s and continued (SIGCONT), on loopback, with
both vendors. Real processes, a real-time lockstep run of a ShortCircuit (x_{k+1} = y_k, so the sensors
show the motors the robot got).

- The agent sleeps: the sim declares it lost within its motors' 500 ms lease and gives the robot zero
  motors; the agent, woken, notices it slept, answers none of the frames of the time it was away, asks
  to drive the robot again and drives it from a later step. The logger accounts for every frame
  (exit 0, `lpz_log check` passes), no motor frame holds a NaN.
- The sim sleeps: it says so when it wakes, blames no agent for the time it was away (no agent lost, no
  motor timeout), and the run goes on with every step answered once."""

import math
import os
import re
import subprocess
import sys
import time
import unittest
import signal

from lpztest import AGENT, LOGGER, LPZ_LOG, SIM, ProcessTest, frames, log_seconds, seconds_of_day

STEPS = 700            # at 100 steps/s in real time: 7 s
SLEEP = 2.0            # seconds stopped
LOST_WITHIN = 1.5      # the lease is 0.5 s; the rest is room for a loaded machine


class Sleep(ProcessTest):
    def start_run(self, sim_dds, agent_dds):
        cfg = self.config(steps=STEPS)
        cfg["sim"]["realtime_factor"] = 1
        path = self.write_config(cfg)
        logger = self.start("logger", [LOGGER, "--config", path, "--dds", sim_dds])
        agent = self.start("agent", [AGENT, "--config", path, "--agent", "sox0", "--dds", agent_dds])
        sim = self.start("sim", [SIM, "--config", path, "--dds", sim_dds])
        deadline = time.time() + 60
        while "running in lockstep" not in sim.output():
            self.assertLess(time.time(), deadline, sim.output())
            self.assertIsNone(sim.proc.poll(), sim.output())
            time.sleep(0.05)
        time.sleep(1.5)
        return cfg, logger, agent, sim

    def sleep(self, proc):
        """SIGSTOP, SLEEP seconds, SIGCONT; returns the time of day it was stopped."""
        os.kill(proc.proc.pid, signal.SIGSTOP)
        stopped = seconds_of_day()
        try:
            time.sleep(SLEEP)
        finally:
            os.kill(proc.proc.pid, signal.SIGCONT)
        return stopped

    def finish(self, cfg, logger, agent, sim):
        """All three end well; the recording checks clean and holds every sensor step, no NaN motor."""
        self.assertEqual(sim.wait(120), 0, sim.output())
        self.assertEqual(agent.wait(30), 0, agent.output())
        self.assertEqual(logger.wait(30), 0, "the recording lost frames:\n" + logger.output())
        db = cfg["logger"]["database"]
        check = subprocess.run([LPZ_LOG, "check", "--db", db], capture_output=True, text=True)
        self.assertEqual(check.returncode, 0, check.stdout + check.stderr)
        s_steps, _, x = frames(db, "sensors", "sc0")
        m_steps, _, y = frames(db, "motors", "sc0")
        self.assertEqual(sorted(set(s_steps)), list(range(STEPS)), "every sensor step recorded")
        self.assertFalse([k for k, v in zip(m_steps, y) if any(math.isnan(a) for a in v)], "a NaN motor")
        return dict(zip(s_steps, x)), dict(zip(m_steps, y))

    def check_agent_sleeps(self, sim_dds, agent_dds):
        cfg, logger, agent, sim = self.start_run(sim_dds, agent_dds)
        stopped = self.sleep(agent)
        x, y = self.finish(cfg, logger, agent, sim)
        out = sim.output()
        lost_line = next((l for l in out.splitlines() if "lost agent sox0 of robot sc0" in l), None)
        self.assertIsNotNone(lost_line, "asleep longer than the lease: declared lost\n" + out[-3000:])
        lost_at = int(re.search(r"at step (\d+)", lost_line).group(1))
        latency = log_seconds(lost_line) - stopped
        self.assertLess(latency, LOST_WITHIN, f"declared lost {latency:.3f} s after the agent stopped")
        again = re.search(r"agent sox0 drives sc0 from step (\d+)", out.split("lost agent sox0")[1])
        self.assertTrue(again, "the agent drives again after it woke:\n" + out[-3000:])
        again_at = int(again.group(1))
        self.assertGreater(again_at, lost_at)
        # The agent knew why: it slept, and asked again.
        self.assertRegex(agent.output(), r"did not run for \d+\.\d s")
        self.assertIn(f"driving sc0 again from step {again_at}", agent.output())
        # Zero motors from the step the agent was lost (the sensors of the next step show them) until
        # the agent drives again; and no answer of the agent for a step it did not drive.
        free = range(lost_at + 1, again_at + 1)
        self.assertTrue(all(v == [0.0, 0.0] for k, v in x.items() if k in free), "zero motors while free")
        answered = sorted(k for k in y if lost_at < k < again_at)
        self.assertEqual(answered, [], "the woken agent answered frames of a robot it did not drive")
        self.assertTrue(any(v != [0.0, 0.0] for k, v in x.items() if k > again_at + 1), "driven again")
        print(f"\n{agent_dds} agent asleep {SLEEP} s, {sim_dds} sim: declared lost after {latency:.3f} s (step "
              f"{lost_at}), driven again from step {again_at}", file=sys.stderr)

    def check_sim_sleeps(self, sim_dds, agent_dds):
        cfg, logger, agent, sim = self.start_run(sim_dds, agent_dds)
        self.sleep(sim)
        x, y = self.finish(cfg, logger, agent, sim)
        out = sim.output()
        self.assertRegex(out, r"sim_server did not run for \d+\.\d s")
        self.assertNotIn("lost agent", out, "the agent is not blamed for the sim's sleep")
        self.assertIn(" 0 motor timeouts", out)
        # Every step answered once, by the agent: the run went on as if nothing had happened.
        for k in range(STEPS - 1):
            self.assertEqual(x[k + 1], y[k], f"step {k}")
        print(f"\n{sim_dds} sim asleep {SLEEP} s, {agent_dds} agent: "
              f"{next(l for l in out.splitlines() if 'did not run for' in l).split(': ', 1)[1]}", file=sys.stderr)

    def test_agent_sleeps_fastdds(self):
        self.check_agent_sleeps("fastdds", "fastdds")

    def test_agent_sleeps_cyclone(self):
        self.check_agent_sleeps("cyclone", "cyclone")

    def test_agent_sleeps_mixed(self):
        self.check_agent_sleeps("fastdds", "cyclone")

    def test_sim_sleeps_fastdds(self):
        self.check_sim_sleeps("fastdds", "fastdds")

    def test_sim_sleeps_cyclone(self):
        self.check_sim_sleeps("cyclone", "cyclone")


if __name__ == "__main__":
    unittest.main(argv=sys.argv)
