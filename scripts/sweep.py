#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Parameter sweeps over lpzdds experiments (docs/sweeps.md).

    scripts/sweep.py run configs/sweeps/sox_eps.yaml [--jobs N] [--out DIR] [--rerun-failed] [--shard i/N]
    scripts/sweep.py list configs/sweeps/sox_eps.yaml         # the runs of the grid, without running them
    scripts/sweep.py check configs/sweeps/sox_eps.yaml        # every run's experiment checked (lpz check)
    scripts/sweep.py merge a.csv b.csv -o results.csv          # the tables of several shards (hosts)
    scripts/sweep.py plot results.csv --x PATH --y METRIC -o summary.png
    scripts/sweep.py bench [--runs 1 2 4 8] [--steps N]        # container, separate, batch: simulated s per wall s

On a Slurm cluster (docs/sweeps.md): the same file as one job array, resources from its slurm: section

    scripts/sweep.py run SWEEP.yaml --backend slurm [--throttle K] [--dry-run] [--wait] [--out SHARED_DIR]
    scripts/sweep.py status SHARED_DIR      # asks Slurm; assembles results.csv
    scripts/sweep.py cancel SHARED_DIR
    scripts/sweep.py bench-slurm [--runs 8] [--steps 300]  # local vs a job array on a one-node Slurm (root)

