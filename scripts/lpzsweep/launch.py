# SPDX-License-Identifier: MIT
"""The processes of one run or batch (logger_service, controller_agents,
sim_server, as scripts/run_experiment.py starts them), watched without
blocking so that one scheduler thread can keep many sets going."""

import json
import os
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import run_experiment  # noqa: E402  (scripts/run_experiment.py: where the executables are)

PIDS_FILE = "pids"
AGENTS = "agents"  # the process of a batch's agents, when they share one
LOGGER_LOST_FRAMES = "exited with 5"  # logger_service (or a sim_server hosting the logger): frames were missing
GRACE = 15.0  # [s] for the agents and the logger to finish after the sim_server did


def binaries(build_dir):
    """{process name: executable}; SystemExit naming the missing one (run_experiment's check)."""
    return {name: run_experiment.binary(build_dir, name) for name in ("sim_server", "controller_agent",
                                                                      "logger_service")}


class Outcome:
    def __init__(self, codes, failures, wall):
        self.codes = codes        # process name -> exit code
        self.failures = failures  # [(process name, message)]
        self.wall = wall

    @property
    def ok(self):
        return not self.failures


class RunLogs:
    """The logs of a run's processes in its work_dir, one `<name>.log` each."""

    def log_text(self, name):
        try:
            with open(os.path.join(self.work_dir, name + ".log"), errors="replace") as f:
                return f.read()
        except OSError:
            return ""

    def error_line(self, name):
        return error_line(self.log_text(name))


class ProcessSet(RunLogs):
    """logger, agents, sim for one experiment file in one DDS domain; logs in work_dir. With
    `container`, one sim_server hosting the agents and the logger (--agents all --logger):
    one process, its log sim_server.log; it exits 5 when the logger found frames missing."""

    def __init__(self, exe, config_file, agent_ids, work_dir, domain, timeout, vendor=None, one_agent_process=False,
                 container=False):
        self.work_dir = work_dir
        self.start = time.time()
        self.deadline = self.start + timeout
        self.sim_done_at = None
        common = ["--config", config_file, "--domain", str(domain.id)] + (["--dds", vendor] if vendor else [])
        if container:
            hosted = (["--agents", "all"] if agent_ids else []) + ["--logger"]
            self.procs = {"sim_server": self._spawn("sim_server", [exe["sim_server"]] + common + hosted, domain)}
            self._write_pids()
            return
        self.procs = {"logger_service": self._spawn("logger_service", [exe["logger_service"]] + common, domain)}
        if one_agent_process and len(agent_ids) > 1:
            # A batch's agents share one process and DDS participant (controller_agent --agent a --agent b ...):
            # many worlds on few cores. Its log tags every line with the agent's id (see agent_log).
            self.procs[AGENTS] = self._spawn(AGENTS, [exe["controller_agent"]] + common
                                             + [x for a in agent_ids for x in ("--agent", a)], domain)
        else:
            for agent in agent_ids:
                self.procs["agent_" + agent] = self._spawn("agent_" + agent, [exe["controller_agent"]] + common
                                                           + ["--agent", agent], domain)
        self.procs["sim_server"] = self._spawn("sim_server", [exe["sim_server"]] + common, domain)
        self._write_pids()

    def _spawn(self, name, argv, domain):
        log = open(os.path.join(self.work_dir, name + ".log"), "w")
        # Own session: killed as a group. The domain's lock fds are inherited (see domains.py).
        proc = subprocess.Popen(argv, cwd=self.work_dir, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True, pass_fds=domain.fds)
        log.close()
        return proc

    def _write_pids(self):
        with open(os.path.join(self.work_dir, PIDS_FILE), "w") as f:
            for p in self.procs.values():
                f.write(f"{p.pid} {start_time(p.pid)}\n")

    def poll(self):
        """None while running, else the Outcome (the set is cleaned up)."""
        codes = {name: p.poll() for name, p in self.procs.items()}
        failed = [name for name, c in codes.items() if c not in (None, 0)]
        now = time.time()
        if codes["sim_server"] == 0 and self.sim_done_at is None:
            self.sim_done_at = now
        if failed:
            self.kill()
            return Outcome(self._codes(), [(n, f"{n} exited with {codes[n]}: {self.error_line(n)}") for n in failed],
                           now - self.start)
        if all(c == 0 for c in codes.values()):
            return Outcome(codes, [], now - self.start)
        if now > self.deadline or (self.sim_done_at and now - self.sim_done_at > GRACE):
            waiting = [n for n, c in codes.items() if c is None]
            self.kill()
            why = "the run's timeout" if now > self.deadline else f"{GRACE:.0f} s after the sim_server ended"
            return Outcome(self._codes(), [(n, f"{n} still running at {why}: {self.error_line(n)}")
                                           for n in waiting], now - self.start)
        return None

    def _codes(self):
        return {name: p.poll() for name, p in self.procs.items()}

    def kill(self):
        for p in self.procs.values():
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait()


