# SPDX-License-Identifier: MIT
"""Late joiners: a sim_server that already serves its robot, and an agent and
a logger started seconds later, still learn the robot's description (kind,
sensor and motor names) from the TRANSIENT_LOCAL description topic."""

import os
import signal
import sqlite3
import subprocess
import sys
import time
import unittest

from lpztest import AGENT, LOGGER, LPZ_LOG, SIM, ProcessTest, frames


class LateJoin(ProcessTest):
    def check(self, sim_dds, agent_dds):
        cfg = self.config(steps=300)
        path = self.write_config(cfg)
        sim = self.start("sim", [SIM, "--config", path, "--dds", sim_dds])
        time.sleep(2.0)  # the description was published long before anyone listened
        logger = self.start("logger", [LOGGER, "--config", path, "--dds", agent_dds])
        time.sleep(1.0)
        agent = self.start("agent", [AGENT, "--config", path, "--agent", "sox0", "--dds", agent_dds])
        self.assertEqual(sim.wait(60), 0, sim.output())
        self.assertEqual(agent.wait(30), 0, agent.output())
        self.assertEqual(logger.wait(30), 0, logger.output())
        self.assertIn("driving sc0 (ShortCircuit) served by sim0", agent.output())
        db = cfg["logger"]["database"]
        steps, _, _ = frames(db, "sensors", "sc0")
        self.assertEqual(steps, list(range(300)))
        con = sqlite3.connect(db)
        names = [r[0] for r in con.execute(
            "select c.name from channels c join sources s on s.id=c.source_id "
            "where s.kind='sensors' order by c.position")]
        con.close()
        self.assertEqual(names, ["x[0]", "x[1]"], "the sensor names come from the robot description")

    def test_cyclone(self):
        self.check("cyclone", "cyclone")

    def test_mixed(self):
        self.check("fastdds", "cyclone")


class LateLogger(ProcessTest):
    """A second logger started while a lockstep run goes on as fast as it can (thousands of steps a
    second), then killed with SIGKILL and started again under its id: each time it joins the running
    server late. It takes the oldest frames of the writers' history first; the server must wait for it
    from then on (it says it joins before that history reaches it), or frames fall out of the history
    while it is still taking them and it records a hole just after its first frames. Its recordings must
    have none, and pass `lpz_log check`."""

    def check(self, dds):
        """It makes its readers of the robots' frames only once the server confirmed its joining (NodeStatus
        joined_robots): the server waits for it before their history reaches it."""
        cfg = self.config(steps=0)
        cfg["sim"]["realtime_factor"] = 0
        cfg["sim"]["logger_timeout"] = 2
        # More robots (no agent: run with zero motors) make the history the late logger takes longer.
        cfg["sim"]["await_agents"] = False
        # An agent's internals are not flow-controlled (docs/logging.md): at full speed on a busy machine every
        # step's would be a second test of that limit.
        cfg["agents"][0]["internals_interval"] = 20
        cfg["sim"]["robots"] += [{"id": f"sc{i}", "kind": "ShortCircuit", "channels": 16} for i in range(1, 8)]
        path = self.write_config(cfg)
        logger = self.start("log0", [LOGGER, "--config", path, "--dds", dds])
        agent = self.start("agent", [AGENT, "--config", path, "--agent", "sox0", "--dds", dds])
        sim = self.start("sim", [SIM, "--config", path, "--dds", dds])
        deadline = time.time() + 60
        while "running in lockstep" not in sim.output():
            self.assertLess(time.time(), deadline, sim.output())
            time.sleep(0.05)
        late_db = os.path.join(self.tmp, "late.sqlite")
        for attempt in range(3):
            time.sleep(1.5)
            late = self.start(f"log1_{attempt}", [LOGGER, "--config", path, "--dds", dds, "--id", "log1",
                                                  "--db", late_db, "--follow"])
            time.sleep(2.0)
            late.proc.send_signal(signal.SIGKILL)
            late.proc.wait(10)
            self.assertNotIn("has not confirmed our joining", late.output(), "the server confirms every joining")
        os.kill(sim.proc.pid, signal.SIGTERM)
        self.assertEqual(sim.wait(60), 0, sim.output())
        self.assertEqual(agent.wait(30), 0, agent.output())
        self.assertEqual(logger.wait(30), 0, logger.output())
        con = sqlite3.connect(late_db)
        runs = [r[0] for r in con.execute("select id from runs order by id")]
        firsts = con.execute("select run_id, kind, first_step, last_step, gaps from sources "
                             "where kind in ('sensors', 'motors') and name = 'sc0' order by run_id, kind").fetchall()
        holes = con.execute("select s.run_id, s.kind, s.name, g.after_step, g.next_step from gaps g "
                            "join sources s on s.id = g.source_id").fetchall()
        con.close()
        self.assertEqual(len(runs), 3)
        self.assertTrue(all(first is not None and first > 0 for _, _, first, _, _ in firsts), firsts)
        self.assertEqual(holes, [], f"the late logger's recordings (run, kind, first, last, gaps): {firsts}")
        for run in runs:
            r = subprocess.run([LPZ_LOG, "check", "--db", late_db, "--run", str(run)], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        print(f"late logger ({dds}), run, kind, first and last step, gaps: {firsts}", file=sys.stderr)

    def test_cyclone(self):
        self.check("cyclone")

    def test_fastdds(self):
        self.check("fastdds")


if __name__ == "__main__":
    unittest.main(argv=sys.argv)
