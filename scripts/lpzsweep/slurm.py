# SPDX-License-Identifier: MIT
"""The Slurm backend: a sweep as one job array (docs/sweeps.md, "On a Slurm cluster").

Array task t runs the runs t*k .. t*k+k-1 of the grid (k = runs_per_task) with the
local code (`sweep.py run-task`, a Scheduler over those runs), so that a run gives
the same result on both backends. The task ids stay those grid positions in every
submission, so resuming submits just the tasks with missing runs (`--array=3,5-7%k`).

What the sweep folder (on a path the nodes share) holds besides the run folders:
  slurm/submissions.json  one entry per sbatch: job ids, array, runs per task, script
  slurm/submit-<n>.sh     the batch script of submission n; slurm/collect-<n>.sh the collector's
  slurm/logs/             the tasks' output (<job>_<task>.out) and the collector's
  <run>/slurm.json        what Slurm said about a task that ended without the run's result
                          (its state: timeout, node_fail, ...); written by `status`, so that the
                          table keeps it after Slurm has forgotten the task
No job database: the state of a task is always asked of Slurm (scontrol for live and recently
ended jobs, then sacct where accounting exists, then jobcomp/filetxt's file where readable).
"""

import hashlib
import json
import os
import shlex
import shutil
import socket
import subprocess
import sys
import time

from . import metrics, results, scheduler, slurmspec, spec

SLURM_DIR = "slurm"
SUBMISSIONS = "submissions.json"
TASK_RECORD = "slurm.json"
# Slurm job states: still going, and ended badly (lower case in the table's status column)
ACTIVE = {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "SUSPENDED", "REQUEUED", "REQUEUE_HOLD",
          "REQUEUE_FED", "RESIZING", "SIGNALING", "STAGE_OUT", "STOPPED", "RESV_DEL_HOLD", "SPECIAL_EXIT"}
SCRIPTS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SWEEP_PY = os.path.join(SCRIPTS, "sweep.py")


class SlurmError(RuntimeError):
    """Slurm refused or is not there: the message says which command and why."""


# -- tasks and runs ----------------------------------------------------------

def task_of(run, runs_per_task):
    return run.index // runs_per_task


def task_runs(sweep, runs_per_task, task):
    return sweep.runs[task * runs_per_task:(task + 1) * runs_per_task]


def needs_running(status, rerun_failed):
    """A run without a result (or a failed one, with --rerun-failed) is missing."""
    return status is None or (status["status"] != "ok" and rerun_failed)


def missing_tasks(sweep, out, runs_per_task, rerun_failed):
    tasks = set()
    for run in sweep.runs:
        if needs_running(results.read_status(os.path.join(out, run.run_id)), rerun_failed):
            tasks.add(task_of(run, runs_per_task))
    return sorted(tasks)


def array_spec(ids, throttle=None):
    """[0, 1, 2, 5, 7, 8] -> '0-2,5,7-8' (+ '%k')."""
    parts, start = [], None
    for i, n in enumerate(ids):
        if start is None:
            start = n
        if i + 1 == len(ids) or ids[i + 1] != n + 1:
            parts.append(str(start) if start == n else f"{start}-{n}")
            start = None
    return ",".join(parts) + (f"%{throttle}" if throttle else "")


def parse_ids(text):
    """'0-2,5,7-8%2' or '[0-2,5]' -> [0, 1, 2, 5, 7, 8] (a task id list as Slurm prints it)."""
    text = text.strip("[]").split("%")[0]
    ids = []
    for part in filter(None, text.split(",")):
        if "-" in part:
            a, b = part.split("-")
            ids.extend(range(int(a), int(b) + 1))
        else:
            ids.append(int(part))
    return ids


def plural(n, word):
    return f"{n} {word}" + ("" if n == 1 else "s")


def grid_digest(sweep):
    """Names the grid: a task refuses to run if the sweep file changed since it was submitted."""
    return hashlib.sha1(" ".join(r.run_id for r in sweep.runs).encode()).hexdigest()[:12]