A submission to Slurm is checked first (as `sweep.py check`) and refused, exit 2, when any run's
experiment has a problem (--no-check submits anyway). Every run gets its own folder runs/<sweep>/<run-id>/ (config.yaml, run.sqlite, process logs,
status.json) and its own DDS domain; results.csv has one row per run. Started again, a sweep
skips finished runs, reruns unfinished ones and reports failed ones (--rerun-failed reruns them).
Exit status: 0 all runs ok, 1 some run failed, 2 a bad sweep file or command line,
3 Slurm refused or is not reachable.
"""

import argparse
import os
import signal
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lpzsweep import bench, benchslurm, check, results, scheduler, slurm, slurmspec, spec  # noqa: E402
import lpzversion  # noqa: E402
import run_experiment  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_BUILD = run_experiment.default_build()


SLURM_OPTIONS = ("partition", "cpus_per_task", "mem", "time", "runs_per_task", "throttle")


def cmd_run(args):
    sweep = spec.load(args.sweep, jobs=args.jobs)
    # absolute: the processes of a run start in its folder, and read their config from there
    out = os.path.abspath(args.out or os.path.join("runs", sweep.name))
    if args.backend == "slurm":
        return cmd_submit(args, sweep, out)
    given = [o for o in SLURM_OPTIONS + ("dry_run", "wait", "no_check") if getattr(args, o) not in (None, False)]
    if given:
        raise spec.SweepError("command line", "--" + given[0].replace("_", "-"), "is for --backend slurm")
    busy = slurm.active_jobs(out)
    if busy:  # the local scheduler would clean the run folders the Slurm tasks work in
        raise slurm.SlurmError(f"Slurm job {', '.join(busy)} of this sweep still runs in {out}: "
                               f"`sweep.py cancel {out}` first, or wait")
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


def cmd_submit(args, sweep, out):
    """The sweep as a Slurm job array: the missing runs only (resume)."""
    if args.shard or args.jobs:
        raise spec.SweepError("command line", "--shard" if args.shard else "--jobs",
                              "is for the local backend; Slurm runs --throttle tasks at a time")

    def fail(key, message):
        raise spec.SweepError("command line", key, message)
    res = slurmspec.override(sweep.slurm, fail, **{o: getattr(args, o) for o in SLURM_OPTIONS})
    options = {"mode": args.mode, "vendor": args.dds, "rerun_failed": args.rerun_failed}
    build = os.path.abspath(args.build)
    if not args.no_check:  # nothing is queued that would fail on a bad value
        found = check.problems(sweep, check.find_lpz(build))
        if found:
            print("\n".join(found), file=sys.stderr)
            print(f"sweep {sweep.name}: not submitted: {slurm.plural(len(found), 'problem')} in the runs' "
                  f"experiments (sweep.py check {args.sweep})", file=sys.stderr)
            return 2
    if not args.dry_run:
        scheduler.launch.binaries(build)  # the executables exist (on the shared path) before anything is queued
    sub = slurm.submit(sweep, out, build, res, options, dry_run=args.dry_run)
    if args.dry_run:
        return 0
    if sub is None:
        by_state, _ = slurm.assemble(sweep, out)
        ok = len(by_state.get("ok", []))
        print(f"sweep {sweep.name}: nothing to submit: {ok} ok, {len(sweep.runs) - ok} failed of {len(sweep.runs)} "
              f"runs; results: {os.path.join(out, 'results.csv')}")
        return 0 if ok == len(sweep.runs) else 1
    print(f"sweep {sweep.name}: submitted {slurm.plural(sub['runs'], 'run')} as Slurm job {sub['job']} "
          f"(array {sub['array']}, {slurm.plural(res.runs_per_task, 'run')} per task)" + (f", collector job {sub['collect_job']}" if sub["collect_job"] else "")
          + f"; folder {out}")
    if not args.wait:
        print(f"  sweep.py status {out}    sweep.py cancel {out}")
        return 0
    try:
        slurm.wait(sweep, out, sub)
    except KeyboardInterrupt:
        print(f"\nsweep: stopped waiting; the jobs go on (sweep.py status {out}, sweep.py cancel {out})",
              file=sys.stderr)
        return 130
    by_state = slurm.print_status(sweep, out)
    plot_summary(sweep, os.path.join(out, "results.csv"), out)
    return 0 if len(by_state.get("ok", [])) == len(sweep.runs) else 1


def _folder_and_sweep(args):
    """status/cancel take the sweep folder, or the sweep file (folder: --out, else runs/<name>)."""
    if os.path.isdir(args.target):
        return os.path.abspath(args.target), None
    sweep = spec.load(args.target)
    return os.path.abspath(args.out or os.path.join("runs", sweep.name)), sweep


def cmd_status(args):
    out, sweep = _folder_and_sweep(args)
    sweep = sweep or slurm.sweep_of(out)
    by_state = slurm.print_status(sweep, out)
    return 0 if len(by_state.get("ok", [])) == len(sweep.runs) else 1 if args.exit_status else 0


def cmd_cancel(args):
    out, _ = _folder_and_sweep(args)
    slurm.cancel(out)
    return 0


def cmd_run_task(args):
    sweep = spec.load(args.sweep)
    signal.signal(signal.SIGTERM, _interrupt)  # scancel, time limit, node down: the run sets are killed
    options = {"mode": args.mode, "vendor": args.dds, "rerun_failed": args.rerun_failed}
    return slurm.run_task(sweep, os.path.abspath(args.out), os.path.abspath(args.build), args.task,
                          args.runs_per_task, args.expect, options)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def plot_summary(sweep, table, out):
    if not sweep.plot.get("x"):
        return
    from lpzsweep import summary  # matplotlib: a third of a second, paid only where a plot is drawn
    target = os.path.join(out, os.path.splitext(os.path.basename(table))[0].replace("results", "summary") + ".png")
    try:
        print(f"summary plot: {summary.plot(table, sweep.plot['x'], sweep.plot['y'], target)}")
    except ValueError as e:
        print(f"no summary plot: {e}")


def cmd_check(args):
    sweep = spec.load(args.sweep)
    found = check.problems(sweep, check.find_lpz(args.build, args.lpz))
    for message in found:
        print(message, file=sys.stderr)
    if found:
        if not args.quiet:
            print(f"{args.sweep}: {slurm.plural(len(found), 'problem')} in the experiments of "
                  f"{slurm.plural(len(sweep.runs), 'run')}", file=sys.stderr)
        return 2
    if not args.quiet:
        print(f"{args.sweep}: ok ({slurm.plural(len(sweep.runs), 'run')} checked)")
    return 0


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
    from lpzsweep import summary
    print(summary.plot(args.table, args.x, args.y, args.o))
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=lpzversion.version_line())
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a sweep (resumes an interrupted one)")
    run.add_argument("sweep", help="sweep file (YAML)")
    run.add_argument("--jobs", type=int, help="runs at the same time (default: the file's jobs, else the cores)")
    run.add_argument("--out", help="folder of the sweep (default: runs/<name>)")
    run.add_argument("--rerun-failed", action="store_true", help="run failed runs again too")
    run.add_argument("--shard", help="i/N: run every N-th run starting with the i-th (1..N), for several hosts")
    run.add_argument("--mode", choices=spec.MODES,
                     help="worker: one sim_server per job running run after run, each hosting its agents and "
                          "logger; container: one such process per run; separate: a process per component of "
                          "each run; batch: many worlds per sim_server (default: the file's, else worker)")
    run.add_argument("--dds", help="DDS vendor of every process: fastdds | cyclone")
    run.add_argument("--build", default=DEFAULT_BUILD, help="build folder (default: $LPZ_BUILD_DIR, else build)")
    run.add_argument("--backend", choices=("local", "slurm"), default="local",
                     help="local: runs here (default); slurm: submits a job array (docs/sweeps.md)")
    on_slurm = run.add_argument_group("slurm backend (override the sweep file's slurm: section)")
    on_slurm.add_argument("--throttle", help="at most K array tasks at once (%%K)")
    on_slurm.add_argument("--runs-per-task", help="runs per array task (default 1)")
    on_slurm.add_argument("--cpus-per-task", help="CPUs per task: its runs at the same time")
    on_slurm.add_argument("--mem", help="memory per task: 500M, 4G")
    on_slurm.add_argument("--time", help="time limit per task: 90 (minutes), 0:30:00, 1-00:00:00")
    on_slurm.add_argument("--partition")
    on_slurm.add_argument("--dry-run", action="store_true", help="print the batch script; submit nothing")
    on_slurm.add_argument("--wait", action="store_true", help="wait for the array, then print the status")
    on_slurm.add_argument("--no-check", action="store_true",
                          help="submit without checking the runs' experiments first (a bad run fails in its task)")
    run.set_defaults(func=cmd_run)
    st = sub.add_parser("status", help="Slurm backend: what each run's task did (asks Slurm), results.csv")
    st.add_argument("target", help="the sweep folder, or the sweep file (folder: --out, else runs/<name>)")
    st.add_argument("--out")
    st.add_argument("--exit-status", action="store_true", help="exit 1 unless every run is ok")
    st.set_defaults(func=cmd_status)
    cancel = sub.add_parser("cancel", help="Slurm backend: cancel the sweep's queued and running tasks")
    cancel.add_argument("target", help="the sweep folder, or the sweep file")
    cancel.add_argument("--out")
    cancel.set_defaults(func=cmd_cancel)
    task = sub.add_parser("run-task", help="(what a Slurm array task runs) the runs of one task")
    task.add_argument("sweep")
    task.add_argument("--out", required=True)
    task.add_argument("--task", type=int, required=True, help="the array task id")
    task.add_argument("--runs-per-task", type=int, required=True)
    task.add_argument("--expect", required=True, help="the grid's digest at submission")
    task.add_argument("--build", default=DEFAULT_BUILD)
    task.add_argument("--mode", choices=spec.MODES)
    task.add_argument("--dds")
    task.add_argument("--rerun-failed", action="store_true")
    task.set_defaults(func=cmd_run_task)
    chk = sub.add_parser("check", help="check the sweep file and every run's experiment (lpz check); exit 2 "
                                       "on a problem")
    chk.add_argument("sweep")
    chk.add_argument("--build", default=DEFAULT_BUILD, help="build folder with lpz (default: $LPZ_BUILD_DIR, "
                                                            "else build)")
    chk.add_argument("--lpz", help="the lpz executable (default: the build folder's, else on PATH)")
    chk.add_argument("--quiet", action="store_true", help="print the problems only")
    chk.set_defaults(func=cmd_check)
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
    benchslurm.add_parser(sub, DEFAULT_BUILD)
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
    except check.CheckError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    except slurm.SlurmError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("\nsweep: interrupted; started again, it resumes", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
