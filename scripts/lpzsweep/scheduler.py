# SPDX-License-Identifier: MIT
"""Runs a sweep: decides what still has to run (resume), groups runs into
units (one run, or a batch of runs in one sim_server), keeps up to `jobs` runs
going, each unit in its own DDS domain, and writes each run's status and the
results table as runs finish."""

import os
import select
import shutil
import sys
import time
from collections import deque

from . import build, domains, launch, metrics, recording, results, spec

POLL = 0.05  # [s]
# The results table is rewritten whole: at every run's end that cost a sweep of thousands of runs more
# than the runs' metrics (7 ms for 1000 rows). While runs end it is rewritten at most this often, and at the end.
TABLE_EVERY = 1.0  # [s]
# Default jobs per core: a run in one process mostly waits while it starts and ends (process start,
# the recording's commits and syncs), so more runs than cores keep the cores busy (docs/sweeps.md).
JOBS_PER_CORE = {"container": 4, "worker": 2}


class Unit:
    """Runs that share one process set: one run (separate) or several (batch)."""

    def __init__(self, runs, batched):
        self.runs, self.batched = runs, batched
        self.procs = self.domain = self.work_dir = self.renames = self.worker = None


class Progress:
    """One line on stderr: done, failed, running, waiting, elapsed and ETA."""

    def __init__(self, name, total, stream=sys.stderr):
        self.name, self.total, self.stream = name, total, stream
        self.tty = stream.isatty()
        self.start = time.time()
        self.finished_here = 0
        self.last = None

    def show(self, done, failed, running, waiting, force=False):
        elapsed = time.time() - self.start
        eta = "?"
        if self.finished_here:
            eta = _clock(elapsed / self.finished_here * (running + waiting))
        line = (f"sweep {self.name}: done {done}, failed {failed}, running {running}, waiting {waiting} "
                f"of {self.total} | elapsed {_clock(elapsed)}, ETA {eta}")
        key = (done, failed, running, waiting)
        if self.tty:
            self.stream.write("\r" + line.ljust(100))
            if force:
                self.stream.write("\n")
        elif key != self.last or force:
            self.stream.write(line + "\n")
        self.stream.flush()
        self.last = key


def _clock(seconds):
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