# -- the batch scripts --------------------------------------------------------

def batch_script(sweep, out, build, res, tasks, options):
    """The array's batch script; `options`: mode, vendor, rerun_failed of the command line."""
    runs = len(sweep.runs)
    per_task = min(res.runs_per_task, runs)
    lines = ["#!/bin/bash",
             f"# lpzdds sweep '{sweep.name}': {plural(runs, 'run')}, {res.runs_per_task} per array task; "
             f"{plural(len(tasks), 'task')} in this submission.",
             "# Written by scripts/sweep.py run --backend slurm (docs/sweeps.md). Each task runs its runs in",
             "# sim_server workers, one per CPU, run after run, each run hosting its agents and logger (worker",
             "# mode; or a process per run, or separate processes), loopback only, each in its own DDS domain.",
             f"#SBATCH --job-name={shlex.quote('lpz-' + sweep.name)}",
             f"#SBATCH --array={array_spec(tasks, res.throttle)}",
             f"#SBATCH --cpus-per-task={res.cpus_per_task}",
             f"#SBATCH --time={slurmspec.task_time(res, sweep.timeout, per_task)}"]
    if res.mem:
        lines.append(f"#SBATCH --mem={res.mem}")
    for key in ("partition", "account", "qos"):
        if getattr(res, key):
            lines.append(f"#SBATCH --{key}={getattr(res, key)}")
    lines.append("#SBATCH --requeue" if res.requeue else "#SBATCH --no-requeue")
    lines += [f"#SBATCH --chdir={shlex.quote(out)}",
              f"#SBATCH --output={shlex.quote(os.path.join(out, SLURM_DIR, 'logs', '%A_%a.out'))}",
              "#SBATCH --open-mode=append"]
    lines += [f"#SBATCH {o}" for o in res.sbatch_options]
    argv = [sys.executable, SWEEP_PY, "run-task", os.path.abspath(sweep.file), "--out", out, "--build", build,
            "--runs-per-task", str(res.runs_per_task), "--expect", grid_digest(sweep)]
    for flag, value in (("--mode", options.get("mode")), ("--dds", options.get("vendor"))):
        if value:
            argv += [flag, value]
    if options.get("rerun_failed"):
        argv.append("--rerun-failed")
    lines += ["# the experiment file may say dds.network: hosts; inside a task nothing leaves the node",
              "export LPZ_NETWORK=local",
              "exec " + " ".join(shlex.quote(a) for a in argv) + ' --task "$SLURM_ARRAY_TASK_ID"', ""]
    return "\n".join(lines)


def collect_script(sweep, out, res, array_job):
    """A one-CPU job after the array (whatever its tasks' ends): writes results.csv while Slurm
    still remembers the tasks (without accounting, only MinJobAge: 300 s by default)."""
    lines = ["#!/bin/bash",
             f"# lpzdds sweep '{sweep.name}': assembles results.csv when array job {array_job} has ended.",
             f"#SBATCH --job-name={shlex.quote('lpz-' + sweep.name + '-collect')}",
             f"#SBATCH --dependency=afterany:{array_job}",
             "#SBATCH --kill-on-invalid-dep=yes",
             "#SBATCH --cpus-per-task=1",
             "#SBATCH --time=0-00:10:00"]
    if res.mem:
        lines.append("#SBATCH --mem=500M")
    for key in ("partition", "account", "qos"):
        if getattr(res, key):
            lines.append(f"#SBATCH --{key}={getattr(res, key)}")
    lines += [f"#SBATCH --chdir={shlex.quote(out)}",
              f"#SBATCH --output={shlex.quote(os.path.join(out, SLURM_DIR, 'logs', 'collect-%j.out'))}",
              "exec " + " ".join(shlex.quote(a) for a in (sys.executable, SWEEP_PY, "status", out)), ""]
    return "\n".join(lines)


# -- Slurm commands -------------------------------------------------------------

