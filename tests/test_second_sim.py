# SPDX-License-Identifier: MIT
"""A second experiment started by mistake in the same DDS domain: the same file again (the same sim
id and robot ids), or another server with the same robot ids. The second sim_server must refuse to
start (exit 3), naming the server that already serves the robot, its host and pid, and the running
experiment must not notice: every step answered once by its agent, no robot freed, no server restart
seen by the agent, the recording whole. Real processes, loopback."""

import os
import re
import socket
import subprocess
import sys
import time
import unittest

from lpztest import AGENT, LOGGER, LPZ_LOG, SIM, ProcessTest, frames

STEPS = 500  # at 100 steps/s: 5 s, the second server comes and goes meanwhile


class SecondExperiment(ProcessTest):
    def check(self, first_dds, second_dds, second_args=()):
        cfg = self.config(steps=STEPS)
        cfg["sim"]["realtime_factor"] = 1
        path = self.write_config(cfg)
        logger = self.start("logger", [LOGGER, "--config", path, "--dds", first_dds])
        agent = self.start("agent", [AGENT, "--config", path, "--agent", "sox0", "--dds", first_dds])
        sim = self.start("sim", [SIM, "--config", path, "--dds", first_dds])
        deadline = time.time() + 60
        while "running in lockstep" not in sim.output():
            self.assertLess(time.time(), deadline, sim.output())
            self.assertIsNone(sim.proc.poll(), sim.output())
            time.sleep(0.05)
        time.sleep(0.5)
        # The same file again, in another folder (its own database: the first one's is locked anyway).
        cfg2 = dict(cfg, logger=dict(cfg["logger"], database=os.path.join(self.tmp, "second.sqlite")))
        second = self.start("second", [SIM, "--config", self.write_config(cfg2, "second.yaml"), "--dds", second_dds,
                                       *second_args])
        self.assertEqual(second.wait(30), 3, second.output())
        self.assertIsNone(sim.proc.poll(), "the first sim still runs")
        said = second.output()
        self.assertRegex(said, rf"robot sc0 is already served by sim0 on host {re.escape(socket.gethostname())} "
                               rf"\(pid {sim.proc.pid}\) in DDS domain {cfg['experiment']['domain']}; not starting")
        self.assertNotIn("serving ShortCircuit", said, "it announced nothing")

        self.assertEqual(sim.wait(60), 0, sim.output())
        self.assertEqual(agent.wait(30), 0, agent.output())
        self.assertEqual(logger.wait(30), 0, logger.output())
        for line in ("lost agent", "no motors for step", "detached"):
            self.assertNotIn(line, sim.output())
        self.assertIn(" 0 motor timeouts", sim.output())
        for line in ("restarted", "freed", "asking to drive it again"):
            self.assertNotIn(line, agent.output(), "the agent noticed the second server")
        db = cfg["logger"]["database"]
        check = subprocess.run([LPZ_LOG, "check", "--db", db], capture_output=True, text=True)
        self.assertEqual(check.returncode, 0, check.stdout + check.stderr)
        steps, _, x = frames(db, "sensors", "sc0")
        m_steps, _, y = frames(db, "motors", "sc0")
        self.assertEqual(steps, list(range(STEPS)), "every step once")
        self.assertEqual(m_steps, list(range(STEPS)))
        for k in range(STEPS - 1):
            self.assertEqual(x[k + 1], y[k], f"step {k}")
        print(f"\nsecond {second_dds} sim next to a {first_dds} experiment: {said.strip().splitlines()[-1]}",
              file=sys.stderr)

    def test_same_file_twice_fastdds(self):
        self.check("fastdds", "fastdds")

    def test_same_file_twice_cyclone(self):
        self.check("cyclone", "cyclone")

    def test_same_file_twice_mixed(self):
        self.check("cyclone", "fastdds")

    def test_another_server_of_the_same_robots(self):
        self.check("fastdds", "cyclone", ("--id", "sim1"))


if __name__ == "__main__":
    unittest.main(argv=sys.argv)
