# SPDX-License-Identifier: MIT
"""sim_server --worker: runs one after another in one process, each as a
fresh `sim_server --config F --agents all --logger` would run it. A run done
third in a worker records exactly what the same run records alone in its own
process (lockstep, every table compared value for value, with its own
configuration, seed and version); a run that fails (a bad file, a database
that cannot be opened, a request that is no request) is answered for itself and
the worker goes on; a SIGTERM ends the current run cleanly (nothing missing)
and the worker stops. Real processes, real DDS, loopback."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
import unittest

import yaml

from lpztest import DOMAIN, SIM, SOURCE_DIR, ProcessTest, table


def recording(db):
    """Everything a run recorded that does not depend on the wall clock: each source's table, the
    parameters, and the run's configuration, seed and version."""
    con = sqlite3.connect(db)
    try:
        sources = con.execute("select kind, name from sources order by kind, name").fetchall()
        run = con.execute("select name, config_yaml, seed, vendor, version from runs").fetchall()
        params = con.execute("select owner, step, name, value from parameters order by owner, step, name").fetchall()
    finally:
        con.close()
    return {"run": run, "parameters": params, **{f"{k} {n}": table(db, k, n) for k, n in sources}}


class WorkerTest(ProcessTest):
    def run_file(self, name, seed, eps, steps=1000, **sim):
        """A TwoWheeled run in folder `name`, its recording run.sqlite there (relative, as a sweep's)."""
        with open(os.path.join(SOURCE_DIR, "configs", "twowheeled_sox.yaml")) as f:
            cfg = yaml.safe_load(f)
        cfg["experiment"].update({"steps": steps, "seed": seed, "domain": DOMAIN})
        cfg["sim"].update({"realtime_factor": 0, "start_check": 0, **sim})
        cfg["agents"][0]["controller"].setdefault("params", {})["epsC"] = eps
        cfg["logger"]["database"] = "run.sqlite"
        folder = os.path.join(self.tmp, name)
        os.makedirs(folder, exist_ok=True)
        with open(os.path.join(folder, "config.yaml"), "w") as f:
            yaml.safe_dump(cfg, f, sort_keys=False)
        return folder

    def worker(self, vendor="cyclone"):
        with open(os.path.join(self.tmp, "worker.log"), "w") as log:
            proc = subprocess.Popen([SIM, "--worker", "--agents", "all", "--logger", "--dds", vendor],
                                    stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=log, text=True)
        self.addCleanup(self.end, proc)
        return proc

    @staticmethod
    def end(proc):
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdin.close()
        proc.stdout.close()

    @staticmethod
    def request(proc, folder, run_id, config="config.yaml"):
        proc.stdin.write(json.dumps({"id": run_id, "config": config, "dir": folder, "log": "sim_server.log"}) + "\n")
        proc.stdin.flush()

    @staticmethod
    def answer(proc):
        line = proc.stdout.readline()
        if not line:
            raise AssertionError("the worker ended without answering")
        return json.loads(line)

    def log(self, folder):
        try:
            with open(os.path.join(folder, "sim_server.log"), errors="replace") as f:
                return f.read()
        except FileNotFoundError:
            return ""


class SameAsAlone(WorkerTest):
    """The third run of a worker and the same run alone in its own process record the same."""

    def compare(self, vendor):
        folders = [self.run_file("first", 11, 0.05), self.run_file("second", 12, 0.3), self.run_file("third", 3, 0.1)]
        proc = self.worker(vendor)
        answers = []
        for i, folder in enumerate(folders):
            self.request(proc, folder, f"run{i}")
            answers.append(self.answer(proc))
        proc.stdin.close()
        self.assertEqual(proc.wait(30), 0)
        for i, (folder, a) in enumerate(zip(folders, answers)):
            self.assertEqual(a["id"], f"run{i}")
            self.assertEqual(a["code"], 0, self.log(folder)[-3000:])
            self.assertIn("none missing", self.log(folder))
            self.assertIn("done: 1000 steps", self.log(folder))

        alone = self.run_file("alone", 3, 0.1)
        r = subprocess.run([SIM, "--config", "config.yaml", "--agents", "all", "--logger", "--dds", vendor],
                           cwd=alone, capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr[-3000:])

        third = recording(os.path.join(folders[2], "run.sqlite"))
        own = recording(os.path.join(alone, "run.sqlite"))
        self.assertEqual(sorted(third), sorted(own))
        self.assertGreaterEqual(len(third), 6, f"sensors, motors, internals, pose, bodies ...: {sorted(third)}")
        for key in own:
            self.assertEqual(third[key], own[key], f"{key}: the worker's third run differs from the run alone")
        (name, config_yaml, seed, _, version), = third["run"]
        self.assertEqual(seed, "3")
        self.assertIn("epsC: 0.1", config_yaml)
        self.assertTrue(version)
        # The runs before it were other runs (else an equal recording would prove nothing).
        first = recording(os.path.join(folders[0], "run.sqlite"))
        self.assertEqual(first["run"][0][2], "11")
        self.assertNotEqual(first["motors nimm2"], third["motors nimm2"])
        _, rows = third["motors nimm2"]
        self.assertEqual(len(rows), 1000)
        self.assertGreater(max(abs(v) for row in rows for v in row[2:]), 0.1, "the robot was driven")

    def test_cyclone(self):
        self.compare("cyclone")

    def test_fastdds(self):
        self.compare("fastdds")