def _slurm(argv, check=True, timeout=60):
    if shutil.which(argv[0]) is None:
        raise SlurmError(f"{argv[0]} not found: is Slurm installed on this host (the submit host)?")
    try:
        r = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise SlurmError(f"{' '.join(argv)}: no answer within {timeout} s (is slurmctld up?)")
    if check and r.returncode != 0:
        raise SlurmError(f"{' '.join(argv)} failed: {(r.stderr or r.stdout).strip()}")
    return r


def sbatch(script_path):
    r = _slurm(["sbatch", "--parsable", script_path])
    return r.stdout.strip().split(";")[0]  # "id" or "id;cluster"


def config_values():
    """`scontrol show config` as a dict ({} without Slurm)."""
    try:
        r = _slurm(["scontrol", "show", "config"], check=False)
    except SlurmError:
        return {}
    values = {}
    for line in r.stdout.splitlines():
        key, eq, value = line.partition("=")
        if eq:
            values[key.strip()] = value.strip()
    return values


class TaskState:
    """What Slurm says about one array task."""

    def __init__(self, state, exit_code="", node="", reason="", job_id=""):
        self.state = state.split()[0] if state else "UNKNOWN"  # sacct: "CANCELLED by 0"
        self.exit_code, self.node, self.reason, self.job_id = exit_code, node, reason, job_id

    @property
    def active(self):
        return self.state in ACTIVE

    def describe(self, job, task):
        text = f"slurm job {job}_{task} {self.state}"
        if self.node and self.node != "(null)":
            text += f" on {self.node}"
        if self.exit_code:
            code, _, sig = self.exit_code.partition(":")
            text += f", exit code {code}" + (f" signal {sig}" if sig not in ("", "0") else "")
        if self.state == "CANCELLED" and not (self.node and self.node != "(null)"):
            text += " before it started"
        elif self.reason and self.reason not in ("None", "NonZeroExitCode", "JobArrayTaskLimit", "Priority",
                                                 "Resources", "Dependency"):
            text += f" ({self.reason})"
        return text

    def as_dict(self):
        return {"state": self.state, "exit_code": self.exit_code, "node": self.node, "reason": self.reason}


def _fields(line):
    """'A=1 B=x y C=2' -> dict; values never contain ' X=' for the keys read here."""
    out = {}
    for token in line.split():
        key, eq, value = token.partition("=")
        if eq:
            out[key] = value
    return out


def from_scontrol(job):
    """{task id: TaskState} of an array job as slurmctld knows it (live, and ended within MinJobAge)."""
    r = _slurm(["scontrol", "-o", "show", "job", str(job)], check=False)
    states = {}
    if r.returncode != 0:
        return states  # "Invalid job id specified": ended long ago, or never existed
    for line in r.stdout.splitlines():
        f = _fields(line)
        if f.get("ArrayJobId") != str(job) or "ArrayTaskId" not in f:
            continue
        for task in parse_ids(f["ArrayTaskId"]):  # a pending rest of the array is one record: 3-7%2
            states[task] = TaskState(f.get("JobState", ""), f.get("ExitCode", ""), f.get("NodeList", ""),
                                     f.get("Reason", ""), f.get("JobId", ""))
    return states


def from_sacct(job):
    """{task id: TaskState} from accounting, or {} where there is none (accounting_storage/none)."""
    if shutil.which("sacct") is None:
        return {}
    r = _slurm(["sacct", "-j", str(job), "-X", "-n", "-P", "-o", "JobID,State,ExitCode,NodeList,Reason"],
               check=False)
    states = {}
    if r.returncode != 0:
        return states
    for line in r.stdout.splitlines():
        parts = line.split("|")
        if len(parts) < 4 or "_" not in parts[0]:
            continue
        array_job, _, tasks = parts[0].partition("_")
        if array_job != str(job):
            continue
        for task in parse_ids(tasks):
            states[task] = TaskState(parts[1], parts[2], parts[3], parts[4] if len(parts) > 4 else "")
    return states


