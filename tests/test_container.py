# SPDX-License-Identifier: MIT
"""Agents and a logger in the sim_server's process (`sim_server --agents all
--logger`): the same lockstep run as with separate processes gives the same
recording, bit for bit; the hosted components are nodes like any other to
other processes (`lpz list`), a remote agent can take a hosted agent's robot
over, a remote logger can record alongside the hosted one, a remote agent's
death is noticed as between processes, a stop request (SIGTERM) ends
everything cleanly with nothing missing, and a sweep runs each run this way
(by default in a worker process that runs one run after another) with the
same results. Real processes, loopback."""

import copy
import os
import re
import signal
import subprocess
import sys
import time
import unittest

import yaml

from lpztest import AGENT, BUILD_DIR, DOMAIN, LOGGER, LPZ_LOG, SIM, SOURCE_DIR, ProcessTest, frames

LPZ = os.path.join(BUILD_DIR, "common", "lpz")
TABLES = (("sensors", "nimm2"), ("motors", "nimm2"), ("internals", "sox0"), ("pose", "nimm2"))


def wait_for(proc, pattern, timeout):
    start = time.time()
    while time.time() - start < timeout:
        if re.search(pattern, proc.output()):
            return
        time.sleep(0.02)
    raise AssertionError(f"'{pattern}' not seen within {timeout} s in:\n{proc.output()[-3000:]}")


def node_row(listing, node_id):
    for line in listing.splitlines():
        fields = line.split()
        if fields and fields[0] == node_id:
            return fields
    return None


class ContainerTest(ProcessTest):
    def twowheeled(self, steps, db_name="run.sqlite", rtf=0):
        with open(os.path.join(SOURCE_DIR, "configs", "twowheeled_sox.yaml")) as f:
            cfg = yaml.safe_load(f)
        cfg["experiment"]["steps"] = steps
        cfg["experiment"]["domain"] = DOMAIN
        cfg["sim"]["realtime_factor"] = rtf
        cfg["logger"]["database"] = os.path.join(self.tmp, db_name)
        return cfg

    def container(self, path, name="container", extra=()):
        return self.start(name, [SIM, "--config", path, "--agents", "all", "--logger"] + list(extra))

    def assert_clean_end(self, proc, steps=None):
        self.assertEqual(proc.wait(120), 0, proc.output()[-3000:])
        out = proc.output()
        if steps is not None:
            self.assertIn(f"done: {steps} steps", out)
        self.assertIn("0 motor timeouts", out)
        self.assertIn("none missing", out)


class SameRecording(ContainerTest):
    """The experiment both ways, in lockstep: identical sensor, motor, internals and pose tables."""

    def compare(self, vendor):
        steps = 1500
        separate = self.twowheeled(steps, "separate.sqlite")
        path = self.write_config(separate, "separate.yaml")
        logger = self.start("logger", [LOGGER, "--config", path, "--dds", vendor])
        agent = self.start("agent", [AGENT, "--config", path, "--agent", "sox0", "--dds", vendor])
        sim = self.start("sim", [SIM, "--config", path, "--dds", vendor])
        self.assertEqual(sim.wait(120), 0, sim.output()[-3000:])
        self.assertEqual(agent.wait(30), 0, agent.output()[-3000:])
        self.assertEqual(logger.wait(30), 0, logger.output()[-3000:])
        self.assertIn("none missing", logger.output())

        one = self.twowheeled(steps, "one.sqlite")
        box = self.container(self.write_config(one, "one.yaml"), extra=["--dds", vendor])
        self.assert_clean_end(box, steps)
        out = box.output()
        self.assertIn("[sox0] info: simulation sim0 stopped after 1500 steps; 1500 steps answered", out)

        for kind, name in TABLES:
            a = frames(separate["logger"]["database"], kind, name)
            b = frames(one["logger"]["database"], kind, name)
            self.assertEqual(a[0], list(range(steps)), f"{kind} {name}: every step, separate processes")
            self.assertEqual(b[0], list(range(steps)), f"{kind} {name}: every step, one process")
            self.assertEqual(a, b, f"{kind} {name}: the recordings differ")  # floats compared exactly
        # The robot moved: a recording of zeros would match trivially.
        _, _, y = frames(one["logger"]["database"], "motors", "nimm2")
        self.assertGreater(max(abs(v) for row in y for v in row), 0.1)

    def test_cyclone(self):
        self.compare("cyclone")

    def test_fastdds(self):
        self.compare("fastdds")


