# SPDX-License-Identifier: MIT
"""A clean stop: SIGINT and SIGTERM sent to each kind of process of a running experiment (sim_server,
controller_agent, logger_service, robot_bridge) end it the way its last step would. The sim publishes its
end (a run_end event, NodeStatus stopped), so its agents and the logger end too; an agent lets its robot go
(the server frees it with zero motors); the logger finishes its recording; the bridge stops the board's
motors. Each case checks every process's exit code and that the recording passes `lpz_log check` with
no frame missing."""

import os
import signal
import sqlite3
import subprocess
import time
import unittest

from lpztest import AGENT, DOMAIN, LOGGER, LPZ_LOG, SIM, ProcessTest, frames
from test_bridge import BRIDGE, EMU, FIRMWARE, neutral, read_pulses, stamper_config, wait_for

SIGNALS = {"sigint": signal.SIGINT, "sigterm": signal.SIGTERM}


class StopTest(ProcessTest):
    def signal(self, proc, sig):
        os.kill(proc.proc.pid, sig)

    def exits(self, proc, what, timeout, codes=(0,)):
        """`proc` ends within `timeout` with one of `codes`; returns how long it took."""
        start = time.monotonic()
        code = proc.wait(timeout)
        self.assertIn(code, codes, f"{what} exited with {code}; log:\n{proc.output()[-3000:]}")
        return time.monotonic() - start

    def running(self, proc, what):
        self.assertIsNone(proc.proc.poll(), f"{what} ended; log:\n{proc.output()[-3000:]}")

    def events(self, kind):
        con = sqlite3.connect(self.db)
        try:
            return con.execute("select source, step, text from events where kind=? order by id", (kind,)).fetchall()
        finally:
            con.close()

    def recording_complete(self, logger):
        self.assertIn("none missing", logger.output(), logger.output()[-3000:])
        self.assertNotIn("MISSING", logger.output())
        check = subprocess.run([LPZ_LOG, "check", "--db", self.db], capture_output=True, text=True, timeout=60)
        self.assertEqual(check.returncode, 0, f"lpz_log check:\n{check.stdout}\n{check.stderr}")


class SimExperiment(StopTest):
    """A ShortCircuit robot, Sox and the logger (no --follow), running until stopped, at 1x real time."""
    on_detach = "zero"  # sim.on_detach: a robot whose agent let it go runs on with zero motors

    def setUp(self):
        super().setUp()
        self.db = os.path.join(self.tmp, "run.sqlite")
        cfg = self.config(steps=0, db=self.db)
        cfg["sim"]["realtime_factor"] = 1
        cfg["sim"]["on_detach"] = self.on_detach
        self.path = self.write_config(cfg)
        self.logger = self.start("logger", [LOGGER, "--config", self.path])
        self.agent = self.start("agent", [AGENT, "--config", self.path, "--agent", "sox0"])
        self.sim = self.start("sim", [SIM, "--config", self.path])
        wait_for(lambda: "running in lockstep" in self.sim.output(), 60, "the sim to start")
        time.sleep(1.5)  # about 150 steps
        for p, what in ((self.sim, "sim"), (self.agent, "agent"), (self.logger, "logger")):
            self.running(p, what)


class StopSim(SimExperiment):
    def stop_sim(self, sig):
        """The sim publishes its end and exits; the agent and the logger follow it."""
        self.signal(self.sim, sig)
        took = self.exits(self.sim, "sim", 10)
        self.assertLess(took, 6, "the sim ends promptly")
        self.assertIn("done:", self.sim.output())
        self.exits(self.agent, "agent", 10)
        self.assertIn("simulation sim0 stopped", self.agent.output())
        self.exits(self.logger, "logger", 15)
        self.recording_complete(self.logger)
        ends = self.events("run_end")
        self.assertEqual([e[0] for e in ends], ["sim0"], "the sim's run_end is recorded")
        self.assertGreater(ends[0][1], 50, "it names the steps done")


class StopAgentWithTheSimWaiting(SimExperiment):
    on_detach = "wait"

    def stop_agent(self, sig):
        """With sim.on_detach: wait the robot halts once its agent let it go, until the sim is stopped too."""
        self.signal(self.agent, sig)
        self.exits(self.agent, "agent", 10)
        wait_for(lambda: self.events("detach"), 10, "the server's detach event in the recording")
        freed = self.events("detach")[0][1]
        time.sleep(1.0)  # 100 steps at 1x, were it running
        self.running(self.sim, "sim")
        self.signal(self.sim, signal.SIGTERM)
        self.exits(self.sim, "sim", 10)
        self.exits(self.logger, "logger", 15)
        self.recording_complete(self.logger)
        steps, _, _ = frames(self.db, "sensors", "sc0")
        self.assertLessEqual(steps[-1], freed + 1, "no step once the robot lost its agent")
        self.assertEqual([e[1] for e in self.events("run_end")], [steps[-1] + 1], "the run ends where it halted")