def from_jobcomp(job, path):
    """{task id: TaskState} from jobcomp/filetxt's file (one line per ended job; the last one wins)."""
    states = {}
    try:
        with open(path, errors="replace") as f:
            for line in f:
                fields = _fields(line)
                if fields.get("ArrayJobId") == str(job) and fields.get("ArrayTaskId", "").isdigit():
                    states[int(fields["ArrayTaskId"])] = TaskState(fields.get("JobState", ""),
                                                                    fields.get("ExitCode", ""),
                                                                    fields.get("NodeList", ""))
    except OSError:
        pass
    return states


def query(submissions):
    """{job id: {task: TaskState}} for the array jobs of these submissions, from whatever knows."""
    states, jobcomp = {}, None
    for sub in submissions:
        job, wanted = sub["job"], set(parse_ids(sub["array"]))
        known = from_scontrol(job)
        if not wanted <= set(known):
            older = from_sacct(job)
            if not wanted <= set(older) | set(known):
                if jobcomp is None:  # only jobcomp/filetxt's file is plain text we can read
                    config = config_values()
                    jobcomp = config.get("JobCompLoc") if config.get("JobCompType") == "jobcomp/filetxt" else ""
                if jobcomp:
                    older = dict(from_jobcomp(job, jobcomp), **older)
            known = dict(older, **known)  # slurmctld's word is the newest
        states[job] = known
    return states


def active_jobs(out):
    """Job ids of this sweep folder (arrays and collectors) that Slurm still runs or queues."""
    subs = read_submissions(out)
    ids = [s[k] for s in subs for k in ("job", "collect_job") if s.get(k)]
    if not ids or shutil.which("squeue") is None:
        return []
    r = _slurm(["squeue", "-h", "-j", ",".join(ids), "-o", "%F"], check=False)  # %F: the array's job id
    live = set(r.stdout.split()) if r.returncode == 0 else set()
    return [i for i in ids if i in live]


# -- the sweep folder ----------------------------------------------------------

def read_submissions(out):
    try:
        with open(os.path.join(out, SLURM_DIR, SUBMISSIONS)) as f:
            return json.load(f)
    except (OSError, ValueError):
        return []


def _write_json(path, value):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(value, f, indent=1)
    os.replace(tmp, path)


def node_local(path):
    """True if `path` is on a file system the nodes surely do not share (tmpfs, /tmp)."""
    best, fstype = "", ""
    try:
        with open("/proc/mounts") as f:
            for line in f:
                parts = line.split()
                mount = parts[1]
                if (path == mount or path.startswith(mount.rstrip("/") + "/")) and len(mount) > len(best):
                    best, fstype = mount, parts[2]
    except OSError:
        pass
    return fstype in ("tmpfs", "ramfs") or path.startswith(("/tmp/", "/var/tmp/", "/dev/shm/"))


# -- submit --------------------------------------------------------------------

