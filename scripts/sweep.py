#!/usr/bin/python3
"""Parameter sweeps over lpzdds experiments (docs/sweeps.md).

    scripts/sweep.py run configs/sweeps/sox_eps.yaml [--jobs N] [--out DIR] [--rerun-failed] [--shard i/N]
    scripts/sweep.py list configs/sweeps/sox_eps.yaml         # the runs of the grid, without running them
    scripts/sweep.py merge a.csv b.csv -o results.csv          # the tables of several shards (hosts)
    scripts/sweep.py plot results.csv --x PATH --y METRIC -o summary.png
    scripts/sweep.py bench [--runs 1 2 4 8] [--steps N]        # separate vs batch, simulated s per wall s

Every run gets its own folder runs/<sweep>/<run-id>/ (config.yaml, run.sqlite, process logs,
status.json) and its own DDS domain; results.csv has one row per run. Started again, a sweep
skips finished runs, reruns unfinished ones and reports failed ones (--rerun-failed reruns them).
Exit status: 0 all runs ok, 1 some run failed, 2 a bad sweep file or command line.
"""

import argparse
import os
import signal
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lpzsweep import bench, results, scheduler, spec, summary  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_BUILD = os.environ.get("LPZ_BUILD_DIR", os.path.join(ROOT, "build"))


def cmd_run(args):
    sweep = spec.load(args.sweep, jobs=args.jobs)
    out = args.out or os.path.join("runs", sweep.name)
    sched = scheduler.Scheduler(sweep, out, args.build, jobs=args.jobs, rerun_failed=args.rerun_failed,
                                shard=args.shard, vendor=args.dds, mode=args.mode)
    signal.signal(signal.SIGTERM, _interrupt)  # unwinds: the running process sets are killed
    pending = sched.pending_runs()
    for old in sched.failed_before:
        print(f"failed before, not rerun (--rerun-failed reruns it): {old['run_id']}: {old['error']}")
    records = sched.run(pending)
    ran = [records[r.run_id] for r in sched.runs]
    failed = [r for r in ran if r["status"] != "ok"]
    print(f"sweep {sweep.name}: {len(ran) - len(failed)} ok, {len(failed)} failed of {len(ran)} runs "
          f"({sched.mode} mode, {sched.jobs} at a time); results: {sched.table}")
    for r in failed:
        print(f"  FAILED {r['run_id']} {r['params']} seed {r['seed']}: {r['error']}")
    plot_summary(sweep, sched.table, out)
    return 1 if failed else 0


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def plot_summary(sweep, table, out):
    if not sweep.plot.get("x"):
        return
    target = os.path.join(out, os.path.splitext(os.path.basename(table))[0].replace("results", "summary") + ".png")
    try:
        print(f"summary plot: {summary.plot(table, sweep.plot['x'], sweep.plot['y'], target)}")
    except ValueError as e:
        print(f"no summary plot: {e}")


def cmd_list(args):
    sweep = spec.load(args.sweep)
    runs = spec.shard(sweep.runs, args.shard) if args.shard else sweep.runs
    for r in runs:
        params = " ".join(f"{k}={v}" for k, v in r.params.items())
        print(f"{r.run_id}  seed={r.seed}  {params}")
    print(f"{len(runs)} runs ({' x '.join(str(len(v)) for v in sweep.grid.values()) or '1'} values "
          f"x {len(sweep.seeds)} seeds)", file=sys.stderr)
    return 0


def cmd_merge(args):
    n = results.merge(args.tables, args.o)
    print(f"{args.o}: {n} runs from {len(args.tables)} tables")
    return 0


def cmd_plot(args):
    print(summary.plot(args.table, args.x, args.y, args.o))
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a sweep (resumes an interrupted one)")
    run.add_argument("sweep", help="sweep file (YAML)")
    run.add_argument("--jobs", type=int, help="runs at the same time (default: the file's jobs, else the cores)")
    run.add_argument("--out", help="folder of the sweep (default: runs/<name>)")
    run.add_argument("--rerun-failed", action="store_true", help="run failed runs again too")
    run.add_argument("--shard", help="i/N: run every N-th run starting with the i-th (1..N), for several hosts")
    run.add_argument("--mode", choices=spec.MODES, help="batch: many worlds per sim_server; separate: one "
                                                        "process set per run (default: the file's, else separate)")
    run.add_argument("--dds", help="DDS vendor of every process: fastdds | cyclone")
    run.add_argument("--build", default=DEFAULT_BUILD, help="build folder (default: $LPZ_BUILD_DIR, else build)")
    run.set_defaults(func=cmd_run)
    lst = sub.add_parser("list", help="print the runs of a sweep file")
    lst.add_argument("sweep")
    lst.add_argument("--shard")
    lst.set_defaults(func=cmd_list)
    merge = sub.add_parser("merge", help="merge results tables (shards) into one")
    merge.add_argument("tables", nargs="+")
    merge.add_argument("-o", required=True, help="output table")
    merge.set_defaults(func=cmd_merge)
    plot = sub.add_parser("plot", help="plot a metric against a swept parameter")
    plot.add_argument("table")
    plot.add_argument("--x", required=True, help="swept parameter (a column of the table)")
    plot.add_argument("--y", required=True, help="metric (a column of the table)")
    plot.add_argument("-o", required=True, help="PNG file")
    plot.set_defaults(func=cmd_plot)
    bench.add_parser(sub, DEFAULT_BUILD)
    args = ap.parse_args(argv)
    if getattr(args, "jobs", None) is not None and args.jobs < 1:
        ap.error("--jobs must be >= 1")
    try:
        return args.func(args)
    except spec.SweepError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    except ValueError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\nsweep: interrupted; started again, it resumes", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
