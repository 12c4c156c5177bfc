# SPDX-License-Identifier: MIT
"""Tests of scripts/sweep.py (docs/sweeps.md): the sweep file and its grid,
isolation of parallel runs, resume after kill -9, a failing run, determinism,
shards and merge, metrics. The process tests use real executables over DDS
(short ShortCircuit runs); sweeps take their DDS domains from 140..232."""

import csv
import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
import unittest

import numpy as np
import yaml

from lpztest import BUILD_DIR, SOURCE_DIR, ProcessTest, test_folder

SCRIPTS = os.path.join(SOURCE_DIR, "scripts")
SWEEP = os.path.join(SCRIPTS, "sweep.py")
sys.path.insert(0, SCRIPTS)
from lpzsweep import metrics, paths, recording, results, spec  # noqa: E402

METRIC_COLUMNS = ["mean_abs_motor", "mean_abs_sensor", "model_error", "speed", "t_motor"]


def base_experiment(steps=300):
    return {
        "experiment": {"name": "sweep_test", "seed": 1, "steps": steps, "domain": 140},
        "sim": {"id": "sim0", "mode": "lockstep", "step_size": 0.01, "control_interval": 1, "realtime_factor": 0,
                "motor_timeout": 2.0, "start_timeout": 30,
                "robots": [{"id": "sc0", "kind": "ShortCircuit", "channels": 2}]},
        "agents": [{"id": "sox0", "robot": "sc0", "controller": {"kind": "sox", "params": {"epsC": 0.1, "epsA": 0.1}},
                    "wiring": {"kind": "one_to_one", "noise": "colored", "strength": 0.1, "tau": 0.1},
                    "internals_interval": 1}],
        "logger": {"id": "log0", "database": "run.sqlite"},
    }


def sweep_doc(grid, seeds, steps=300, **extra):
    # retries: on a loaded machine the logger may lose frames several times in a row (docs/sweeps.md)
    doc = {"name": "t", "base": base_experiment(steps), "grid": grid, "seeds": seeds, "retries": 5,
           "metrics": ["mean_abs_motor", "mean_abs_sensor", "model_error", "speed",
                       {"name": "t_motor", "series": "abs_motor", "above": 0.2, "window": 10}]}
    doc.update(extra)
    return doc


class SweepTest(ProcessTest):
    def write_sweep(self, doc, name="sweep.yaml"):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            yaml.safe_dump(doc, f, sort_keys=False)
        return path

    def sweep_argv(self, sweep_file, out, *args):
        return ["/usr/bin/python3", SWEEP, "run", sweep_file, "--out", out, "--build", BUILD_DIR] + list(args)

    def run_sweep(self, sweep_file, out, *args, expect=0, timeout=180):
        r = subprocess.run(self.sweep_argv(sweep_file, out, *args), capture_output=True, text=True, timeout=timeout)
        if r.returncode != expect:
            raise AssertionError(f"sweep exited with {r.returncode}, expected {expect}:\n{r.stdout}\n{r.stderr[-3000:]}")
        return r

    @staticmethod
    def table(out, name="results.csv"):
        with open(os.path.join(out, name), newline="") as f:
            return list(csv.DictReader(f))