def submit(sweep, out, build, res, options, dry_run=False, stream=sys.stdout, err=sys.stderr):
    """Submits the missing runs as an array (and the collector); returns the submission, or None
    when nothing is missing. dry_run: prints the batch scripts and touches nothing."""
    out = os.path.abspath(out)
    tasks = missing_tasks(sweep, out, res.runs_per_task, options.get("rerun_failed"))
    for run in sweep.runs:
        status = results.read_status(os.path.join(out, run.run_id))
        if status and status["status"] != "ok" and not options.get("rerun_failed"):
            err.write(f"failed before, not rerun (--rerun-failed reruns it): {run.run_id}: {status['error']}\n")
    if not tasks:
        return None
    max_size = config_values().get("MaxArraySize") if not dry_run else None
    if max_size and max_size.isdigit() and tasks[-1] >= int(max_size):
        raise SlurmError(f"the sweep needs array task ids up to {tasks[-1]}, this cluster's MaxArraySize is "
                         f"{max_size}: set slurm.runs_per_task (or --runs-per-task) to at least "
                         f"{-(-len(sweep.runs) // int(max_size))}")
    if node_local(out):
        err.write(f"sweep: note: {out} looks node-local; tasks on other nodes need the sweep folder on a "
                  f"shared file system (--out)\n")
    script = batch_script(sweep, out, build, res, tasks, options)
    n_runs = sum(1 for r in sweep.runs if task_of(r, res.runs_per_task) in tasks)
    if dry_run:
        stream.write(script)
        if res.collect:
            stream.write("\n# and after it, with the array's job id for <ARRAY_JOB>:\n")
            stream.write(collect_script(sweep, out, res, "<ARRAY_JOB>"))
        err.write(f"dry run: would submit {plural(len(tasks), 'array task')} ({plural(n_runs, 'run')}) from {out} "
                  f"with sbatch; nothing written, nothing submitted\n")
        return {"tasks": tasks, "dry_run": True}
    busy = active_jobs(out)
    if busy:
        raise SlurmError(f"job {', '.join(busy)} of this sweep is still queued or running; wait for it "
                         f"(sweep.py status {out}) or cancel it (sweep.py cancel {out})")
    folder = os.path.join(out, SLURM_DIR)
    os.makedirs(os.path.join(folder, "logs"), exist_ok=True)
    subs = read_submissions(out)
    n = len(subs) + 1
    script_path = os.path.join(folder, f"submit-{n}.sh")
    with open(script_path, "w") as f:
        f.write(script)
    job = sbatch(script_path)
    sub = {"job": job, "collect_job": None, "array": array_spec(tasks, res.throttle),
           "runs_per_task": res.runs_per_task, "runs": n_runs, "sweep_file": os.path.abspath(sweep.file),
           "rerun_failed": bool(options.get("rerun_failed")),
           "script": os.path.relpath(script_path, out), "submitted": time.strftime("%Y-%m-%dT%H:%M:%S"),
           "host": socket.gethostname()}
    _write_json(os.path.join(folder, SUBMISSIONS), subs + [sub])  # the job id first: cancel finds it
    if res.collect:
        collect_path = os.path.join(folder, f"collect-{n}.sh")
        with open(collect_path, "w") as f:
            f.write(collect_script(sweep, out, res, job))
        try:
            sub["collect_job"] = sbatch(collect_path)
        except SlurmError as e:
            err.write(f"sweep: the collector job was not submitted ({e}); `sweep.py status {out}` "
                      f"assembles the table\n")
        _write_json(os.path.join(folder, SUBMISSIONS), subs + [sub])
    return sub


# -- status, results ----------------------------------------------------------

def owner(run, submissions, task_sets):
    """(submission, task) that last included this run, or (None, None)."""
    for sub, tasks in zip(reversed(submissions), reversed(task_sets)):
        task = task_of(run, sub["runs_per_task"])
        if task in tasks:
            return sub, task
    return None, None


def failure_record(run, job, task, state, out):
    log = os.path.join(SLURM_DIR, "logs", f"{job}_{task}.out")
    where = f" (log: {log})" if os.path.exists(os.path.join(out, log)) else ""
    return {"run_id": run.run_id, "index": run.index, "params": run.params, "seed": run.seed,
            "status": state.state.lower(), "wall_time": None, "error": state.describe(job, task) + "; no result" + where,
            "metrics": {}, "slurm": dict(state.as_dict(), job=job, task=task)}