class Failures(WorkerTest):
    """A run that fails is answered for itself; the next run runs."""

    def test_bad_runs_then_a_good_one(self):
        bad_key = self.run_file("bad_key", 1, 0.1)
        with open(os.path.join(bad_key, "config.yaml")) as f:
            cfg = yaml.safe_load(f)
        cfg["sim"]["stepsize"] = 0.01  # no such key
        with open(os.path.join(bad_key, "config.yaml"), "w") as f:
            yaml.safe_dump(cfg, f, sort_keys=False)
        no_store = self.run_file("no_store", 1, 0.1)
        os.makedirs(os.path.join(no_store, "run.sqlite"))  # a folder where the database should be
        good = self.run_file("good", 1, 0.1, steps=300)

        proc = self.worker()
        self.request(proc, bad_key, "bad_key")
        a = self.answer(proc)
        self.assertEqual((a["id"], a["code"]), ("bad_key", 2))
        self.assertRegex(self.log(bad_key), r"config\.yaml:\d+.*sim\.stepsize")
        self.request(proc, no_store, "no_store")
        a = self.answer(proc)
        self.assertEqual((a["id"], a["code"]), ("no_store", 6), "the store failed")
        self.assertLess(a["seconds"], 10, "not the server's start_timeout (30 s)")
        self.assertIn("cannot record into run.sqlite", self.log(no_store))
        self.assertNotIn("running in lockstep", self.log(no_store))
        proc.stdin.write("not a request\n")
        proc.stdin.flush()
        a = self.answer(proc)
        self.assertEqual(a["code"], 2)
        self.assertIn("not a JSON object", a["error"])
        self.request(proc, os.path.join(self.tmp, "missing"), "missing")
        a = self.answer(proc)
        self.assertEqual((a["id"], a["code"]), ("missing", 2))
        self.assertIn("run's folder", a["error"])
        self.request(proc, good, "good")
        a = self.answer(proc)
        self.assertEqual((a["id"], a["code"]), ("good", 0), self.log(good)[-3000:])
        self.assertIn("done: 300 steps", self.log(good))
        self.assertIn("none missing", self.log(good))
        proc.stdin.close()
        self.assertEqual(proc.wait(30), 0)


class Stop(WorkerTest):
    """SIGTERM ends the current run as its last step would, and the worker takes no further run."""

    def test_sigterm(self):
        long = self.run_file("long", 1, 0.1, steps=0, realtime_factor=1)  # until stopped
        after = self.run_file("after", 1, 0.1, steps=100)
        proc = self.worker()
        self.request(proc, long, "long")
        self.request(proc, after, "after")
        deadline = time.time() + 60
        while "running in lockstep" not in self.log(long):
            self.assertLess(time.time(), deadline, self.log(long)[-3000:])
            time.sleep(0.05)
        time.sleep(0.5)
        proc.send_signal(signal.SIGTERM)
        a = self.answer(proc)
        self.assertEqual(a["id"], "long")
        self.assertEqual(a["code"], 0, self.log(long)[-3000:])
        self.assertTrue(a.get("stopped"))
        self.assertIn("none missing", self.log(long))
        self.assertEqual(proc.wait(30), 0)
        self.assertEqual(proc.stdout.read(), "", "no answer for a run after the stop")
        self.assertFalse(os.path.exists(os.path.join(after, "run.sqlite")), "the queued run did not start")


if __name__ == "__main__":
    unittest.main(argv=sys.argv)
