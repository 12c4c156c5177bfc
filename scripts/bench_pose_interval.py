#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""What recording body poses at every step costs: the robot demo's lockstep run (TwoWheeled with its IR
sensors in an arena with a movable obstacle, Sox, logger_service recording everything) at sim.pose_interval
4 (the floor: what the demo records) against the same run at other intervals, alternating in one run.

For each interval it prints the median steps per second, the median CPU time per 1000 steps (every process
of the run together: load-independent, unlike the wall clock on a shared machine), the rows recorded and
whether any frame was MISSING, and each against the floor.

    scripts/bench_pose_interval.py [--steps 8000] [--repeat 5] [--intervals 4,1] [--processes] [--build build]
Default: the whole run in one process (sim_server --agents all --logger); --processes runs sim_server,
controller_agent and logger_service as separate processes (scripts/run_experiment.py). Loopback only; run it
inside a network namespace of its own if other DDS runs share the host.
"""

import argparse
import os
import re
import shutil
import statistics
import subprocess
import tempfile

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def write_config(tmp, steps, domain, interval):
    with open(os.path.join(ROOT, "configs", "twowheeled_arena_sox.yaml")) as f:
        cfg = yaml.safe_load(f)
    cfg["experiment"].update(steps=steps, domain=domain)
    cfg["sim"]["pose_interval"] = interval
    cfg["logger"]["database"] = os.path.join(tmp, f"p{interval}.sqlite")
    path = os.path.join(tmp, f"p{interval}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(cfg, f, sort_keys=False)
    return path, cfg["logger"]["database"]


def run_once(args, tmp, path, db):
    """(steps/s, CPU seconds of every process of the run, rows recorded, any frame missing)."""
    if os.path.exists(db):
        os.remove(db)
    if args.processes:
        argv = ["/usr/bin/python3", os.path.join(ROOT, "scripts", "run_experiment.py"), path, "--build", args.build,
                "--out", os.path.join(tmp, "out")]
    else:
        argv = [os.path.join(args.build, "sim_server", "sim_server"), "--config", path, "--agents", "all", "--logger"]
    log = os.path.join(tmp, "run.log")
    with open(log, "w") as out:
        proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT)
        # wait4: the child's CPU time with that of its own waited-for children (run_experiment's processes).
        _, status, usage = os.wait4(proc.pid, 0)
    with open(log) as f:
        text = f.read()
    if os.waitstatus_to_exitcode(status) not in (0, 5):
        raise SystemExit(f"bench_pose_interval: {' '.join(argv)} failed:\n{text[-3000:]}")
    rate = re.search(r"(\d+(?:\.\d+)?) steps/s", text)
    rows = re.search(r"recorded: (\d+) frames", text) or re.search(r"(\d+) frames, none missing", text)
    if not rate:
        raise SystemExit(f"bench_pose_interval: no step rate in the output:\n{text[-3000:]}")
    rows_n = int(rows.group(1)) if rows else sum(int(n) for n in re.findall(r"(\d+) rows", text))
    return float(rate.group(1)), usage.ru_utime + usage.ru_stime, rows_n, "MISSING" in text


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.environ.get("LPZ_BUILD_DIR", os.path.join(ROOT, "build")))
    ap.add_argument("--steps", type=int, default=8000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--intervals", default="4,1", help="pose intervals, the first is the floor")
    ap.add_argument("--processes", action="store_true", help="sim, agent and logger as separate processes")
    ap.add_argument("--domain", type=int, default=17)
    args = ap.parse_args()
    intervals = [int(x) for x in args.intervals.split(",")]
    tmp = tempfile.mkdtemp(prefix="lpz_bench_pose_")
    try:
        configs = {k: write_config(tmp, args.steps, args.domain, k) for k in intervals}
        results = {k: [] for k in intervals}
        for _ in range(args.repeat):
            for k in intervals:  # alternating: the machine's load hits every interval alike
                results[k].append(run_once(args, tmp, *configs[k]))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    mode = "separate processes" if args.processes else "one process (--agents all --logger)"
    print(f"robot demo, {args.steps} lockstep steps, {mode}, medians of {args.repeat} alternating runs")
    print("| pose_interval | steps/s | vs floor | CPU s per 1000 steps | vs floor | rows recorded | missing |")
    print("|---:|---:|---:|---:|---:|---:|---|")
    floor = intervals[0]
    med = {k: (statistics.median(r[0] for r in results[k]),
               statistics.median(1000 * r[1] / args.steps for r in results[k])) for k in intervals}
    for k in intervals:
        rate, cpu = med[k]
        rows = results[k][0][2]
        missing = sum(1 for r in results[k] if r[3])
        print(f"| {k}{' (floor)' if k == floor else ''} | {rate:.0f} | {rate / med[floor][0]:.2f} | {cpu:.3f} | "
              f"{cpu / med[floor][1]:.2f} | {rows} | {missing} of {args.repeat} runs |")
    print("steps/s of each run: " + "; ".join(f"{k}: " + " ".join(f"{r[0]:.0f}" for r in results[k]) for k in intervals))


if __name__ == "__main__":
    main()