def assemble(sweep, out):
    """Writes results.csv (the local table's columns) and returns (runs by state, records).
    A run's row: its own status.json; else, if its task ended without it, Slurm's state
    (kept in the run's slurm.json); no row while its task is queued or running."""
    subs = read_submissions(out)
    states = query(subs) if subs else {}
    task_sets = [set(parse_ids(s["array"])) for s in subs]
    by_state, records = {}, []
    for run in sweep.runs:
        run_dir = os.path.join(out, run.run_id)
        record, label = results.read_status(run_dir), None
        sub, task = owner(run, subs, task_sets)
        state = states.get(sub["job"], {}).get(task) if sub else None
        rerun = record is not None and record["status"] != "ok" and sub and sub.get("rerun_failed")
        if record is not None and not (state and state.active and rerun):
            label = record["status"]  # (a failed run submitted again with --rerun-failed shows as queued)
        elif sub is None:
            label = "not submitted"
        elif state is not None and state.active:
            label = state.state.lower()
            record = None
        elif state is not None:
            if state.state == "COMPLETED":  # the task ended well but left no result for this run
                state = TaskState("FAILED", state.exit_code, state.node, "no result written", state.job_id)
            record = failure_record(run, sub["job"], task, state, out)
            os.makedirs(run_dir, exist_ok=True)  # (a task cancelled before it started made none)
            _write_json(os.path.join(run_dir, TASK_RECORD), record["slurm"])
            label = record["status"]
        else:
            kept = _read_json(os.path.join(run_dir, TASK_RECORD))
            if kept and kept.get("job") == sub["job"]:
                record = failure_record(run, sub["job"], task, TaskState(kept["state"], kept.get("exit_code", ""),
                                                                         kept.get("node", ""), kept.get("reason", "")),
                                        out)
            else:
                record = failure_record(run, sub["job"], task, TaskState(
                    "UNKNOWN", reason="Slurm no longer knows the task: no accounting, ended more than MinJobAge ago"),
                                        out)
            label = record["status"]
        by_state.setdefault(label, []).append((run, record))
        if record is not None:
            records.append(record)
    os.makedirs(out, exist_ok=True)
    results.write_table(os.path.join(out, "results.csv"), records, list(sweep.grid),
                        metrics.columns(sweep.metrics))
    return by_state, records


def _read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def sweep_of(out, sweep_file=None):
    """The sweep of a folder: from the given file, else the one its last submission names."""
    if sweep_file is None:
        subs = read_submissions(out)
        if not subs:
            raise SlurmError(f"{out}: no Slurm submission recorded here (slurm/{SUBMISSIONS}); "
                             f"give the sweep file too")
        sweep_file = subs[-1]["sweep_file"]
    return spec.load(sweep_file)


def print_status(sweep, out, stream=sys.stdout):
    by_state, records = assemble(sweep, out)
    subs = read_submissions(out)
    stream.write(f"sweep {sweep.name} ({out}): {len(sweep.runs)} runs\n")
    for i, sub in enumerate(subs, 1):
        stream.write(f"  submission {i}: job {sub['job']} array {sub['array']} ({plural(sub['runs'], 'run')}, "
                     f"{sub['runs_per_task']} per task), collector {sub.get('collect_job') or '-'}, "
                     f"{sub['submitted']}\n")
    order = ["ok", "failed", "pending", "running"]
    labels = sorted(by_state, key=lambda s: (order.index(s) if s in order else len(order), s))
    stream.write("  " + ", ".join(f"{label} {len(by_state[label])}" for label in labels) + "\n")
    for label in labels:
        if label in ("ok", "pending", "running", "not submitted"):
            continue
        for run, record in by_state[label]:
            stream.write(f"  {label.upper():<10} {run.run_id} {run.params} seed {run.seed}: {record['error']}\n")
    stream.write(f"results: {os.path.join(out, 'results.csv')} ({len(records)} rows)\n")
    return by_state


# -- cancel -------------------------------------------------------------------

def cancel(out, stream=sys.stdout):
    jobs = active_jobs(out)
    if not jobs:
        stream.write(f"{out}: no job of this sweep is queued or running\n")
        return []
    _slurm(["scancel"] + jobs)
    stream.write(f"cancelled job {', '.join(jobs)}; `sweep.py status {out}` shows what ended how, "
                 f"`sweep.py run <sweep file> --backend slurm --out {out}` submits what is missing\n")
    return jobs


# -- waiting --------------------------------------------------------------------