class Remote(ContainerTest):
    """The hosted components as other processes see them and join them."""

    def lpz(self, path, *args, timeout=30):
        return subprocess.run([LPZ, "--config", path] + list(args), capture_output=True, text=True, timeout=timeout)

    def test_list_sees_the_hosted_components(self):
        path = self.write_config(self.twowheeled(0, rtf=5))
        box = self.container(path)
        wait_for(box, r"running in lockstep", 30)
        r = self.lpz(path, "list")
        self.assertEqual(r.returncode, 0, r.stderr)
        for node, role in (("sim0", "sim"), ("sox0", "agent"), ("log0", "logger")):
            row = node_row(r.stdout, node)
            self.assertIsNotNone(row, f"{node} missing in:\n{r.stdout}")
            self.assertEqual(row[1:3], [role, "running"], r.stdout)
        robot = node_row(r.stdout.split("Robots")[1], "nimm2")
        self.assertIn("sox0", robot, "nimm2 is driven by the hosted sox0")
        echo = self.lpz(path, "echo", "motors", "nimm2", "--count", "3")
        self.assertEqual(echo.returncode, 0, echo.stderr)
        self.assertEqual(len(re.findall(r"^step \d+ .*wheel_left=", echo.stdout, re.M)), 3,
                         "the hosted agent's motor frames reach another process:\n" + echo.stdout)
        self.assertEqual(self.lpz(path, "sim", "quit").returncode, 0)
        self.assert_clean_end(box)

    def test_stop_request_ends_every_component_cleanly(self):
        path = self.write_config(self.twowheeled(0, rtf=5))
        box = self.container(path)
        wait_for(box, r"running in lockstep", 30)
        time.sleep(0.5)
        box.proc.send_signal(signal.SIGTERM)
        self.assert_clean_end(box)
        out = box.output()
        self.assertRegex(out, r"\[sox0\] info: simulation sim0 stopped after \d+ steps")
        steps = int(re.search(r"done: (\d+) steps", out).group(1))
        self.assertGreater(steps, 100)
        m_steps, _, _ = frames(os.path.join(self.tmp, "run.sqlite"), "motors", "nimm2")
        self.assertEqual(m_steps, list(range(steps)), "every step up to the stop recorded")

    def test_remote_agent_takes_a_hosted_agents_robot_over(self):
        cfg = self.twowheeled(3000, rtf=4)
        path = self.write_config(cfg)
        box = self.container(path)
        wait_for(box, r"running in lockstep", 30)
        time.sleep(0.5)
        remote = self.start("remote", [AGENT, "--config", path, "--agent", "sox0", "--id", "remote", "--take-over"])
        wait_for(box, r"agent remote took nimm2 over from sox0", 20)
        wait_for(box, r"\[sox0\] info: robot nimm2 was taken over by remote", 10)
        self.assert_clean_end(box, 3000)
        self.assertEqual(remote.wait(30), 0, remote.output()[-3000:])
        self.assertIn("simulation sim0 stopped after 3000 steps", remote.output())
        check = subprocess.run([LPZ_LOG, "check", "--db", cfg["logger"]["database"]], capture_output=True, text=True)
        self.assertEqual(check.returncode, 0, check.stdout + check.stderr)
        self.assertRegex(check.stdout, r"OK\s+motors:nimm2 ")
        m_steps, _, _ = frames(cfg["logger"]["database"], "motors", "nimm2")
        self.assertEqual(sorted(set(m_steps)), list(range(3000)), "both agents' answers recorded, none missing")

    def test_a_killed_remote_agent_is_noticed_as_between_processes(self):
        """sim and logger in one process, the agent in another: its SIGKILL is noticed within the liveliness
        lease, the robot freed as lost, a new agent drives it, and the recording misses nothing."""
        cfg = self.twowheeled(4000, rtf=4)
        path = self.write_config(cfg)
        box = self.start("container", [SIM, "--config", path, "--logger"])
        victim = self.start("victim", [AGENT, "--config", path, "--agent", "sox0", "--id", "victim"])
        wait_for(box, r"running in lockstep", 30)
        time.sleep(0.5)
        victim.kill()
        start = time.time()
        wait_for(box, r"lost agent victim of robot nimm2", 5)
        self.assertLess(time.time() - start, 1.0, "the dead agent must be noticed within 1 s")
        heir = self.start("heir", [AGENT, "--config", path, "--agent", "sox0", "--id", "heir"])
        wait_for(box, r"agent heir drives nimm2", 20)
        self.assert_clean_end(box, 4000)
        self.assertEqual(heir.wait(30), 0, heir.output()[-3000:])

    def test_remote_logger_records_alongside(self):
        cfg = self.twowheeled(2000, rtf=4)
        path = self.write_config(cfg)
        remote_db = os.path.join(self.tmp, "remote.sqlite")
        remote = self.start("remote_logger", [LOGGER, "--config", path, "--id", "log1", "--db", remote_db])
        wait_for(remote, r"recording run 1", 30)
        box = self.container(path)
        self.assert_clean_end(box, 2000)
        self.assertEqual(remote.wait(30), 0, remote.output()[-3000:])
        self.assertIn("none missing", remote.output())
        for kind, name in TABLES:
            hosted = frames(cfg["logger"]["database"], kind, name)
            self.assertEqual(hosted[0], list(range(2000)), f"{kind} {name}")
            self.assertEqual(frames(remote_db, kind, name), hosted, f"{kind} {name}: the remote logger's copy")