def agent_log(text, agent_id):
    """One agent's lines of a shared agent process's log: its own ("[id]") and the process's that name it."""
    own = f"[{agent_id}]"
    lines = [l for l in text.splitlines(keepends=True)
             if own in l or (("[agents]" in l or l.startswith("controller_agent:")) and f" {agent_id} " in l
                             or l.startswith(f"controller_agent: {agent_id}:"))]
    return "".join(lines)


def error_line(text):
    """The line that says why a process failed: its main()'s message, else the last error, else the last line."""
    lines = [l.strip() for l in text.splitlines() if l.strip()]
    for marker in (": configuration error:", ": error:"):
        for line in reversed(lines):
            if marker in line:
                return line
    for line in reversed(lines):
        if "error" in line.lower() or line.split(":")[0] in ("sim_server", "controller_agent", "logger_service"):
            return line
    return lines[-1] if lines else "(no output)"


def start_time(pid):
    """The process's start time in clock ticks (field 22 of /proc/pid/stat): tells a reused pid apart."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return int(f.read().rsplit(")", 1)[1].split()[19])
    except (OSError, IndexError, ValueError):
        return -1


def kill_orphans(work_dir):
    """Kills what a killed sweep left running in this folder (its pids file), if still the same processes."""
    try:
        with open(os.path.join(work_dir, PIDS_FILE)) as f:
            entries = [line.split() for line in f if line.strip()]
    except OSError:
        return
    for pid, started in entries:
        if start_time(int(pid)) == int(started) != -1:
            try:
                os.killpg(int(pid), signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


class Worker:
    """One `sim_server --worker --agents all --logger` (docs/sweeps.md): runs sent to it one after
    another, each run as a fresh container process would run it, in one process and DDS domain held
    for the worker's life. Its own output (outside runs) goes to `log_path`."""

    def __init__(self, exe, domain, log_path, vendor=None):
        self.domain = domain
        argv = ([exe["sim_server"], "--worker", "--agents", "all", "--logger", "--domain", str(domain.id)]
                + (["--dds", vendor] if vendor else []))
        self.log_path = log_path
        with open(log_path, "w") as log:
            self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=log,
                                         start_new_session=True, pass_fds=domain.fds)
        os.set_blocking(self.proc.stdout.fileno(), False)
        self.pending = b""

    @property
    def pid(self):
        return self.proc.pid

    def send(self, run_id, config_file, work_dir):
        request = {"id": run_id, "config": os.path.abspath(config_file), "dir": os.path.abspath(work_dir),
                   "log": "sim_server.log"}
        self.proc.stdin.write((json.dumps(request) + "\n").encode())
        self.proc.stdin.flush()

    def answer(self):
        """The answer to the run sent (a dict), or None while it runs."""
        try:
            chunk = self.proc.stdout.read()
        except BlockingIOError:
            chunk = None
        if chunk:
            self.pending += chunk
        if b"\n" not in self.pending:
            return None
        line, self.pending = self.pending.split(b"\n", 1)
        return json.loads(line)

    def exited(self):
        return self.proc.poll()

    def close(self):
        """No more runs: the worker ends once its input ends."""
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=GRACE)
        except subprocess.TimeoutExpired:
            self.kill()
        self.domain.release()

    def kill(self):
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait()


class WorkerRun(RunLogs):
    """A run in a Worker, watched as a ProcessSet is (poll, kill, logs): one "process",
    sim_server, whose exit code is the worker's answer for the run."""

    def __init__(self, worker, run_id, config_file, work_dir, timeout):
        self.worker, self.work_dir = worker, work_dir
        self.start = time.time()
        self.deadline = self.start + timeout
        with open(os.path.join(work_dir, PIDS_FILE), "w") as f:  # a killed sweep's worker is found by resume
            f.write(f"{worker.pid} {start_time(worker.pid)}\n")
        worker.send(run_id, config_file, work_dir)

    def poll(self):
        answer = self.worker.answer()
        now = time.time()
        if answer is not None:
            self._done()
            code = answer["code"]
            if code == 0 and not answer.get("stopped"):
                return Outcome({"sim_server": 0}, [], now - self.start)
            why = answer.get("error") or self.error_line("sim_server")
            stopped = " (stopped by a signal)" if answer.get("stopped") else ""
            return Outcome({"sim_server": code}, [("sim_server", f"sim_server exited with {code}{stopped}: {why}")],
                           now - self.start)
        exited = self.worker.exited()
        if exited is not None:
            self._done()
            return Outcome({"sim_server": exited}, [("sim_server", f"sim_server (worker) ended with {exited} during "
                                                                   f"the run: {self.error_line('sim_server')}")],
                           now - self.start)
        if now > self.deadline:
            self.kill()
            return Outcome({"sim_server": None}, [("sim_server", "sim_server still running at the run's timeout: "
                                                                 + self.error_line("sim_server"))], now - self.start)
        return None

    def _done(self):
        try:
            os.remove(os.path.join(self.work_dir, PIDS_FILE))  # the worker goes on with other runs
        except OSError:
            pass

    def kill(self):
        """Ends the run by ending its worker (which then takes no more runs)."""
        self.worker.kill()
        self._done()