def wait(sweep, out, sub, stream=sys.stderr):
    """Polls squeue until the submission's jobs have left the queue (sbatch --wait polls much more
    slowly), with a progress line like the local backend's."""
    jobs = [j for j in (sub["job"], sub.get("collect_job")) if j]
    tasks = set(parse_ids(sub["array"]))
    runs = [r for r in sweep.runs if task_of(r, sub["runs_per_task"]) in tasks]
    poll = 0.5 if len(runs) <= 100 else 5.0  # the status files are read at every poll
    start, last = time.time(), None
    while True:
        r = _slurm(["squeue", "-h", "-r", "-j", ",".join(jobs), "-o", "%F|%K|%T"], check=False)
        if r.returncode != 0 and "Invalid job id" not in r.stderr:
            raise SlurmError(f"squeue failed: {r.stderr.strip()}")
        states = {}
        for line in r.stdout.split():
            job, task, state = line.split("|")
            if job == sub["job"] and task.isdigit():
                states[int(task)] = state
        if not r.stdout.strip():
            return
        counts = {"done": 0, "failed": 0, "running": 0, "pending": 0}
        for run in runs:
            status = results.read_status(os.path.join(out, run.run_id))
            state = states.get(task_of(run, sub["runs_per_task"]))
            if status is not None and state is None:
                counts["done" if status["status"] == "ok" else "failed"] += 1
            elif state in ("RUNNING", "COMPLETING"):
                counts["running"] += 1
            elif state is not None:
                counts["pending"] += 1
            else:  # its task ended without its result
                counts["failed"] += 1
        line = ", ".join(f"{k} {v}" for k, v in counts.items())
        if line != last:
            stream.write(f"sweep {sweep.name} (slurm job {sub['job']}): {line} of {len(runs)} | elapsed "
                         f"{scheduler._clock(time.time() - start)}\n")
            stream.flush()
            last = line
        time.sleep(poll)


# -- inside a task --------------------------------------------------------------

def run_task(sweep, out, build, task, runs_per_task, expect, options, stream=sys.stderr):
    """The body of array task `task`: its runs through the local Scheduler. Exit status 0 if
    the runs it ran are ok, 1 if one failed, 2 if it cannot run (folder, changed sweep file)."""
    if not os.path.isdir(os.path.join(out, SLURM_DIR)):
        stream.write(f"sweep: {out} is not visible on {socket.gethostname()} (no {SLURM_DIR}/ in it): the sweep "
                     f"folder must be on a file system shared by the submit host and the nodes\n")
        return 2
    if grid_digest(sweep) != expect:
        stream.write(f"sweep: {sweep.file} changed since it was submitted (its runs are not those of the "
                     f"submission): submit again\n")
        return 2
    runs = task_runs(sweep, runs_per_task, task)
    if not runs:
        stream.write(f"sweep: task {task} has no runs ({len(sweep.runs)} runs, {runs_per_task} per task)\n")
        return 2
    os.environ["LPZ_NETWORK"] = "local"  # beats dds.network of the file (docs/configuration.md)
    parallel = int(os.environ.get("SLURM_CPUS_PER_TASK", "1"))
    sched = scheduler.Scheduler(sweep, out, build, jobs=min(parallel, len(runs)), rerun_failed=options.get("rerun_failed"),
                                vendor=options.get("vendor"), mode=options.get("mode"), stream=stream, runs=runs,
                                table=False, scratch=os.path.join(out, SLURM_DIR, "scratch", f"task-{task}"))
    pending = sched.pending_runs()
    stream.write(f"sweep {sweep.name}: task {task} on {socket.gethostname()}: runs "
                 f"{', '.join(r.run_id for r in pending) or 'none'} ({sched.mode} mode, {sched.jobs} at a time)\n")
    records = sched.run(pending)
    failed = [records[r.run_id] for r in pending if records[r.run_id]["status"] != "ok"]
    for r in failed:
        stream.write(f"  FAILED {r['run_id']} {r['params']} seed {r['seed']}: {r['error']}\n")
    shutil.rmtree(sched.scratch, ignore_errors=True)
    return 1 if failed else 0
