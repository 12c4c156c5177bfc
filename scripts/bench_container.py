#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Runs against the compute bound, measured in the same run (docs/benchmarks.md).

The compute bound is physics + controller + recording in a plain loop without
DDS (build/sim_server/lpz_compute_bound). Against it, interleaved so that a
change in the machine's load hits both alike:
  one     one TwoWheeled run (Sox, everything recorded) in one process
          (sim_server --agents all --logger): its stepping loop, and the whole
          process from launch to exit; start-up = launch to the first step;
  sweep   a sweep of N TwoWheeled runs as the sweep tool runs it by default
          (worker mode: sim_server workers, run after run) and in container mode
          (a process per run), against two bound processes running at the same
          time, N/2 runs each (two cores' bound): their stepping loops alone
          (loop bound) and their whole runs, building the world and opening and
          closing the recording per run (whole-run bound);
  many    R TwoWheeled robots in one world and one process, robot-seconds per
          second, against the bound's loop over the same robots.
The process-per-component way of the same run is shown for reference.

    scripts/bench_container.py [--repeat 3] [--steps 3000] [--sweep-runs 8] [--robots 50] [--kinds] [--sweep-only]
                               [--default-metrics]
"""

import argparse
import datetime
import os
import re
import shutil
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
from lpzsweep import bench as sweep_bench  # noqa: E402

DOMAIN = 77


def experiment(folder, robots, steps, name):
    cfg = {
        "experiment": {"name": name, "seed": 1, "steps": steps, "domain": DOMAIN},
        "sim": {"id": "sim0", "mode": "lockstep", "step_size": 0.01, "control_interval": 1, "realtime_factor": 0,
                "start_check": 0,  # as a sweep's runs (their domain is held): start-up without the check
                "robots": [{"id": f"r{i}", "kind": "TwoWheeled", "position": [3.0 * (i % 8), 3.0 * (i // 8), 0]}
                           for i in range(robots)]},
        "agents": [{"id": f"a{i}", "robot": f"r{i}", "controller": {"kind": "sox"},
                    "wiring": {"kind": "one_to_one", "noise": "colored", "strength": 0.05, "tau": 0.1},
                    "internals_interval": 1} for i in range(robots)],
        "logger": {"id": "log0", "database": os.path.join(folder, name + ".sqlite")},
    }
    path = os.path.join(folder, name + ".yaml")
    with open(path, "w") as f:
        yaml.safe_dump(cfg, f, sort_keys=False)
    return path


def bound(build, robots, seconds, count=1, cpu=None, runs=1, whole=None):
    """Compute-bound processes, `count` at the same time, `runs` runs one after another each: their summed
    robot-seconds per wall second of the stepping loops. `cpu` (a list) gets the loop's CPU microseconds per
    robot-step (of the first process); `whole` (a dict of lists) the summed whole-run rate ("rate", building
    the world and opening and closing the recording included) and the CPU seconds per whole run ("cpu")."""
    argv = [os.path.join(build, "sim_server", "lpz_compute_bound"), "--kind", "TwoWheeled", "--robots", str(robots),
            "--seconds", str(seconds), "--runs", str(runs)]
    procs = [subprocess.Popen(argv, stdout=subprocess.PIPE, text=True) for _ in range(count)]
    total = whole_rate = whole_cpu = 0.0
    for p in procs:
        out, _ = p.communicate()
        fields = dict(kv.split("=", 1) for kv in out.split())
        total += float(fields["robot_seconds_per_s"])
        whole_rate += float(fields["whole_robot_seconds_per_s"])
        whole_cpu += float(fields["whole_cpu"])
        if cpu is not None and p is procs[0]:
            cpu.append(float(fields["cpu"]) * 1e6 / (robots * seconds * 100 * runs))
    if whole is not None:
        whole["rate"].append(whole_rate)
        whole["cpu"].append(whole_cpu / (count * runs))
    return total


def log_time(line, day):
    """The wall-clock time of a spdlog line ("HH:MM:SS.mmm [...")."""
    t = datetime.datetime.strptime(line.split()[0], "%H:%M:%S.%f").time()
    return datetime.datetime.combine(day, t).timestamp()


class Run:
    """One run of the experiment file: loop rate (robot-s per s), launch-to-exit rate, start-up."""

    def __init__(self, build, path, robots, steps, container, env=None):
        sim = os.path.join(build, "sim_server", "sim_server")
        day = datetime.date.today()
        start = time.time()
        if container:
            procs = [subprocess.Popen([sim, "--config", path, "--agents", "all", "--logger"], env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)]
        else:
            agent = os.path.join(build, "controller_agent", "controller_agent")
            logger = os.path.join(build, "logger_service", "logger_service")
            procs = [subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                     for argv in ([sim, "--config", path], [agent, "--config", path, "--all"],
                                  [logger, "--config", path])]
        outs = [p.communicate()[0] for p in procs]
        self.wall = time.time() - start
        for p, out in zip(procs, outs):
            if p.returncode != 0:
                raise SystemExit(f"bench_container: a run failed ({p.args[0]} exited {p.returncode}):\n{out[-3000:]}")
        sim_out = outs[0]
        m = re.search(r"done: (\d+) steps in ([\d.]+) s", sim_out)
        self.loop = robots * int(m.group(1)) * 0.01 / float(m.group(2))
        # CPU of the stepping loop per robot-step: the whole process, and the server's stepping thread.
        c = re.search(r"CPU ([\d.]+) s in the process, ([\d.]+) s in the stepping thread", sim_out)
        robot_steps = robots * int(m.group(1))
        self.cpu_us = float(c.group(1)) * 1e6 / robot_steps if c else 0.0
        self.thread_cpu_us = float(c.group(2)) * 1e6 / robot_steps if c else 0.0
        loop_seconds = float(m.group(2))
        self.whole = robots * steps * 0.01 / self.wall
        running = next(l for l in sim_out.splitlines() if "running in lockstep" in l)
        self.startup = log_time(running, day) - start
        text = "".join(outs)
        self.missing = "none missing" not in text
        with open(path) as f:
            db = yaml.safe_load(f)["logger"]["database"]
        # Recorded at the loop's pace (flow control holds the loop to the logger): values per second of the loop.
        self.values_per_s = values_recorded(db) / loop_seconds if os.path.exists(db) else 0.0
        os.remove(db)


def values_recorded(db):
    """Values in the recording: channels x frames over its sources."""
    con = sqlite3.connect(db)
    try:
        total = 0
        for source_id, table in con.execute("select id, table_name from sources").fetchall():
            (channels,) = con.execute("select count(*) from channels where source_id=?", (source_id,)).fetchone()
            (rows,) = con.execute(f'select count(*) from "{table}"').fetchone()
            total += channels * rows
        return total
    finally:
        con.close()


def median(values):
    return statistics.median(values)


def measure_sweep(args, seconds, folder, rows, b2_whole, jobs, lost):
    """Two cores' bound (two bound processes of N/2 runs each at once), then the sweep as the sweep tool
    runs it by default (worker mode), then in container mode, each with the tool's default jobs."""
    rows["b2"].append(bound(args.build, 1, seconds, count=2, runs=max(args.sweep_runs // 2, 1), whole=b2_whole))
    for mode, key in (("worker", "sweep"), ("container", "sweep_container")):
        m = sweep_bench.measure(args.build, mode, args.sweep_runs, args.steps, "TwoWheeled", folder, jobs=0,
                                metrics=None if args.default_metrics else ("mean_abs_motor",))
        rows[key].append(m.rate)
        rows[key + "_cpu"].append(m.cpu)
        rows[key + "_tool_cpu"].append(m.tool_cpu)
        if m.startup is not None:
            rows[key + "_startup"].append(m.startup)
        jobs[mode] = m.jobs
        lost += [f"sweep ({mode})"] * (m.retries + m.failed)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.environ.get("LPZ_BUILD_DIR", os.path.join(ROOT, "build")))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--steps", type=int, default=3000, help="control steps per run (0.01 s each)")
    ap.add_argument("--sweep-runs", type=int, default=8)
    ap.add_argument("--robots", type=int, default=50, help="robots in the many-robot case")
    ap.add_argument("--many-steps", type=int, default=600)
    ap.add_argument("--kinds", action="store_true", help="first the bound of every robot kind (lpz_compute_bound)")
    ap.add_argument("--sweep-only", action="store_true", help="only the sweep's cases")
    ap.add_argument("--default-metrics", action="store_true",
                    help="the sweep computes the sweep tool's default metrics (the four means), not only mean_abs_motor")
    ap.add_argument("--middleware-too", action="store_true",
                    help="the one-process cases also with LPZ_INPROC=0 (the middleware delivers within the process)")
    args = ap.parse_args()
    folder = tempfile.mkdtemp(prefix="lpzbench_container_")
    print(f"bench_container: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the start; "
          f"medians of {args.repeat}, each figure beside its bound measured just before it")
    if args.kinds:
        print(subprocess.run([os.path.join(args.build, "sim_server", "lpz_compute_bound"), "--seconds", "10"],
                             capture_output=True, text=True).stdout)
    seconds = args.steps * 0.01
    one_path = experiment(folder, 1, args.steps, "one")
    many_path = experiment(folder, args.robots, args.many_steps, "many")
    rows = {k: [] for k in ("b1", "loop", "whole", "startup", "sep_loop", "sep_whole", "sep_startup",
                            "b2", "sweep", "bm", "many_loop", "many_whole", "many_startup", "values_one",
                            "values_many", "mw_loop", "mw_sweep", "mw_many_loop", "b1_cpu", "one_cpu",
                            "one_thread_cpu", "bm_cpu", "many_cpu", "many_thread_cpu", "sweep_container",
                            "sweep_cpu", "sweep_container_cpu", "sweep_tool_cpu", "sweep_container_tool_cpu", "sweep_startup",
                            "sweep_container_startup")}
    b2_whole = {"rate": [], "cpu": []}
    jobs = {}
    lost = []
    try:
        for _ in range(args.repeat):
            if args.sweep_only:
                measure_sweep(args, seconds, folder, rows, b2_whole, jobs, lost)
                continue
            rows["b1"].append(bound(args.build, 1, seconds, cpu=rows["b1_cpu"]))
            one = Run(args.build, one_path, 1, args.steps, container=True)
            rows["loop"].append(one.loop)
            rows["whole"].append(one.whole)
            rows["startup"].append(one.startup)
            rows["values_one"].append(one.values_per_s)
            rows["one_cpu"].append(one.cpu_us)
            rows["one_thread_cpu"].append(one.thread_cpu_us)
            lost += ["one"] if one.missing else []
            sep = Run(args.build, one_path, 1, args.steps, container=False)
            rows["sep_loop"].append(sep.loop)
            rows["sep_whole"].append(sep.whole)
            rows["sep_startup"].append(sep.startup)
            measure_sweep(args, seconds, folder, rows, b2_whole, jobs, lost)
            rows["bm"].append(bound(args.build, args.robots, args.many_steps * 0.01, cpu=rows["bm_cpu"]))
            many = Run(args.build, many_path, args.robots, args.many_steps, container=True)
            rows["many_loop"].append(many.loop)
            rows["many_whole"].append(many.whole)
            rows["many_startup"].append(many.startup)
            rows["values_many"].append(many.values_per_s)
            rows["many_cpu"].append(many.cpu_us)
            rows["many_thread_cpu"].append(many.thread_cpu_us)
            if args.middleware_too:
                mw = dict(os.environ, LPZ_INPROC="0")
                rows["mw_loop"].append(Run(args.build, one_path, 1, args.steps, True, env=mw).loop / rows["b1"][-1])
                os.environ["LPZ_INPROC"] = "0"  # the sweep's processes inherit it
                try:
                    m = sweep_bench.measure(args.build, "worker", args.sweep_runs, args.steps, "TwoWheeled", folder,
                                            jobs=0)
                finally:
                    del os.environ["LPZ_INPROC"]
                rows["mw_sweep"].append(m.rate / rows["b2"][-1])
                rows["mw_many_loop"].append(Run(args.build, many_path, args.robots, args.many_steps, True,
                                                env=mw).loop / rows["bm"][-1])
            lost += ["many"] if many.missing else []
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    rows["b2w"] = b2_whole["rate"]
    rows["sweep_w"] = rows["sweep"]  # the same figures, against the whole-run bound
    rows["sweep_container_w"] = rows["sweep_container"]
    med = {k: median(v) if v else 0.0 for k, v in rows.items()}
    pairs = [("sweep", "b2"), ("sweep_w", "b2w"), ("sweep_container", "b2"), ("sweep_container_w", "b2w")]
    if not args.sweep_only:
        pairs += [("loop", "b1"), ("whole", "b1"), ("sep_loop", "b1"), ("sep_whole", "b1"), ("many_loop", "bm"),
                  ("many_whole", "bm")]
    ratio = {k: median([a / b for a, b in zip(rows[k], rows[base])]) for k, base in pairs}
    print(f"\nrobot-seconds per wall second (one robot: the real-time factor); ratio = median of the per-repeat "
          f"ratios to the bound measured beside it")
    sweep_lines = [
        (f"sweep of {args.sweep_runs} runs, worker mode ({jobs.get('worker')} workers), whole sweep / 2 cores' loop "
         f"bound", "b2", "sweep"),
        (f"sweep of {args.sweep_runs} runs, worker mode, whole sweep / 2 cores' whole-run bound", "b2w", "sweep_w"),
        (f"sweep of {args.sweep_runs} runs, container mode ({jobs.get('container')} at once), whole sweep / loop "
         f"bound", "b2", "sweep_container"),
        (f"sweep of {args.sweep_runs} runs, container mode, whole sweep / whole-run bound", "b2w",
         "sweep_container_w"),
    ]
    lines = [] if args.sweep_only else [
        (f"one run, one process, stepping loop ({args.steps} steps)", "b1", "loop"),
        ("one run, one process, launch to exit", "b1", "whole"),
        ("one run, separate processes, stepping loop", "b1", "sep_loop"),
        ("one run, separate processes, launch to exit", "b1", "sep_whole"),
    ]
    lines += sweep_lines
    if not args.sweep_only:
        lines += [
            (f"{args.robots} robots, one process, stepping loop ({args.many_steps} steps)", "bm", "many_loop"),
            (f"{args.robots} robots, one process, launch to exit", "bm", "many_whole"),
        ]
    width = max(len(name) for name, _, _ in lines)
    print(f"{'case':<{width}} {'bound':>8} {'measured':>9} {'ratio':>7}")
    for name, base, key in lines:
        print(f"{name:<{width}} {med[base]:8.1f} {med[key]:9.1f} {100 * ratio[key]:6.0f}%")
    # The whole-run bound's CPU per run against the sweep's (its processes and the sweep tool): what the two
    # cores must compute per run, which depends far less on the load than wall-clock rates.
    print(f"CPU per run of the sweep (median): whole-run bound {1e3 * median(b2_whole['cpu']):.0f} ms; worker mode "
          f"{1e3 * med['sweep_cpu']:.0f} ms, container mode {1e3 * med['sweep_container_cpu']:.0f} ms (its processes "
          f"and the sweep tool; the tool alone {1e3 * med['sweep_tool_cpu']:.0f} and "
          f"{1e3 * med['sweep_container_tool_cpu']:.0f} ms)")
    def seconds(key):  # none measured (no run's log held both lines): not 0 s
        return f"{med[key]:.3f} s" if rows.get(key) else "n/a"
    print(f"start-up of a sweep's run, its first log line to its first step (median): worker mode "
          f"{seconds('sweep_startup')}, container mode {seconds('sweep_container_startup')}")
    if args.sweep_only:
        print(f"load average {os.getloadavg()[0]:.1f} at the end")
        return 1 if lost else 0
    if args.middleware_too:
        print(f"with LPZ_INPROC=0 (ratios to the same bounds): one run's loop {100 * med['mw_loop']:.0f}%, sweep "
              f"{100 * med['mw_sweep']:.0f}%, {args.robots} robots' loop {100 * med['mw_many_loop']:.0f}%")
    # CPU time hardly depends on the load: what the process spends per robot-step against the bound's loop.
    print(f"\nCPU per robot-step of the stepping loop (median): one run: bound {med['b1_cpu']:.1f} us, one process "
          f"{med['one_cpu']:.1f} us (its stepping thread {med['one_thread_cpu']:.1f} us); {args.robots} robots: bound "
          f"{med['bm_cpu']:.1f} us, one process {med['many_cpu']:.1f} us (its stepping thread "
          f"{med['many_thread_cpu']:.1f} us)")
    print(f"start-up, launch to the first step (median): one process {med['startup']:.3f} s, "
          f"separate processes {med['sep_startup']:.3f} s, {args.robots} robots in one process "
          f"{med['many_startup']:.3f} s")
    print(f"recording (median values per second of the stepping loop): one run {med['values_one'] / 1e6:.2f} M, "
          f"{args.robots} robots {med['values_many'] / 1e6:.2f} M; "
          + ("every logger said none missing" if not lost else f"frames lost in: {', '.join(lost)}"))
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 1 if lost else 0


if __name__ == "__main__":
    sys.exit(main())
