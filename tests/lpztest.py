# SPDX-License-Identifier: MIT
"""Helpers for the process-level tests: build paths, experiment files, real
processes over real DDS. Every test gets its own DDS domain id from ctest
(LPZ_TEST_DOMAIN), so tests can run in parallel without hearing each other,
and every process uses the default loopback-only network profile unless a test
creates network namespaces of its own."""

import copy
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
import unittest

import yaml

SOURCE_DIR = os.environ.get("LPZ_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD_DIR = os.environ.get("LPZ_BUILD_DIR", os.path.join(SOURCE_DIR, "build"))
DOMAIN = int(os.environ.get("LPZ_TEST_DOMAIN", "7"))

SIM = os.path.join(BUILD_DIR, "sim_server", "sim_server")
AGENT = os.path.join(BUILD_DIR, "controller_agent", "controller_agent")
LOGGER = os.path.join(BUILD_DIR, "logger_service", "logger_service")
LPZ_LOG = os.path.join(BUILD_DIR, "logger_service", "lpz_log")


def test_folder(test, prefix):
    """A temporary folder for `test`, removed when the test passed; kept (and
    named on stderr) when it failed, or always with LPZ_KEEP_TMP=1, so that
    the processes' logs and the recording can be looked at."""
    folder = tempfile.mkdtemp(prefix=prefix)

    def clean_up():
        # The result holds the test's failures by now (an _Outcome's own `success` is reset for each clean-up).
        result = getattr(getattr(test, "_outcome", None), "result", None)
        failed = result is not None and any(t is test for t, _ in result.failures + result.errors)
        if not failed and not os.environ.get("LPZ_KEEP_TMP"):
            shutil.rmtree(folder, ignore_errors=True)
        else:
            print(f"\n(kept {folder})", file=sys.stderr)

    test.addCleanup(clean_up)
    return folder


def class_folder(cls, prefix):
    """A temporary folder for a test class, removed after its last test and
    class clean-ups (register it before them: clean-ups run last first)."""
    folder = tempfile.mkdtemp(prefix=prefix)
    if not os.environ.get("LPZ_KEEP_TMP"):
        cls.addClassCleanup(shutil.rmtree, folder, ignore_errors=True)
    return folder


def default_config():
    with open(os.path.join(SOURCE_DIR, "configs", "shortcircuit_sox.yaml")) as f:
        return yaml.safe_load(f)


class Proc:
    """A process of ours, its output kept in a file; killed at the end of the test."""

    def __init__(self, argv, log_path, env=None, prefix=()):
        self.argv = list(prefix) + list(argv)
        self.log_path = log_path
        self._log = open(log_path, "w")
        self.proc = subprocess.Popen(self.argv, stdout=self._log, stderr=subprocess.STDOUT,
                                     env=env or os.environ.copy(), start_new_session=True)

    def wait(self, timeout):
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError(f"{self.argv[0]} did not finish within {timeout} s; log:\n{self.output()[-3000:]}")

    def kill(self, sig=signal.SIGKILL):
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                pass
            self.proc.wait(timeout=10)

    def close(self):
        self.kill()
        self._log.close()

    def output(self):
        if self._log.closed:
            with open(self.log_path) as f:
                return f.read()
        self._log.flush()
        with open(self.log_path) as f:
            return f.read()


class ProcessTest(unittest.TestCase):
    """Base class: a temporary folder, processes cleaned up whatever happens."""

    def setUp(self):
        self.tmp = test_folder(self, "lpztest_")
        self.procs = []

    def tearDown(self):  # before the folder's clean-up: the processes may still write to it
        for p in self.procs:
            p.close()

    def write_config(self, cfg, name="exp.yaml"):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            yaml.safe_dump(cfg, f, sort_keys=False)
        return path

    def start(self, name, argv, env=None, prefix=()):
        p = Proc(argv, os.path.join(self.tmp, name + ".log"), env=env, prefix=prefix)
        self.procs.append(p)
        return p

    def config(self, steps=1000, domain=DOMAIN, db=None):
        cfg = copy.deepcopy(default_config())
        cfg["experiment"]["steps"] = steps
        cfg["experiment"]["domain"] = domain
        cfg["logger"]["database"] = db or os.path.join(self.tmp, "run.sqlite")
        return cfg

    def run_loop(self, cfg, sim_dds, agent_dds, logger_dds=None, timeout=120):
        """logger, agent and sim as three processes; returns their exit codes."""
        path = self.write_config(cfg)
        logger = self.start("logger", [LOGGER, "--config", path, "--dds", logger_dds or sim_dds])
        agent = self.start("agent", [AGENT, "--config", path, "--agent", cfg["agents"][0]["id"], "--dds", agent_dds])
        sim = self.start("sim", [SIM, "--config", path, "--dds", sim_dds])
        codes = {"sim": sim.wait(timeout), "agent": agent.wait(30), "logger": logger.wait(30)}
        for name, p in (("sim", sim), ("agent", agent), ("logger", logger)):
            if codes[name] != 0:
                raise AssertionError(f"{name} exited with {codes[name]}; log:\n{p.output()[-3000:]}")
        return sim, agent, logger


def seconds_of_day(t=None):
    """Local time of day in seconds, as the processes' log lines stamp it (HH:MM:SS.mmm)."""
    t = time.time() if t is None else t
    lt = time.localtime(t)
    return lt.tm_hour * 3600 + lt.tm_min * 60 + lt.tm_sec + t % 1


def log_seconds(line):
    """The time of day of a process's log line ("18:52:12.123 [sim0] info: ..."), in seconds."""
    h, m, s = line.split()[0].split(":")
    return int(h) * 3600 + int(m) * 60 + float(s)


def table(db, kind, name):
    """(column names, rows ordered by step) of one source's table."""
    con = sqlite3.connect(db)
    try:
        (table_name,) = con.execute("select table_name from sources where kind=? and name=?", (kind, name)).fetchone()
        cols = [r[1] for r in con.execute(f'pragma table_info("{table_name}")')]
        rows = con.execute(f'select * from "{table_name}" order by step').fetchall()
    finally:
        con.close()
    return cols, rows


def float32(values):
    """Values as the viewer's frames carry them (float32: body poses, sensor values for the IR rays)."""
    import array
    return array.array("f", values).tolist()


def frames(db, kind, name):
    """(steps, sim_times, value rows) of one source, ordered by step."""
    cols, rows = table(db, kind, name)
    steps = [r[cols.index("step")] for r in rows]
    times = [r[cols.index("sim_time")] for r in rows]
    value_cols = [i for i, c in enumerate(cols) if c not in ("step", "sim_time")]
    return steps, times, [[r[i] for i in value_cols] for r in rows]


def ip(*args):
    """`ip ARGS`, failing with its message."""
    r = subprocess.run(["ip"] + list(args), capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"ip {' '.join(args)}: {r.stderr.strip()}")


class TwoHostsTest(ProcessTest):
    """Base class: two "hosts", network namespaces made for each test and removed after it, with an
    interface each (`ifs`) and an address on one subnet (`addr`). `join_hosts` links them, by default
    with a veth pair; a test of another link overrides it. Needs root (skip the class otherwise).
    Processes start on a host with `host(i)`'s command prefix and network options."""

    SUBNET = "10.231"  # the first two octets; the third comes from the pid, so parallel tests differ
    DEVICE = "v"       # interface names: <DEVICE>a<tag>, <DEVICE>b<tag>

    def setUp(self):
        super().setUp()
        tag = str(os.getpid() % 100000)
        self.ns = ["lpzA" + tag, "lpzB" + tag]
        self.ifs = [self.DEVICE + "a" + tag, self.DEVICE + "b" + tag]
        subnet = 10 + os.getpid() % 200
        self.addr = [f"{self.SUBNET}.{subnet}.1", f"{self.SUBNET}.{subnet}.2"]
        self.addCleanup(self.remove_namespaces)
        for ns in self.ns:
            ip("netns", "add", ns)
        self.join_hosts()

    def join_hosts(self):
        """A veth pair, one end in each namespace, addressed and up."""
        ip("link", "add", self.ifs[0], "type", "veth", "peer", "name", self.ifs[1])
        for ns, dev, addr in zip(self.ns, self.ifs, self.addr):
            ip("link", "set", dev, "netns", ns)
            ip("-n", ns, "addr", "add", addr + "/24", "dev", dev)
            ip("-n", ns, "link", "set", dev, "up")
            ip("-n", ns, "link", "set", "lo", "up")

    def remove_namespaces(self):
        for p in self.procs:  # nothing may keep a namespace alive
            p.kill()
        for ns in self.ns:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)

    def host(self, i):
        """Command prefix and network options (the `hosts` profile) of host i."""
        prefix = ["nsenter", "--net=/var/run/netns/" + self.ns[i], "--"]
        net = ["--network", "hosts", "--interface", self.ifs[i], "--peers", ",".join(self.addr)]
        return prefix, net
