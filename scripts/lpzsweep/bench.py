# SPDX-License-Identifier: MIT
"""Benchmark of the ways to run a sweep of N runs: in sim_server workers
(worker: as many as the sweep tool starts by default, 2 per core, run after
run), N at the same time as N processes (container: a sim_server hosting its
agents and logger), as N separate process sets, or as one batch (one sim_server
with N worlds, N agents, one logger). Figure: total simulated seconds per wall second, i.e. N runs x
steps x step size / the wall time from the first process start to the last run
recorded (start-up, discovery, recording and metrics included: what a sweep pays).

    scripts/sweep.py bench [--runs 1 2 4 8] [--steps 2000] [--robot TwoWheeled]
"""

import os
import re
import resource
import shutil
import statistics
import sys
import tempfile
import time

import yaml

from . import scheduler, spec

ROBOTS = {
    "TwoWheeled": {"id": "nimm2", "kind": "TwoWheeled"},
    "ShortCircuit": {"id": "sc0", "kind": "ShortCircuit", "channels": 2},
    "Barrel": {"id": "barrel", "kind": "Barrel"},
}


def bench_sweep_file(folder, robot, steps, runs, metrics=("mean_abs_motor",)):
    """A sweep of `runs` seeds of Sox driving one robot; `metrics` None: the sweep tool's default ones."""
    entry = ROBOTS[robot]
    base = {
        "experiment": {"name": "bench", "seed": 1, "steps": steps, "domain": 0},
        "sim": {"id": "sim0", "mode": "lockstep", "step_size": 0.01, "control_interval": 1, "realtime_factor": 0,
                "motor_timeout": 2.0, "start_timeout": 60, "robots": [dict(entry)]},
        "agents": [{"id": "sox0", "robot": entry["id"], "controller": {"kind": "sox", "params": {"epsC": 0.1}},
                    "wiring": {"kind": "one_to_one", "noise": "colored", "strength": 0.05, "tau": 0.1},
                    "internals_interval": 1}],
        "logger": {"id": "log0", "database": "run.sqlite"},
    }
    doc = {"name": f"bench{runs}", "base": base, "seeds": {"count": runs, "start": 1}, "timeout": 900}
    if metrics is not None:
        doc["metrics"] = list(metrics)
    path = os.path.join(folder, f"bench{runs}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(doc, f, sort_keys=False)
    return path


def measure(build_dir, mode, runs, steps, robot, folder, jobs=None, metrics=("mean_abs_motor",)):
    """`jobs`: runs at the same time (default: all `runs`; 0: the sweep tool's default for the mode).
    The Measurement's `cpu`: CPU seconds of the sweep's processes and this one, per run; `tool_cpu`: this
    one's alone (the sweep tool's)."""
    sweep = spec.load(bench_sweep_file(folder, robot, steps, runs, metrics))
    out = tempfile.mkdtemp(prefix=f"{mode}{runs}_", dir=folder)  # fresh: a finished sweep would only resume
    sched = scheduler.Scheduler(sweep, out, build_dir, jobs=runs if jobs is None else jobs or None, mode=mode,
                                stream=open(os.devnull, "w"))
    sched.batch_size = runs
    cpu0, tool0 = cpu_seconds(), cpu_seconds(children=False)
    start = time.time()
    records = sched.run()
    wall = time.time() - start
    cpu = (cpu_seconds() - cpu0) / runs
    tool_cpu = (cpu_seconds(children=False) - tool0) / runs
    ok = [r for r in sched.runs if records[r.run_id]["status"] == "ok"]
    retries = sum(sched.attempts.values()) - len(sched.attempts)  # runs again after lost frames
    failed = len(sched.runs) - len(ok)
    m = Measurement(len(ok) * steps * 0.01 / wall, wall, loop_rate(out, ok, mode, steps), retries, failed)
    m.cpu, m.tool_cpu, m.jobs = cpu, tool_cpu, sched.jobs
    m.startup = startup(out, ok)
    return m


def startup(out, runs):
    """The median start-up of the runs: from the sim_server's first line in the run's log (the run's file read,
    its worlds about to be built) to its first step ("running in lockstep"), in seconds; None without runs."""
    times = []
    for run in runs:
        with open(os.path.join(out, run.run_id, "sim_server.log")) as f:
            lines = f.read().splitlines()
        first = next((l for l in lines if re.match(r"\d\d:\d\d:\d\d\.\d+ ", l)), None)
        running = next((l for l in lines if "running in lockstep" in l), None)
        if first and running:
            times.append(_clock_seconds(running) - _clock_seconds(first))
    return statistics.median(times) if times else None


def _clock_seconds(line):
    """Seconds since midnight of a log line's "HH:MM:SS.mmm" (a run's start-up does not span midnight)."""
    h, m, s = line.split()[0].split(":")
    return int(h) * 3600 + int(m) * 60 + float(s)


def cpu_seconds(children=True):
    """CPU time of this process and (children) of its children that ended (the sweep's processes)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    total = own.ru_utime + own.ru_stime
    if children:
        ended = resource.getrusage(resource.RUSAGE_CHILDREN)
        total += ended.ru_utime + ended.ru_stime
    return total


class Measurement:
    def __init__(self, rate, wall, loop, retries, failed):
        self.rate, self.wall, self.loop, self.retries, self.failed = rate, wall, loop, retries, failed
        self.cpu, self.tool_cpu, self.jobs, self.startup = 0.0, 0.0, 0, None

    def cell(self):
        return (f"{self.rate:7.1f} ({self.wall:4.1f} s) {self.loop:6.1f} {self.retries:3d}"
                + (f" {self.failed} failed" if self.failed else ""))


def mean(measurements):
    """Mean rate, wall and loop over the repeats (retried runs cost what they cost); retries and failures summed."""
    n = len(measurements)
    return Measurement(sum(m.rate for m in measurements) / n, sum(m.wall for m in measurements) / n,
                       sum(m.loop for m in measurements) / n, sum(m.retries for m in measurements),
                       sum(m.failed for m in measurements))


def loop_rate(out, runs, mode, steps):
    """Simulated s per wall s of the stepping loops alone (sim_server's "done: n steps in t s"):
    the sum over separate runs, which step at the same time; a batch's loop steps all its worlds."""
    rates = []
    if not runs:
        return 0.0
    for run in runs:
        with open(os.path.join(out, run.run_id, "sim_server.log")) as f:
            m = re.search(r"done: (\d+) steps in ([\d.]+) s", f.read())
        rates.append(int(m.group(1)) * 0.01 / float(m.group(2)))
    return rates[0] * len(runs) if mode == "batch" else sum(rates)


def add_parser(sub, default_build):
    p = sub.add_parser("bench", help="simulated seconds per wall second: a process per run, separate process sets, "
                                     "one batched sim_server")
    p.add_argument("--runs", type=int, nargs="+", default=[1, 2, 4, 8], help="parallel runs to measure")
    p.add_argument("--steps", type=int, default=2000, help="control steps per run (0.01 s each)")
    p.add_argument("--robot", choices=sorted(ROBOTS), default="TwoWheeled")
    p.add_argument("--repeat", type=int, default=3, help="measure each case this often (the table shows means)")
    p.add_argument("--modes", nargs="+", choices=spec.MODES, default=list(spec.MODES), help="the ways to measure")
    p.add_argument("--build", default=default_build)
    p.set_defaults(func=main)


def main(args):
    folder = tempfile.mkdtemp(prefix="lpzsweep_bench_")
    print(f"{args.robot} driven by sox, {args.steps} steps of 0.01 s per run; {os.cpu_count()} cores; "
          f"load average {os.getloadavg()[0]:.1f} at the start")
    print(f"simulated seconds per wall second, all runs together, mean of {args.repeat} (wall time in brackets)")
    print("each way: whole sweep (its wall time), the stepping loops alone, runs retried after lost frames"
          " (all repeats)")
    print(f"{'runs':>5} " + " ".join(f"{mode + ': sweep (wall)  loop retries':<36}" for mode in args.modes))
    try:
        for runs in args.runs:
            measured = {mode: [] for mode in args.modes}
            for _ in range(args.repeat):  # the modes alternate, so that a change in load hits all alike
                for mode in measured:
                    measured[mode].append(measure(args.build, mode, runs, args.steps, args.robot, folder,
                                                  jobs=0 if mode == "worker" else None))
            print(f"{runs:>5} " + " ".join(f"{mean(measured[mode]).cell():<36}" for mode in args.modes), flush=True)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(f"load average {os.getloadavg()[0]:.1f} at the end", file=sys.stdout)
    return 0
