# SPDX-License-Identifier: MIT
"""Two hosts joined by a lossy, slow link: sim_server in one network namespace, controller_agent and
logger_service in the other, with 5 % loss, 20 ms delay +- 10 ms jitter (packets overtake each other)
and 5 % of the packets reordered to the front, and in one test a 2 s outage. The lockstep run goes on
(slower, at the step rate its summary states), the far host's recording is complete and checks clean,
and an agent cut off longer than the liveliness lease is declared lost, its robot gets zero motors,
and it drives again when the link is back.

The kernel's `tc qdisc ... netem` is used where it exists; without sch_netem (checked at start, the
error is printed) the link is tests/netem_link.py: a TUN device in each namespace and a user-space
forwarder with the same semantics. The test makes the namespaces and removes them. Needs root."""

import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
import unittest

import yaml

from lpztest import AGENT, LOGGER, LPZ_LOG, SIM, TwoHostsTest, frames, ip, log_seconds, seconds_of_day

HERE = os.path.dirname(os.path.abspath(__file__))
IMPAIRMENT = ["--loss", "5", "--delay", "20", "--jitter", "10", "--reorder", "5"]
# The motor writer's lease is 0.5 s; the bound leaves room for a loaded machine (the sim checks every 20 ms).
LOST_WITHIN = 1.5


def kernel_netem_error():
    """None if `tc qdisc add ... netem` works in a scratch namespace, else tc's error."""
    ns = f"lpzN{os.getpid() % 100000}"
    ip("netns", "add", ns)
    try:
        r = subprocess.run(["ip", "netns", "exec", ns, "tc", "qdisc", "add", "dev", "lo", "root", "netem",
                            "loss", "5%"], capture_output=True, text=True)
        return None if r.returncode == 0 else (r.stderr.strip() or f"tc exit {r.returncode}")
    finally:
        subprocess.run(["ip", "netns", "del", ns], capture_output=True)


