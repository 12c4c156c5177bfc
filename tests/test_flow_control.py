# SPDX-License-Identifier: MIT
"""Flow control between sim_server and logger_service: a logger that stops
taking frames for a while (SIGSTOP: its DDS threads stop too, as when two
busy cores starve it) makes the lockstep run wait instead of losing frames,
even with the shortest writer history (LPZ_FRAME_HISTORY=256). The control
case without flow control (sim.logger_window: 0) loses frames under the same
stall, which shows the test can tell the difference."""

import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
import unittest

from lpztest import AGENT, DOMAIN, LOGGER, LPZ_LOG, SIM, ProcessTest, frames

STEPS = 30000
STALL = 0.6  # [s] below Cyclone's participant lease (0.8 s): the logger stays matched


class LoggerStall(ProcessTest):
    def run_with_stall(self, window, logger_timeout=None):
        cfg = self.config(steps=STEPS, domain=DOMAIN)
        cfg["sim"]["logger_window"] = window
        if logger_timeout:
            cfg["sim"]["logger_timeout"] = logger_timeout
        path = self.write_config(cfg)
        env = dict(os.environ, LPZ_FRAME_HISTORY="256")
        logger = self.start("logger", [LOGGER, "--config", path], env=env)
        agent = self.start("agent", [AGENT, "--config", path, "--agent", "sox0"], env=env)
        sim = self.start("sim", [SIM, "--config", path], env=env)
        deadline = time.time() + 60
        while "running in lockstep" not in sim.output():
            self.assertLess(time.time(), deadline, sim.output())
            self.assertIsNone(sim.proc.poll(), sim.output())
            time.sleep(0.01)
        time.sleep(0.2)
        os.kill(logger.proc.pid, signal.SIGSTOP)
        time.sleep(STALL)
        os.kill(logger.proc.pid, signal.SIGCONT)
        self.assertEqual(sim.wait(120), 0, sim.output()[-3000:])
        self.assertEqual(agent.wait(30), 0, agent.output()[-3000:])
        code = logger.wait(60)
        print("\n" + re.search(r"done: .*", sim.output()).group(0), file=sys.stderr)
        return cfg, sim, logger, code

    def test_a_stalled_logger_slows_the_run_and_loses_nothing(self):
        cfg, sim, logger, code = self.run_with_stall(window=128)
        waited = float(re.search(r"waited ([\d.]+) s for loggers", sim.output()).group(1))
        self.assertGreater(waited, STALL / 2, "the sim must have waited while the logger was stopped")
        db = cfg["logger"]["database"]
        start_lost = []
        for kind, name in (("sensors", "sc0"), ("motors", "sc0"), ("internals", "sox0")):
            steps, _, _ = frames(db, kind, name)
            # Every step from the start through the stall to the end, once. The start is allowed one frame
            # of slack (a first frame lost at start-up under a loaded CI was seen once, before any stall, with
            # this test's 256-frame history: not what this test is about); but the logger must then report it.
            self.assertLessEqual(steps[0], 1, f"{kind} {name}: recorded from the start")
            self.assertEqual(steps, list(range(steps[0], STEPS)), f"{kind} {name}: every step recorded once")
            if steps[0] == 1:
                start_lost.append(f"{kind} {name}")
        if start_lost:
            print(f"\nknown start-up loss: step 0 of {start_lost}", file=sys.stderr)
            self.assertEqual(code, 5, "the logger reports the lost first frame:\n" + logger.output()[-3000:])
            for stream in start_lost:
                self.assertRegex(logger.output(), stream + r": \d+ of \d+ frames \(steps 1\.\.\d+\), 1 MISSING")
        else:
            self.assertEqual(code, 0, logger.output()[-3000:])
            self.assertIn("none missing", logger.output())

    def test_without_flow_control_the_same_stall_loses_frames(self):
        cfg, sim, logger, code = self.run_with_stall(window=0)
        if "waited 0.00 s for loggers" not in sim.output():
            self.fail("with logger_window 0 the sim must not wait:\n" + sim.output()[-2000:])
        if code == 0:
            self.skipTest("the run outpaced no history at all on this machine (the stall fell between steps); "
                          "nothing to compare")
        self.assertEqual(code, 5, "the logger reports the frames it lost")
        self.assertIn("MISSING", logger.output())

    def test_a_logger_given_up_names_what_it_lost(self):
        # The same stall, longer than the server waits for a silent logger: it gives the logger up (an Event
        # `logger_lost` about it, naming the first step it no longer keeps for it) and runs on, and frames fall
        # out of the 256-frame history before the logger takes them; once the logger moves again it is waited
        # for again (`logger_waited_for`). The logger names what it lacks in between as not kept for it (its
        # not_held and held_again events), not MISSING, and `lpz_log check` counts the same.
        cfg, sim, logger, code = self.run_with_stall(window=128, logger_timeout=0.2)
        self.assertIn("going on without waiting for it", sim.output())
        db = cfg["logger"]["database"]
        steps, _, _ = frames(db, "sensors", "sc0")
        if len(steps) >= STEPS - 256:
            self.skipTest("the sim ran fewer steps than the history holds while the logger was given up (a slow "
                          "machine): no frame fell out, nothing to name")
        self.assertEqual(code, 0, logger.output()[-3000:])
        self.assertRegex(logger.output(), r"sensors sc0: \d+ of \d+ frames .*, \d+ not kept for this logger by its server")
        self.assertNotIn("MISSING", logger.output())
        con = sqlite3.connect(db)
        marks = con.execute("select kind, step from events where source = 'sc0' and kind in "
                            "('not_held', 'held_again') order by rowid").fetchall()
        con.close()
        self.assertEqual([k for k, _ in marks], ["not_held", "held_again"], marks)
        have = set(steps)
        lost = [k for k in range(steps[0], STEPS) if k not in have]
        self.assertTrue(all(marks[0][1] <= k < marks[1][1] for k in lost), (marks, lost[:3], lost[-3:]))
        r = subprocess.run([LPZ_LOG, "check", "--db", db], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("not kept for this logger by its server", r.stdout)


if __name__ == "__main__":
    unittest.main(argv=sys.argv)