class SweepFile(unittest.TestCase):
    """The grid and the checks of the sweep file (no processes)."""

    def load(self, doc, tmp_name="s.yaml"):
        folder = test_folder(self, "lpzsweep_spec_")
        path = os.path.join(folder, tmp_name)
        with open(path, "w") as f:
            yaml.safe_dump(doc, f)
        return spec.load(path), path

    def assert_error(self, doc, *fragments):
        with self.assertRaises(spec.SweepError) as ctx:
            self.load(doc)
        for fragment in fragments:
            self.assertIn(fragment, str(ctx.exception))
        return str(ctx.exception)

    def test_number_of_runs_is_the_grid_times_the_seeds(self):
        sweep, path = self.load(sweep_doc({"agents[0].controller.params.epsC": [0.05, 0.1, 0.2],
                                           "agents[0].wiring.strength": {"range": {"start": 0, "stop": 0.1,
                                                                                   "step": 0.025}},
                                           "sim.robots[0].channels": [2, 3]},
                                          {"count": 5, "start": 3}))
        self.assertEqual(len(sweep.runs), 3 * 4 * 2 * 5)
        self.assertEqual(sweep.grid["agents[0].wiring.strength"], [0, 0.025, 0.05, 0.075])  # stop excluded
        self.assertEqual(sweep.seeds, [3, 4, 5, 6, 7])
        combos = {(tuple(r.params.values()), r.seed) for r in sweep.runs}
        self.assertEqual(len(combos), len(sweep.runs))  # every combination once
        self.assertEqual(len({r.run_id for r in sweep.runs}), len(sweep.runs))
        listed = subprocess.run(["/usr/bin/python3", SWEEP, "list", path], capture_output=True, text=True)
        self.assertEqual(listed.returncode, 0, listed.stderr)
        self.assertEqual(len(listed.stdout.splitlines()), 120)

    def test_values_reach_the_run_experiment(self):
        sweep, _ = self.load(sweep_doc({"agents[0].controller.params.sense": [1.5],
                                        "sim.robots[0].channels": [3]}, [7],
                                       set={"experiment.steps": 123}))
        (run,) = sweep.runs
        self.assertEqual(run.config["agents"][0]["controller"]["params"]["sense"], 1.5)  # a new controller param
        self.assertEqual(run.config["sim"]["robots"][0]["channels"], 3)
        self.assertEqual(run.config["experiment"]["steps"], 123)
        self.assertEqual((run.config["experiment"]["seed"], run.config["agents"][0]["seed"]), (7, 7))

    def test_errors_name_the_file_the_key_and_the_problem(self):
        doc = sweep_doc({"agents[0].controller.params.epsC": [0.1], "agents[0].wirring.strength": [0.1]}, [1])
        message = self.assert_error(doc, "s.yaml", "grid.agents[0].wirring.strength", "no key 'wirring'")
        self.assertIn("wiring", message)  # lists the keys that exist
        self.assert_error(sweep_doc({"agents[3].controller.params.epsC": [0.1]}, [1]), "has 1 entries")
        self.assert_error(sweep_doc({"agents[0].controller.params.epsC": []}, [1]), "the list of values is empty")
        self.assert_error(sweep_doc({"agents[0].controller.params.epsC": 0.1}, [1]), "expected a list")
        self.assert_error(sweep_doc({"agents[0].controller.params.epsC": {"range": {"start": 1, "stop": 0}}}, [1]),
                          "give no values")
        self.assert_error(sweep_doc({}, []), "seeds", "non-empty")
        self.assert_error(dict(sweep_doc({}, [1]), metrics=["speeed"]), "metrics[0]", "unknown metric 'speeed'")
        self.assert_error(dict(sweep_doc({}, [1]), jobz=2), "jobz", "unknown key")
        self.assert_error({"grid": {}}, "'base' is missing")
        self.assert_error(dict(sweep_doc({}, [1]), base="nowhere.yaml"), "base", "cannot read")

    def test_fuzzed_inputs_get_a_sweep_error(self):
        # Inputs the sweep-file fuzzer (tests/fuzz/fuzz_sweep_spec.py) found raising other exceptions.
        eps = "agents[0].controller.params.epsC"
        self.assert_error(sweep_doc({}, {"count": 10**12}), "seeds.count", "at most 100000")  # was a MemoryError
        self.assert_error(sweep_doc({eps: {"range": {"start": float("nan"), "stop": 1}}}, [1]),
                          "range.start", "finite number")  # was a ValueError from math.ceil
        self.assert_error(sweep_doc({eps: {"range": {"start": 0, "stop": float("inf")}}}, [1]), "finite number")
        self.assert_error(sweep_doc({eps: {"range": {"start": 0, "stop": 1, "step": 1e-9}}}, [1]), "at most 100000")
        self.assert_error(sweep_doc({eps: list(range(400)), "agents[0].wiring.strength": list(range(400))}, [1]),
                          "160000 runs")
        self.assert_error(sweep_doc({7: [1]}, [1]), "not a path")  # was a TypeError from len()
        self.assert_error(dict(sweep_doc({eps: [0.1]}, [1]), plot={"x": [1]}), "plot.x")  # unhashable list

    def test_experiment_file_with_a_sweep_section(self):
        doc = dict(base_experiment(), sweep={"grid": {"agents[0].controller.params.epsC": [0.1, 0.2]},
                                             "seeds": [1, 2, 3]})
        sweep, _ = self.load(doc)
        self.assertEqual(len(sweep.runs), 6)
        self.assertNotIn("sweep", sweep.runs[0].config)
        self.assert_error(dict(doc, sweep={"grid": {"agents[0].nope": [1]}}), "sweep.grid.agents[0].nope")

    def test_shards_split_the_runs(self):
        sweep, path = self.load(sweep_doc({"agents[0].controller.params.epsC": [0.1, 0.2, 0.3]}, [1, 2, 3]))
        shards = [spec.shard(sweep.runs, f"{i}/3") for i in (1, 2, 3)]
        ids = [r.run_id for s in shards for r in s]
        self.assertEqual(sorted(ids), sorted(r.run_id for r in sweep.runs))  # each run in exactly one shard
        self.assertEqual([len(s) for s in shards], [3, 3, 3])
        with self.assertRaises(spec.SweepError):
            spec.shard(sweep.runs, "0/3")

    def test_merge_of_shard_tables(self):
        folder = test_folder(self, "lpzsweep_merge_")
        head = ["run_id", "p", "seed", "status", "wall_time", "error", "m"]
        def write(name, rows):
            with open(os.path.join(folder, name), "w", newline="") as f:
                csv.writer(f).writerows([head] + rows)
            return os.path.join(folder, name)
        a = write("a.csv", [["r0000-x", "1", "1", "ok", "1.0", "", "0.5"], ["r0002-x", "3", "1", "failed", "1", "e", ""]])
        b = write("b.csv", [["r0001-x", "2", "1", "ok", "1.0", "", "0.7"], ["r0002-x", "3", "1", "ok", "1", "", "0.9"]])
        out = os.path.join(folder, "all.csv")
        r = subprocess.run(["/usr/bin/python3", SWEEP, "merge", a, b, "-o", out], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out, newline="") as f:
            rows = list(csv.reader(f))
        self.assertEqual(rows[0], head)
        self.assertEqual([row[0] for row in rows[1:]], ["r0000-x", "r0001-x", "r0002-x"])
        self.assertEqual(rows[3][3], "ok")  # the rerun that succeeded wins
        other = write("c.csv", [])
        with open(other, "w") as f:
            f.write("run_id,other\n")
        r = subprocess.run(["/usr/bin/python3", SWEEP, "merge", a, other, "-o", out], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("columns differ", r.stderr)

    def test_time_to_threshold(self):
        times = np.arange(10) * 0.1
        values = np.array([0, 0, 0, 1, 1, 1, 1, 1, 1, 1.0])
        self.assertAlmostEqual(metrics.time_to_exceed(times, values, 0.5, 1), 0.3)
        self.assertAlmostEqual(metrics.time_to_exceed(times, values, 0.5, 2), 0.4)  # mean of 2 > 0.5 at step 4
        self.assertIsNone(metrics.time_to_exceed(times, values, 1.5, 1))

    def test_paths(self):
        tree = {"a": [{"b": 1}], "p": {"params": {}}}
        self.assertEqual(paths.get(tree, "a[0].b"), 1)
        with self.assertRaises(paths.PathError):
            paths.check(tree, "a[0].c")
        paths.check(tree, "p.params.anything")  # controller parameters may be new
        with self.assertRaises(paths.PathError):
            paths.parse("a..b")


class Isolation(SweepTest):
    def test_parallel_runs_do_not_hear_each_other(self):
        """Two runs with different robots (2 and 3 channels) and seeds at the same time, as separate
        process sets and batched in one sim_server: each recording holds only its own robot and is
        identical, frame by frame, to the run done alone. A shared domain would mix their frames."""
        doc = sweep_doc({"sim.robots[0].channels": [2, 3]}, [11], steps=400)
        path = self.write_sweep(doc)
        outs = {}
        for label, args in (("alone", ["--jobs", "1", "--mode", "separate"]),
                            ("separate", ["--jobs", "2", "--mode", "separate"]),
                            ("batch", ["--jobs", "2", "--mode", "batch"])):
            outs[label] = os.path.join(self.tmp, label)
            self.run_sweep(path, outs[label], *args)
        runs = spec.load(path).runs
        for run in runs:
            channels = run.params["sim.robots[0].channels"]
            alone = recording_of(outs["alone"], run.run_id)
            for label in ("separate", "batch"):
                rec = recording_of(outs[label], run.run_id)
                # only its own robot and agent (a pose source too with a sim_server that publishes poses)
                self.assertEqual(sorted(rec), sorted(alone), label)
                self.assertEqual({s.split(":")[1] for s in rec}, {"sc0", "sox0"}, label)
                self.assertLessEqual({"internals:sox0", "motors:sc0", "sensors:sc0"}, set(rec), label)
                self.assertEqual(rec["sensors:sc0"].shape, (400, 2 + channels), f"{label} {run.run_id}")
                for source in rec:
                    # Column 1 of the motors (sim_time) is the logger's latest sensor time when it read
                    # the frame: timing, not the run; everything else must be identical.
                    columns = [c for c in range(rec[source].shape[1]) if not (source.startswith("motors") and c == 1)]
                    np.testing.assert_array_equal(rec[source][:, columns], alone[source][:, columns],
                                                  f"{label} {run.run_id} {source}")
                self.assertEqual(counters(outs[label], run.run_id), [(0, 0, 0)] * len(rec))
                # ... and its events: those of its robot and agent as alone (the driver events lpz_log check
                # reads), the server's naming its robot; none of the batch's other runs.
                events, alone_events = events_of(outs[label], run.run_id), events_of(outs["alone"], run.run_id)
                ours = own_events(events)
                self.assertEqual(ours, own_events(alone_events), label)
                self.assertIn(("sc0", 0, "driver", "sox0"), ours, label)
                self.assertIn("agent sox0 drives sc0 from step 0", [e[3] for e in events if e[2] == "attach"], label)
                self.assertTrue(any(e[2] == "run_end" for e in events), label)
                self.assertFalse([e for e in events if re.search(r"\b[ra]\d+\b", e[0] + " " + e[3])], label)
                # ... and its scene: its robot's and its world's geometry, as alone
                self.assertEqual(scene_of(outs[label], run.run_id), scene_of(outs["alone"], run.run_id), label)
                self.assertEqual([k[:3] for k in scene_of(outs[label], run.run_id)],
                                 [("robot", "sim0", "sc0"), ("world", "sim0", "w0")], label)
            # a batch's agents share one process: each run keeps its own agent's lines of its log
            with open(os.path.join(outs["batch"], run.run_id, "agent_sox0.log")) as f:
                log = f.read()
            self.assertIn("400 steps answered", log)
            self.assertEqual(log.count("steps answered"), 1, "only this run's agent")
        # separate runs at the same time had their own domains
        domains = {domain_of(outs["separate"], r.run_id) for r in runs}
        self.assertEqual(len(domains), 2)
        self.assertTrue(all(140 <= d <= 232 for d in domains), domains)


def query_run(out, run_id, sql):
    """The rows of `sql` on a run's run.sqlite."""
    con = sqlite3.connect(os.path.join(out, run_id, "run.sqlite"))
    try:
        return con.execute(sql).fetchall()
    finally:
        con.close()


def scene_of(out, run_id):
    """The run's recorded scene: (kind, sim, name, parsed JSON) per geometry."""
    return [(kind, sim, name, json.loads(text))
            for kind, sim, name, text in query_run(out, run_id, "select kind, sim, name, json from scene order by kind, name")]


def events_of(out, run_id):
    """(source, step, kind, text) of a run's recorded events, in order."""
    return query_run(out, run_id, "select source, step, kind, text from events order by id")


def own_events(events):
    """The events of the robot sc0 and the agent sox0, but those whose presence is timing: the robot's free
    state at step 0 (a logger that starts after the attach never sees it: DriveStatus keeps only the newest),
    and the logger's from_step_0 notes (one, or a second once it is ready with the driver too)."""
    return [e for e in events if e[0] in ("sc0", "sox0") and e != ("sc0", 0, "driver", "") and e[2] != "from_step_0"]


def recording_of(out, run_id):
    """{kind:name: array of rows (step, sim_time, values...)} of a run's run.sqlite."""
    con = sqlite3.connect(os.path.join(out, run_id, "run.sqlite"))
    try:
        sources = con.execute("select kind, name, table_name from sources").fetchall()
        return {f"{k}:{n}": np.array(con.execute(f'select * from "{t}" order by step').fetchall(), dtype=float)
                for k, n, t in sources}
    finally:
        con.close()


def counters(out, run_id):
    # (duplicates are fine: the sim_server resends a frame an agent was slow to answer)
    return query_run(out, run_id, "select gaps, restarts, malformed from sources order by kind")


def domain_of(out, run_id):
    with open(os.path.join(out, run_id, "sim_server.log")) as f:
        text = f.read()
    return int(text.split(" domain ", 1)[1].split(",")[0])


class Resume(SweepTest):
    def test_kill_nine_in_the_middle_then_resume(self):
        self.kill_and_resume("separate")

    def test_kill_nine_during_a_batch_then_resume(self):
        self.kill_and_resume("batch")

    def test_kill_nine_with_workers_then_resume(self):
        """The workers outlive the killed sweep until their run ends (their input is gone then)."""
        self.kill_and_resume("worker", steps=30000)

    def kill_and_resume(self, mode, steps=1500):
        doc = sweep_doc({"agents[0].controller.params.epsC": [0.05, 0.1, 0.2]}, [1, 2], steps=steps)
        path = self.write_sweep(doc)
        out = os.path.join(self.tmp, "out")
        sweep = self.start("sweep", self.sweep_argv(path, out, "--jobs", "2", "--mode", mode))
        finished = self.wait_for_finished_runs(out, 2, sweep)
        sweep.proc.send_signal(signal.SIGKILL)  # the sweep process only: its runs live on as orphans
        sweep.proc.wait(10)
        finished = {name: os.stat(os.path.join(out, name, "status.json")).st_mtime_ns for name in finished_runs(out)}
        self.assertLess(len(finished), 6, "the sweep ended before it was killed: make the runs longer")
        r = self.run_sweep(path, out, "--jobs", "2", "--mode", mode)
        rows = self.table(out)
        self.assertEqual(len(rows), 6)
        self.assertEqual({row["status"] for row in rows}, {"ok"}, r.stdout)
        for name, mtime in finished.items():  # not run again
            self.assertEqual(os.stat(os.path.join(out, name, "status.json")).st_mtime_ns, mtime, name)
        self.assertIn(f"done {len(finished)}, failed 0, running 0, waiting {6 - len(finished)}",
                      r.stderr.splitlines()[0])
        # a third start has nothing left to do
        r = self.run_sweep(path, out)
        self.assertIn("done 6, failed 0, running 0, waiting 0", r.stderr.splitlines()[0])

    def wait_for_finished_runs(self, out, count, sweep, timeout=120):
        deadline = time.time() + timeout
        while time.time() < deadline:
            done = finished_runs(out)
            if len(done) >= count:
                return done
            if sweep.proc.poll() is not None:
                raise AssertionError(f"the sweep ended early:\n{sweep.output()[-3000:]}")
            time.sleep(0.02)
        raise AssertionError(f"fewer than {count} runs finished within {timeout} s:\n{sweep.output()[-3000:]}")


def finished_runs(out):
    if not os.path.isdir(out):
        return []
    return [n for n in os.listdir(out) if os.path.exists(os.path.join(out, n, "status.json"))]


class FailingRun(SweepTest):
    def test_bad_value_fails_its_run_only(self):
        """epsC = 99 is outside Sox's range [0, 5]: that run fails with the agent's message, the
        others (batched with it at first) complete; started again it is reported, not rerun,
        unless --rerun-failed."""
        doc = sweep_doc({"agents[0].controller.params.epsC": [0.1, 99, 0.2]}, [1], steps=200)
        path = self.write_sweep(doc)
        out = os.path.join(self.tmp, "out")
        r = self.run_sweep(path, out, "--jobs", "2", "--mode", "batch", expect=1)
        rows = {row["agents[0].controller.params.epsC"]: row for row in self.table(out)}
        self.assertEqual(len(rows), 3)
        self.assertEqual(rows["0.1"]["status"], "ok")
        self.assertEqual(rows["0.2"]["status"], "ok")
        bad = rows["99"]
        self.assertEqual(bad["status"], "failed")
        self.assertIn("epsC", bad["error"])
        self.assertIn("controller_agent", bad["error"])
        self.assertEqual(bad["mean_abs_motor"], "")
        self.assertIn(f"FAILED {bad['run_id']}", r.stdout)
        failed_status = os.path.join(out, bad["run_id"], "status.json")
        mtime = os.stat(failed_status).st_mtime_ns
        r = self.run_sweep(path, out, expect=1)
        self.assertIn(f"failed before, not rerun (--rerun-failed reruns it): {bad['run_id']}", r.stdout)
        self.assertEqual(os.stat(failed_status).st_mtime_ns, mtime)
        self.run_sweep(path, out, "--rerun-failed", expect=1)
        self.assertNotEqual(os.stat(failed_status).st_mtime_ns, mtime)
        self.assertEqual(os.path.getsize(os.path.join(out, "summary.png")) > 0, True)


    def test_bad_value_in_a_worker(self):
        """In worker mode (the default) the bad run fails alone and the same worker runs the next."""
        doc = sweep_doc({"agents[0].controller.params.epsC": [99, 0.1, 0.2]}, [1], steps=200)
        path = self.write_sweep(doc)
        out = os.path.join(self.tmp, "out")
        r = self.run_sweep(path, out, "--jobs", "1", expect=1)
        self.assertIn("(worker mode, 1 at a time)", r.stdout)
        rows = {row["agents[0].controller.params.epsC"]: row for row in self.table(out)}
        self.assertEqual((rows["99"]["status"], rows["0.1"]["status"], rows["0.2"]["status"]), ("failed", "ok", "ok"))
        self.assertIn("epsC", rows["99"]["error"])
        self.assertIn("sim_server exited with 2", rows["99"]["error"])
        with open(os.path.join(out, rows["0.1"]["run_id"], "sim_server.log")) as f:
            self.assertIn("none missing", f.read())


class Determinism(SweepTest):
    def test_same_sweep_same_seeds_same_table(self):
        doc = sweep_doc({"agents[0].controller.params.epsC": [0.1, 0.3]}, [1, 2], steps=300)
        path = self.write_sweep(doc)
        tables = []
        for label, mode in (("first", "batch"), ("second", "separate")):
            out = os.path.join(self.tmp, label)
            self.run_sweep(path, out, "--jobs", "2", "--mode", mode)
            tables.append(self.table(out))
        first, second = tables
        self.assertEqual(len(first), 4)
        for a, b in zip(first, second):
            self.assertEqual(a["run_id"], b["run_id"])
            self.assertEqual(a["status"], "ok")
            for column in METRIC_COLUMNS + ["model_error_from", "speed_from"]:
                self.assertEqual(a[column], b[column], f"{a['run_id']} {column}")
        # the metrics do depend on the seed and on epsC (else the comparison proves nothing)
        self.assertEqual(len({row["mean_abs_motor"] for row in first}), 4)


class Metrics(SweepTest):
    def test_sine_on_short_circuit(self):
        """x_{t+1} = y_t: a linear model fits exactly (the sine controller has no internal model),
        mean |y| of a sine is 2/pi of its amplitude, and the sensor speed is |dy/dt|."""
        doc = sweep_doc({"agents[0].controller.params.amplitude": [0.8]}, [1], steps=400)
        doc["base"]["agents"][0]["controller"] = {"kind": "sine", "params": {"period": 50, "amplitude": 0.8}}
        doc["base"]["agents"][0]["wiring"] = {"kind": "one_to_one", "noise": "none", "strength": 0, "tau": 0.1}
        path = self.write_sweep(doc)
        out = os.path.join(self.tmp, "out")
        self.run_sweep(path, out)
        (row,) = self.table(out)
        self.assertEqual(row["model_error_from"], "linear fit")
        self.assertLess(float(row["model_error"]), 1e-12)
        self.assertAlmostEqual(float(row["mean_abs_motor"]), 0.8 * 2 / np.pi, delta=0.01)
        self.assertAlmostEqual(float(row["mean_abs_sensor"]), float(row["mean_abs_motor"]), delta=0.01)
        self.assertEqual(row["speed_from"], "sensor space")
        # mean |y| of the last 10 steps first above 0.2 within the first quarter period
        self.assertGreater(float(row["t_motor"]), 0)
        self.assertLess(float(row["t_motor"]), 0.125)
        status = results.read_status(os.path.join(out, row["run_id"]))
        self.assertEqual(status["status"], "ok")

    def test_two_wheeled_at_constant_motors(self):
        """Both wheels at y = 0.5: 0.5 x 12 rad/s x 0.255 m = 1.53 m/s once accelerated, from the
        body pose (or the wheel sensors with a sim_server without poses), and the same from both."""
        doc = sweep_doc({"agents[0].controller.params.value": [0.5]}, [1], steps=300)
        doc["metrics"] = ["speed", {"name": "t_fast", "series": "speed", "above": 1.0, "window": 1}]
        doc["base"]["sim"]["robots"] = [{"id": "nimm2", "kind": "TwoWheeled"}]
        doc["base"]["agents"][0].update(robot="nimm2", controller={"kind": "constant", "params": {"value": 0.5}},
                                         wiring={"kind": "one_to_one", "noise": "none", "strength": 0, "tau": 0.1})
        path = self.write_sweep(doc)
        out = os.path.join(self.tmp, "out")
        self.run_sweep(path, out)
        (row,) = self.table(out)
        self.assertIn(row["speed_from"], ("body pose", "wheel sensors"))
        self.assertAlmostEqual(float(row["speed"]), 1.53, delta=0.2)
        self.assertLess(float(row["t_fast"]), 1.0)
        series = metrics.Series(os.path.join(out, row["run_id"], "run.sqlite"), "nimm2", "sox0",
                                {"id": "nimm2", "kind": "TwoWheeled"})
        series.pose = None  # the estimate from the wheel sensors
        wheels = np.mean(series.get("speed")[1])
        self.assertAlmostEqual(wheels, float(row["speed"]), delta=0.05 * wheels)

    def test_recording_checked_and_read_in_part_gives_the_table(self):
        """The metrics read only the columns they need and count the internals' steps in SQLite: from a
        copy of a run's recording they are the table's, exactly; a lost or a doubled internals frame is
        still found, and named."""
        doc = sweep_doc({"agents[0].controller.params.epsC": [0.1]}, [1], steps=300)
        path = self.write_sweep(doc)
        out = os.path.join(self.tmp, "out")
        self.run_sweep(path, out)
        (row,) = self.table(out)
        config = spec.load(path).runs[0].config
        db = os.path.join(self.tmp, "copy.sqlite")
        with sqlite3.connect(os.path.join(out, row["run_id"], "run.sqlite")) as src, sqlite3.connect(db) as dst:
            src.backup(dst)
        values = metrics.compute(db, config, doc["metrics"])
        for column in metrics.columns(doc["metrics"]):
            self.assertEqual(metrics.format_value(values[column]), row[column], column)
        self.assertEqual(metrics.compute(db, config, ["mean_abs_motor"])["mean_abs_motor"], values["mean_abs_motor"])
        # The columns read in part are those of a whole read, value for value (the table above was computed
        # by the same code, so it alone would not tell).
        for kind, name, keep in (("internals", "sox0", metrics._model_channel),
                                 ("pose", metrics.primary_ids(config)[0], lambda c: c in ("vx", "vy"))):
            part, whole = recording.read_source(db, kind, name, keep), recording.read_source(db, kind, name)
            self.assertTrue(part.names and set(part.names) < set(whole.names), (kind, part.names))
            columns = [whole.names.index(c) for c in part.names]
            np.testing.assert_array_equal(part.steps, whole.steps)
            np.testing.assert_array_equal(part.values, whole.values[:, columns])
        with sqlite3.connect(db) as con:
            con.execute('delete from "internals_sox0" where step = 7')
        with self.assertRaisesRegex(metrics.IncompleteRecording, r"internals sox0 has 299 of 300 frames "
                                                                 r"\(missing steps 7\)"):
            metrics.compute(db, config, ["mean_abs_motor"])
        with sqlite3.connect(db) as con:  # 300 frames again, but step 9 twice and no step 8
            con.execute('update "internals_sox0" set step = 7 where step = 8')
            con.execute('insert into "internals_sox0" select * from "internals_sox0" where step = 9')
        with self.assertRaisesRegex(metrics.IncompleteRecording, r"missing steps 8; steps recorded twice 9\)"):
            metrics.compute(db, config, ["mean_abs_motor"])

    def test_steps_counted_in_sqlite(self):
        """recording.has_steps: exactly the multiples of the interval below the end, each once."""
        db = os.path.join(self.tmp, "steps.sqlite")
        with sqlite3.connect(db) as con:
            con.execute("create table sources(id integer, kind text, name text, table_name text)")
            con.execute("insert into sources values (1, 'internals', 'a', 'internals_a')")
            con.execute("create table internals_a(step integer, sim_time real)")
        def has(steps, stop, interval):
            with sqlite3.connect(db) as con:
                con.execute("delete from internals_a")
                con.executemany("insert into internals_a values (?, 0)", [(s,) for s in steps])
            return recording.has_steps(db, "internals", "a", stop, interval)
        self.assertTrue(has([0, 2, 4], 6, 2))
        self.assertTrue(has([4, 0, 2], 5, 2))  # in any order; 5: the last multiple below is 4
        self.assertFalse(has([0, 1, 4], 6, 2))  # as many, from 0 to 4, but 1 is no multiple of 2
        self.assertFalse(has([0, 2, 2, 4], 6, 2))
        self.assertFalse(has([0, 2], 6, 2))
        self.assertFalse(has([], 6, 2))
        self.assertTrue(has(range(300), 300, 1))
        self.assertFalse(recording.has_steps(db, "internals", "b", 6, 2))  # no such source


if __name__ == "__main__":
    unittest.main()