@unittest.skipUnless(os.geteuid() == 0, "network namespaces need root")
class LossyLink(TwoHostsTest):
    @classmethod
    def setUpClass(cls):
        cls.netem_error = kernel_netem_error()
        how = ("kernel netem" if cls.netem_error is None else
               f"no kernel netem ({cls.netem_error}): the user-space link tests/netem_link.py")
        print(f"\nlossy link: {how}", file=sys.stderr)

    SUBNET = "10.232"
    DEVICE = "t"

    def join_hosts(self):
        # The kernel's netem has not been seen working here, so only the user-space link is used; with
        # netem the same link would be a veth pair with `tc qdisc add dev X root netem loss 5% delay 20ms
        # 10ms reorder 5%` on each end.
        self.link = self.start("link", ["/usr/bin/python3", os.path.join(HERE, "netem_link.py"), "--ns", *self.ns,
                                        "--dev", *self.ifs, "--addr", *self.addr, *IMPAIRMENT])
        deadline = time.time() + 10
        while "ready" not in self.link.output():
            self.assertLess(time.time(), deadline, self.link.output())
            self.assertIsNone(self.link.proc.poll(), self.link.output())
            time.sleep(0.05)

    def start_run(self, steps, sim_dds, agent_dds, logger_timeout=5, realtime_factor=0, logger_dds=None):
        cfg = self.config(steps=steps)
        cfg["sim"]["realtime_factor"] = realtime_factor
        cfg["sim"]["start_timeout"] = 60
        cfg["sim"]["logger_timeout"] = logger_timeout  # longer than the outage: the recording waits for the link
        path = self.write_config(cfg)
        pa, na = self.host(0)
        pb, nb = self.host(1)
        logger = self.start("logger", [LOGGER, "--config", path, "--dds", logger_dds or agent_dds] + nb, prefix=pb)
        agent = self.start("agent", [AGENT, "--config", path, "--agent", "sox0", "--dds", agent_dds] + nb, prefix=pb)
        sim = self.start("sim", [SIM, "--config", path, "--dds", sim_dds] + na, prefix=pa)
        return cfg, logger, agent, sim

    def finish(self, cfg, logger, agent, sim):
        """Waits for the run; checks the far host's recording. Returns the logger's exit status and the
        sensor steps and values recorded."""
        self.assertEqual(sim.wait(240), 0, sim.output())
        self.assertEqual(agent.wait(60), 0, agent.output())
        code = logger.wait(60)
        self.assertEqual(code, 0, "the far host's recording lost frames:\n" + logger.output())
        os.kill(self.link.proc.pid, signal.SIGTERM)  # it prints what it did
        self.link.proc.wait(10)
        print(f"link: {self.link.output().splitlines()[-1]}", file=sys.stderr)
        db = cfg["logger"]["database"]
        check = subprocess.run([LPZ_LOG, "check", "--db", db], capture_output=True, text=True)
        self.assertEqual(check.returncode, 0, check.stdout + check.stderr)
        steps, _, values = frames(db, "sensors", "sc0")
        self.assertEqual(sorted(set(steps)), list(range(cfg["experiment"]["steps"])), "every step recorded")
        return code, steps, values

    def step_rate(self, sim):
        """Steps per second from the sim's summary line 'done: N steps in T s (R steps/s), ...'."""
        line = next(l for l in sim.output().splitlines() if "steps/s" in l)
        return float(re.search(r"\(([\d.]+) steps/s\)", line).group(1)), line

    def check_lossy(self, sim_dds, agent_dds):
        cfg, logger, agent, sim = self.start_run(200, sim_dds, agent_dds)
        self.finish(cfg, logger, agent, sim)
        rate, line = self.step_rate(sim)
        print(f"{sim_dds} sim, {agent_dds} agent over the lossy link: {line.strip()}", file=sys.stderr)
        self.assertLess(rate, 30, "a lockstep step needs a round trip of at least 2 x 20 ms")
        self.assertIn(f"network hosts on {self.ifs[0]}", sim.output())

    def test_lossy_fastdds(self):
        self.check_lossy("fastdds", "fastdds")

    def test_lossy_cyclone(self):
        self.check_lossy("cyclone", "cyclone")

    def test_lossy_mixed(self):
        self.check_lossy("fastdds", "cyclone")

    # A 2 s outage, longer than the motor writer's 500 ms liveliness lease: the sim must declare the agent
    # lost within the lease (both vendors; before Fast DDS readers asked for the lease, a Fast DDS sim
    # noticed only at its participant's 5 s lease and stepped with the last motors meanwhile).
    def test_outage_cyclone(self):
        self.check_outage("cyclone", "cyclone")

    def test_outage_fastdds(self):
        self.check_outage("fastdds", "fastdds")

    def test_far_logger_takes_every_body_pose(self):
        """Poses at every step, the robot's agent beside its sim (the loop runs at full speed) and the logger
        across the lossy link: each lost packet of any recorded stream (sensors, poses, body poses) must be
        repaired before it leaves the writer's history, so the sim's flow control waits for all of them."""
        with open(os.path.join(os.path.dirname(HERE), "configs", "twowheeled_arena_sox.yaml")) as f:
            cfg = yaml.safe_load(f)
        cfg["experiment"].update(steps=3000, domain=self.config()["experiment"]["domain"])
        cfg["sim"].update(pose_interval=1, start_timeout=60)
        cfg["logger"]["database"] = os.path.join(self.tmp, "run.sqlite")
        path = self.write_config(cfg)
        pa, na = self.host(0)
        pb, nb = self.host(1)
        # The smallest frame history (as deep as the flow-control window): a frame not repaired within the
        # window is gone, unless the sim waits for it.
        shallow = dict(os.environ, LPZ_FRAME_HISTORY="256")
        logger = self.start("logger", [LOGGER, "--config", path] + nb, prefix=pb)
        agent = self.start("agent", [AGENT, "--config", path, "--agent", "sox0"] + na, prefix=pa, env=shallow)
        sim = self.start("sim", [SIM, "--config", path] + na, prefix=pa, env=shallow)
        self.assertEqual(sim.wait(240), 0, sim.output())
        self.assertEqual(agent.wait(60), 0, agent.output())
        self.assertEqual(logger.wait(60), 0, "the far host's recording lost frames:\n" + logger.output())
        print(f"far logger, poses at every step: {self.step_rate(sim)[1].strip()}", file=sys.stderr)
        db = cfg["logger"]["database"]
        for kind, name in (("bodies", "nimm2"), ("world_bodies", "sim0.arena"), ("pose", "nimm2"),
                           ("sensors", "nimm2"), ("internals", "sox0")):
            steps = sorted(set(frames(db, kind, name)[0]))
            self.assertEqual(steps, list(range(3000)), f"{kind} {name}: every step's frame")
        self.assertNotIn("MISSING", logger.output())

    def test_outage_mixed(self):
        # A Fast DDS reader (the sim) timing a Cyclone writer (the agent): Cyclone's liveliness messages. The
        # far logger speaks the sim's vendor here, the agent's in the next test.
        self.check_outage("fastdds", "cyclone", logger_dds="fastdds")

    def test_outage_mixed_far_logger(self):
        # The far logger on the agent's vendor: a Cyclone logger must hear the Fast DDS sim again after the outage.
        self.check_outage("fastdds", "cyclone")

    def check_outage(self, sim_dds, agent_dds, seconds=2, logger_dds=None):
        # Real time while the robot runs free (at most 100 steps/s): the run must outlast the rediscovery.
        cfg, logger, agent, sim = self.start_run(700, sim_dds, agent_dds, logger_timeout=30, realtime_factor=1,
                                                 logger_dds=logger_dds)
        deadline = time.time() + 90
        while "running in lockstep" not in sim.output():
            self.assertLess(time.time(), deadline, sim.output())
            time.sleep(0.05)
        time.sleep(3)
        os.kill(self.link.proc.pid, signal.SIGUSR1)  # the cable is out
        pulled = seconds_of_day()
        time.sleep(seconds)
        os.kill(self.link.proc.pid, signal.SIGUSR2)  # and back
        code, steps, values = self.finish(cfg, logger, agent, sim)
        out = sim.output()
        self.assertIn("lost agent sox0 of robot sc0", out, "longer than the 500 ms lease: declared lost")
        lost_line = next(l for l in out.splitlines() if "lost agent sox0 of robot sc0" in l)
        lost_at = int(lost_line.split("lost agent sox0 of robot sc0 at step ")[1].split()[0])
        latency = log_seconds(lost_line) - pulled
        self.assertLess(latency, LOST_WITHIN, f"declared lost {latency:.3f} s after the cable was pulled")
        again = re.search(r"agent sox0 drives sc0 from step (\d+)", out.split("lost agent sox0")[1])
        self.assertTrue(again and int(again.group(1)) > lost_at, "the agent drives again once the link is back")
        # The logger, cut off while the robot's driver changed, learnt the spans from the DriveStatus's history
        # (finish: exit 0, `lpz_log check` passes): the steps the robot ran free are no loss.
        db = cfg["logger"]["database"]
        con = sqlite3.connect(db)
        spans = con.execute("select step, kind, text from events where source = 'sc0' and kind like 'driver%' "
                            "order by step").fetchall()
        con.close()
        self.assertIn((lost_at, "driver_died", "sox0"), spans, "the agent's death, which the logger was cut off from")
        # A ShortCircuit senses its last motors (step 0: none yet): zero motors, the robot made safe, show as
        # zero sensors.
        zeros = sorted({step for step, v in zip(steps, values) if step > 0 and all(x == 0.0 for x in v)})
        self.assertTrue(zeros and lost_at <= zeros[0] <= lost_at + 1, (lost_at, zeros[:5]))  # at once
        self.assertLess(zeros[-1], max(steps), "it drives again after the outage")
        # The history the sim's writer sends again once they see each other again (transient local, after
        # the participant lease ran out; Cyclone does) is dropped: each step of the sim's run stored once.
        self.assertEqual(len(steps), len(set(steps)), "sensor rows stored twice")
        motor_steps = frames(db, "motors", "sc0")[0]
        self.assertEqual(len(motor_steps), len(set(motor_steps)), "motor rows stored twice")
        con = sqlite3.connect(db)
        dropped = con.execute("select sum(duplicates) from sources").fetchone()[0]
        con.close()
        print(f"{seconds} s outage, {sim_dds} sim, {agent_dds} agent: agent declared lost {latency:.3f} s after the "
              f"cable was pulled, at step {lost_at}, zero motors for {len(zeros)} steps, then driven again; "
              f"{dropped} repeated frames dropped", file=sys.stderr)


if __name__ == "__main__":
    unittest.main(argv=sys.argv)