class StopAgent(SimExperiment):
    def stop_agent(self, sig):
        """The agent lets its robot go (the server frees it, zero motors) and exits; the run goes on."""
        self.signal(self.agent, sig)
        self.exits(self.agent, "agent", 10)
        wait_for(lambda: self.events("detach"), 10, "the server's detach event in the recording")
        self.assertIn("agent sox0 detached from sc0", self.events("detach")[0][2])
        time.sleep(0.5)
        self.running(self.sim, "sim")
        self.running(self.logger, "logger")
        self.signal(self.sim, signal.SIGTERM)
        self.exits(self.sim, "sim", 10)
        self.exits(self.logger, "logger", 15)
        self.recording_complete(self.logger)
        # Zero motors from the detach on: a ShortCircuit senses its last motors (x_{t+1} = y_t).
        freed = self.events("detach")[0][1]
        steps, _, values = frames(self.db, "sensors", "sc0")
        after = [v for step, v in zip(steps, values) if step > freed + 1]
        self.assertGreater(len(after), 10, "the run went on after the detach")
        self.assertTrue(all(x == 0.0 for row in after for x in row), "zero motors once the agent let go")
        before = [v for step, v in zip(steps, values) if step <= freed]
        self.assertTrue(any(x != 0.0 for row in before for x in row), "the agent drove before")


class StopLogger(SimExperiment):
    def stop_logger(self, sig):
        """The logger records what is in flight, sums up and exits; the run goes on without it."""
        self.signal(self.logger, sig)
        took = self.exits(self.logger, "logger", 10)
        self.assertLess(took, 5, "the logger ends promptly")
        self.recording_complete(self.logger)
        # The sim does not wait for it (flow control would, for sim.logger_timeout).
        wait_for(lambda: "logger log0 stopped; going on without waiting for it" in self.sim.output(), 5,
                 "the sim to let the stopped logger go")
        self.running(self.sim, "sim")
        self.running(self.agent, "agent")
        self.signal(self.sim, signal.SIGTERM)
        self.exits(self.sim, "sim", 15)
        self.exits(self.agent, "agent", 10)


class StopAll(SimExperiment):
    def stop_all(self, sig):
        """Ctrl-C in a terminal signals every process at once: each still ends cleanly, the recording whole."""
        for p in (self.logger, self.agent, self.sim):
            self.signal(p, sig)
        self.exits(self.sim, "sim", 10)
        self.exits(self.agent, "agent", 10)
        self.exits(self.logger, "logger", 15)
        self.recording_complete(self.logger)


@unittest.skipUnless(os.path.exists(FIRMWARE) and os.path.exists(EMU), "the firmware and ecb_emu are not built")
class StopBridge(StopTest):
    def setUp(self):
        super().setUp()
        self.db = os.path.join(self.tmp, "run.sqlite")
        self.link = os.path.join(self.tmp, "robot0")
        self.status_path = os.path.join(self.tmp, "emu.status")
        cfg = stamper_config()
        cfg["experiment"]["domain"] = DOMAIN
        cfg["experiment"]["steps"] = 0
        cfg["bridge"].update({"device": self.link, "cycle": 0.02})
        cfg["logger"]["database"] = self.db
        self.path = self.write_config(cfg)
        self.start("emu", [EMU, "--firmware", FIRMWARE, "--pty-link", self.link, "--status-file", self.status_path,
                           "--status-interval-ms", "10"])
        wait_for(lambda: os.path.exists(self.link) and os.path.exists(self.status_path), 10, "the emulator's pty")
        self.logger = self.start("logger", [LOGGER, "--config", self.path])
        self.bridge = self.start("bridge", [BRIDGE, "--config", self.path])
        self.agent = self.start("agent", [AGENT, "--config", self.path, "--agent", "sox0"])
        wait_for(lambda: self.pulses() and not neutral(self.pulses()), 30, "the agent to move the servos")

    def pulses(self):
        return read_pulses(self.status_path)

    def stop_bridge(self, sig):
        """The bridge stops the board's motors (neutral servos) and exits; the agent and the logger follow."""
        self.signal(self.bridge, sig)
        self.exits(self.bridge, "bridge", 10)
        self.assertTrue(neutral(self.pulses()), f"MOTOR_STOP when the bridge ends: {self.pulses()}")
        self.exits(self.agent, "agent", 10)
        self.exits(self.logger, "logger", 15)
        self.recording_complete(self.logger)
        self.assertEqual([e[0] for e in self.events("run_end")], ["bridge0"])


# One test per signal for each case: test_sigint, test_sigterm.
for case, method in ((StopSim, "stop_sim"), (StopAgent, "stop_agent"), (StopAgentWithTheSimWaiting, "stop_agent"),
                     (StopLogger, "stop_logger"),
                     (StopAll, "stop_all"), (StopBridge, "stop_bridge")):
    for name, sig in SIGNALS.items():
        setattr(case, f"test_{name}", (lambda m, s: lambda self: getattr(self, m)(s))(method, sig))

if __name__ == "__main__":
    unittest.main()