class Scheduler:
    def __init__(self, sweep, out_dir, build_dir, jobs=None, rerun_failed=False, shard=None, vendor=None,
                 mode=None, stream=sys.stderr, runs=None, table=True, scratch=None):
        """runs, table, scratch: for a Slurm task (slurm.py), which runs a few runs of the sweep
        (runs), writes no results table (table=False: the tasks run at the same time, the table is
        assembled when the array ends) and keeps its batches' scratch apart from other tasks'."""
        self.sweep = sweep
        self.out_dir = out_dir
        self.exe = launch.binaries(build_dir)
        self.mode = mode or sweep.mode
        self.jobs = jobs or sweep.jobs
        if not jobs and not sweep.jobs_given and self.mode in JOBS_PER_CORE:
            self.jobs = JOBS_PER_CORE[self.mode] * (os.cpu_count() or 1)
        self.batch_size = sweep.batch_size if jobs is None else min(sweep.batch_size, jobs)
        self.vendor = vendor
        self.runs = list(runs) if runs is not None else spec.shard(sweep.runs, shard) if shard else list(sweep.runs)
        self.table = os.path.join(out_dir, results_name(shard)) if table else None
        self.scratch = scratch or os.path.join(out_dir, "batches")
        self.rerun_failed = rerun_failed
        self.stream = stream
        self.records = {}      # run id -> status record (finished runs)
        self.failed_before = []
        self.attempts = {}     # run id -> attempts in this session
        self.metric_columns = metrics.columns(sweep.metrics)
        self.workers = []  # worker mode: the sim_server workers, each with its domain
        self.idle = []     # those without a run
        self.table_written = None  # time.monotonic() of the table's last rewrite

    def run_dir(self, run):
        return os.path.join(self.out_dir, run.run_id)

    # -- what to run -------------------------------------------------------

    def pending_runs(self):
        """Runs without a finished status (and failed ones with --rerun-failed); cleans their folders."""
        pending = []
        for run in self.runs:
            status = results.read_status(self.run_dir(run))
            if status and (status["status"] == "ok" or not self.rerun_failed):
                self.records[run.run_id] = status
                if status["status"] != "ok":
                    self.failed_before.append(status)
                continue
            self._clean(self.run_dir(run))
            pending.append(run)
        batches = self.scratch
        if os.path.isdir(batches):  # scratch of an interrupted sweep
            for name in os.listdir(batches):
                self._clean(os.path.join(batches, name), keep=False)
        return pending

    @staticmethod
    def _clean(folder, keep=True):
        if os.path.isdir(folder):
            launch.kill_orphans(folder)
            shutil.rmtree(folder)
        if keep:
            os.makedirs(folder)

    def units(self, runs):
        """Batch mode: batchable runs with equal server settings in groups of batch_size; others alone."""
        if self.mode != "batch" or self.batch_size < 2:
            return deque(Unit([r], False) for r in runs)
        groups, alone = {}, []
        for run in runs:
            if build.batchable(run.config):
                groups.setdefault(build.batch_key(run.config), []).append(run)
            else:
                alone.append(run)
        units = deque()
        for group in groups.values():
            for i in range(0, len(group), self.batch_size):
                chunk = group[i:i + self.batch_size]
                units.append(Unit(chunk, len(chunk) > 1))
        units.extend(Unit([r], False) for r in alone)
        return deque(sorted(units, key=lambda u: u.runs[0].index))

    # -- the loop ----------------------------------------------------------

    def run(self, pending=None):
        """Runs what is pending (default: pending_runs()); returns the records of the finished runs."""
        os.makedirs(self.out_dir, exist_ok=True)
        queue = self.units(self.pending_runs() if pending is None else pending)
        waiting = sum(len(u.runs) for u in queue)
        progress = Progress(self.sweep.name, len(self.runs), self.stream)
        running = []
        progress.show(*self._counts(), 0, waiting)  # what resume found: finished, failed, to run
        try:
            while queue or running:
                while queue and self._room_for(queue[0], running) and self._start(queue[0]):
                    running.append(queue.popleft())
                ended = []
                for unit in list(running):
                    outcome = unit.procs.poll()
                    if outcome is not None:
                        running.remove(unit)
                        self._worker_free(unit.worker)
                        ended.append((unit, outcome))
                # The freed workers get their next runs before the ended runs' metrics are computed.
                while ended and queue and self._room_for(queue[0], running) and self._start(queue[0]):
                    running.append(queue.popleft())
                for unit, outcome in ended:
                    queue.extendleft(reversed(self._finish(unit, outcome, progress)))
                waiting = sum(len(u.runs) for u in queue)
                progress.show(*self._counts(), sum(len(u.runs) for u in running), waiting)
                if not ended:
                    wait_for_news(running, POLL)
        finally:
            self.write_table()  # every finished run, also when interrupted (first: the clean-up may fail)
            for unit in running:  # interrupted: those runs stay unfinished, resume reruns them
                unit.procs.kill()
                if unit.domain:
                    unit.domain.release()
            for worker in self.workers:  # their input ends: idle ones exit (killed ones are gone)
                worker.close()
                if worker.exited() == 0:
                    os.remove(worker.log_path)
            self.workers, self.idle = [], []
        progress.show(*self._counts(), 0, 0, force=True)
        try:
            os.rmdir(self.scratch)  # only if empty: scratch of the batches
        except OSError:
            pass
        return self.records

    def _room_for(self, unit, running):
        busy = sum(len(u.runs) for u in running)
        return busy == 0 or busy + len(unit.runs) <= self.jobs

    def _counts(self):
        failed = sum(1 for r in self.records.values() if r["status"] != "ok")
        return len(self.records) - failed, failed

    def _worker(self):
        """An idle worker (a new one while fewer than jobs run), or None when no domain is free."""
        if self.idle:
            return self.idle.pop()
        domain = domains.acquire()
        if domain is None:
            return None
        os.makedirs(self.scratch, exist_ok=True)
        log = os.path.join(self.scratch, f"worker{len(self.workers) + 1}_{os.getpid()}.log")
        worker = launch.Worker(self.exe, domain, log, self.vendor)
        self.workers.append(worker)
        return worker

    def _worker_free(self, worker):
        """After its run: idle again, or gone (killed at a timeout, crashed)."""
        if worker is None:
            return
        if worker.exited() is None:
            self.idle.append(worker)
        else:
            self.workers.remove(worker)
            worker.kill()
            worker.domain.release()

    def _start(self, unit):
        if self.mode == "worker" and not unit.batched:
            config = build.run_config(unit.runs[0], self.sweep.base_dir)
            if config.get("agents"):  # (a worker hosts all agents of each run: a file without them runs alone)
                unit.worker = self._worker()
                if unit.worker is None:
                    return False
                unit.work_dir = self.run_dir(unit.runs[0])
                config_file = os.path.join(unit.work_dir, "config.yaml")
                build.write(config, config_file)
                unit.procs = launch.WorkerRun(unit.worker, unit.runs[0].run_id, config_file, unit.work_dir,
                                              self.sweep.timeout)
                return True
        unit.domain = domains.acquire()
        if unit.domain is None:
            return False  # every domain id is taken: wait for a unit to end
        if unit.batched:
            unit.work_dir = os.path.join(self.scratch, unit.runs[0].run_id)
            os.makedirs(unit.work_dir, exist_ok=True)
            configs = [build.run_config(r, self.sweep.base_dir) for r in unit.runs]
            config, unit.renames = build.batch_config(f"{self.sweep.name}_batch", configs)
            for run, run_config in zip(unit.runs, configs):
                build.write(run_config, os.path.join(self.run_dir(run), "config.yaml"))
        else:
            unit.work_dir = self.run_dir(unit.runs[0])
            config = build.run_config(unit.runs[0], self.sweep.base_dir)
        config_file = os.path.join(unit.work_dir, "batch.yaml" if unit.batched else "config.yaml")
        build.write(config, config_file)
        agent_ids = [a["id"] for a in config.get("agents") or []]
        unit.procs = launch.ProcessSet(self.exe, config_file, agent_ids, unit.work_dir, unit.domain,
                                       self.sweep.timeout, self.vendor, one_agent_process=unit.batched,
                                       container=self.mode in ("container", "worker"))
        return True

    def _finish(self, unit, outcome, progress):
        """Records the unit's runs; returns units to run again (the runs of a failed batch, alone)."""
        if unit.domain:
            unit.domain.release()
        if unit.batched and not outcome.ok and lost_frames_only(outcome) and self._may_retry(unit.runs):
            self.note(f"batch {unit.runs[0].run_id} (+{len(unit.runs) - 1}): {outcome.failures[0][1]}; trying again")
            self._clean(unit.work_dir, keep=False)
            return [Unit(unit.runs, True)]
        if unit.batched and not outcome.ok:
            # Which world broke the batch is not always clear (a bad robot parameter stops the
            # sim_server): its runs go again one by one, and only the bad one fails.
            self.note(f"batch {unit.runs[0].run_id} (+{len(unit.runs) - 1}) failed "
                      f"({outcome.failures[0][1]}); running its runs alone")
            retry = []
            for run in unit.runs:
                self._clean(self.run_dir(run))
                retry.append(Unit([run], False))
            self._clean(unit.work_dir, keep=False)
            return retry
        retry = []
        for i, run in enumerate(unit.runs):
            if unit.batched:
                self._take_out_of_batch(unit, i, run)
            record, transient = self._record(run, outcome, outcome.wall)
            if transient and self._may_retry([run]):
                self.note(f"{run.run_id}: {record['error']}; trying again")
                self._clean(self.run_dir(run))
                retry.append(Unit([run], False))
                continue
            results.write_status(self.run_dir(run), record)
            self.records[run.run_id] = record
            progress.finished_here += 1
        if unit.batched:
            shutil.rmtree(unit.work_dir, ignore_errors=True)
        if self.table_written is None or time.monotonic() - self.table_written >= TABLE_EVERY:
            self.write_table()
        return retry

    def _may_retry(self, runs):
        """Counts an attempt of each run; true while they have retries left."""
        for run in runs:
            self.attempts[run.run_id] = self.attempts.get(run.run_id, 0) + 1
        return all(self.attempts[r.run_id] <= self.sweep.retries for r in runs)

    def note(self, text):
        self.stream.write(("\n" if self.stream.isatty() else "") + f"sweep {self.sweep.name}: {text}\n")

    def _take_out_of_batch(self, unit, i, run):
        """The run's own recording and logs, as if it had run alone."""
        run_dir = self.run_dir(run)
        renames = unit.renames[i]
        with open(os.path.join(run_dir, "config.yaml")) as f:
            config_text = f.read()
        recording.split(os.path.join(unit.work_dir, build.BATCH_DATABASE), os.path.join(run_dir, build.DATABASE),
                        renames, config_text, run.config["experiment"].get("name", "experiment"))
        for name in os.listdir(unit.work_dir):
            if name in ("sim_server.log", "logger_service.log", "batch.yaml"):
                shutil.copy(os.path.join(unit.work_dir, name), run_dir)
        batch_agent = next(k for k in renames if k.startswith("a"))
        own_log = os.path.join(unit.work_dir, f"agent_{batch_agent}.log")
        run_log = os.path.join(run_dir, f"agent_{renames[batch_agent]}.log")
        if os.path.exists(own_log):
            shutil.copy(own_log, run_log)
        else:  # the batch's agents shared one process: this agent's lines of its log
            with open(os.path.join(unit.work_dir, launch.AGENTS + ".log"), errors="replace") as f:
                text = launch.agent_log(f.read(), batch_agent)
            with open(run_log, "w") as f:
                f.write(text)
        with open(os.path.join(run_dir, "batch.txt"), "w") as f:
            f.write(f"ran as world w{i} (robot r{i}, agent a{i}) of a batch of {len(unit.runs)}: "
                    + " ".join(r.run_id for r in unit.runs) + "\n")

    def _record(self, run, outcome, wall):
        """(status record, whether the failure is worth a retry: frames lost, not a bad parameter)."""
        if not outcome.ok:
            error = "; ".join(m for _, m in outcome.failures)
            return results.status_record(run, False, wall, error, {}), lost_frames_only(outcome)
        config = build.run_config(run, self.sweep.base_dir)
        try:
            values = metrics.compute(os.path.join(self.run_dir(run), build.DATABASE), config, self.sweep.metrics)
        except metrics.IncompleteRecording as e:
            return results.status_record(run, False, wall, str(e), {}), True
        except (metrics.MetricError, OSError, ValueError, KeyError, IndexError) as e:
            return results.status_record(run, False, wall, f"metrics: {e}", {}), False
        return results.status_record(run, True, wall, "", values), False

    def write_table(self):
        self.table_written = time.monotonic()
        if self.table is None:
            return
        records = [self.records[r.run_id] for r in self.runs if r.run_id in self.records]
        results.write_table(self.table, records, list(self.sweep.grid), self.metric_columns)


def wait_for_news(running, timeout):
    """Sleeps up to `timeout`, less when a worker answers (process sets are polled)."""
    answers = [u.procs.worker.proc.stdout for u in running if isinstance(u.procs, launch.WorkerRun)]
    if answers and len(answers) == len(running):
        select.select(answers, [], [], timeout)
    else:
        time.sleep(timeout)


def lost_frames_only(outcome):
    """Only the logger failed, and because frames were missing: worth another attempt."""
    # A sim_server exits 5 only when it hosts the logger (container and worker mode).
    return all(name in ("logger_service", "sim_server") and launch.LOGGER_LOST_FRAMES in message
               for name, message in outcome.failures)


def results_name(shard):
    if not shard:
        return "results.csv"
    i, n = shard.split("/")
    return f"results-shard{i}of{n}.csv"