class Sweep(ContainerTest):
    """A sweep runs its runs in sim_server workers by default (one process for many runs), or one
    process per run (container); both tables equal the process-per-component way's."""

    def test_worker_is_the_default_and_gives_the_same_table(self):
        from test_sweep import METRIC_COLUMNS, SweepTest, sweep_doc
        helper = SweepTest()
        helper.tmp = self.tmp
        path = helper.write_sweep(sweep_doc({"agents[0].controller.params.epsC": [0.05, 0.2]}, [1, 2], steps=300))
        tables = {}
        for label, mode, args in (("default", "worker", []), ("container", "container", ["--mode", "container"]),
                                  ("separate", "separate", ["--mode", "separate"])):
            out = os.path.join(self.tmp, label)
            r = helper.run_sweep(path, out, "--jobs", "2", *args)
            self.assertIn(f"({mode} mode, 2 at a time)", r.stdout)
            tables[label] = helper.table(out)
            self.assertEqual({row["status"] for row in tables[label]}, {"ok"}, r.stdout)
            run_dir = os.path.join(out, tables[label][0]["run_id"])
            logs = sorted(n for n in os.listdir(run_dir) if n.endswith(".log"))
            self.assertEqual(logs, ["agent_sox0.log", "logger_service.log", "sim_server.log"] if mode == "separate"
                             else ["sim_server.log"], label)
            self.assertFalse(os.path.exists(os.path.join(out, "batches")), f"{label}: no scratch left")
        for label in ("default", "container"):
            with open(os.path.join(self.tmp, label, tables[label][0]["run_id"], "sim_server.log")) as f:
                self.assertIn("[sox0] info: simulation sim0 stopped after 300 steps", f.read())
        self.assertEqual(len(tables["default"]), 4)
        for other in ("container", "separate"):
            for a, b in zip(tables["default"], tables[other]):
                self.assertEqual(a["run_id"], b["run_id"])
                for column in METRIC_COLUMNS:
                    self.assertEqual(a[column], b[column], f"{a['run_id']} {column} ({other})")


class BadArguments(ContainerTest):
    def test_unknown_agent(self):
        path = self.write_config(self.twowheeled(10))
        r = subprocess.run([SIM, "--config", path, "--agents", "sox0,zz"], capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 2)
        self.assertIn("no agent 'zz'", r.stderr)

    def test_db_without_logger(self):
        path = self.write_config(self.twowheeled(10))
        r = subprocess.run([SIM, "--config", path, "--db", "x.sqlite"], capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--db names the database of --logger", r.stderr)


if __name__ == "__main__":
    unittest.main(argv=sys.argv)
