# SPDX-License-Identifier: MIT
"""Two hosts: sim_server in one network namespace, controller_agent and
logger_service in another, joined by a veth pair, with the `hosts` network
profile (named interface, unicast peers). The test creates the namespaces and
removes them; nothing touches the machine's real interfaces. Needs root."""

import os
import sys
import unittest

from lpztest import AGENT, LOGGER, SIM, TwoHostsTest, frames


@unittest.skipUnless(os.geteuid() == 0, "network namespaces need root")
class TwoHosts(TwoHostsTest):
    def check(self, sim_dds, agent_dds):
        cfg = self.config(steps=500)
        path = self.write_config(cfg)
        pa, na = self.host(0)
        pb, nb = self.host(1)
        logger = self.start("logger", [LOGGER, "--config", path, "--dds", agent_dds] + nb, prefix=pb)
        agent = self.start("agent", [AGENT, "--config", path, "--agent", "sox0", "--dds", agent_dds] + nb, prefix=pb)
        sim = self.start("sim", [SIM, "--config", path, "--dds", sim_dds] + na, prefix=pa)
        self.assertEqual(sim.wait(90), 0, sim.output())
        self.assertEqual(agent.wait(30), 0, agent.output())
        self.assertEqual(logger.wait(30), 0, logger.output())
        self.assertIn("network hosts on " + self.ifs[0], sim.output())
        steps, _, x = frames(cfg["logger"]["database"], "sensors", "sc0")
        _, _, y = frames(cfg["logger"]["database"], "motors", "sc0")
        self.assertEqual(steps, list(range(500)))
        for k in range(499):
            self.assertEqual(x[k + 1], y[k])

    def test_cyclone_across_hosts(self):
        self.check("cyclone", "cyclone")

    def test_fastdds_sim_cyclone_agent_across_hosts(self):
        self.check("fastdds", "cyclone")

    def test_local_profile_cannot_reach_the_other_host(self):
        """The default profile stays on loopback: an agent in the other namespace never finds the robot."""
        cfg = self.config(steps=10)
        cfg["sim"]["start_timeout"] = 4
        path = self.write_config(cfg)
        pa, _ = self.host(0)
        pb, _ = self.host(1)
        sim = self.start("sim", [SIM, "--config", path], prefix=pa)
        agent = self.start("agent", [AGENT, "--config", path, "--agent", "sox0", "--attach-timeout", "3"], prefix=pb)
        self.assertEqual(agent.wait(30), 3, agent.output())
        self.assertIn("found no robot 'sc0'", agent.output())
        self.assertEqual(sim.wait(30), 3, sim.output())


if __name__ == "__main__":
    unittest.main(argv=sys.argv)
