#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""A soak: robots in several worlds run for a long time while processes are killed and started at
random, and at the end nothing may have leaked or been lost (docs/robustness.md).

    scripts/soak.py --seconds 300                  # 5 minutes
    scripts/soak.py --seconds 1800 --robots 20     # the long run
    LPZ_TEST_DOMAIN=77 scripts/soak.py --seconds 60 --keep   # the short version (ctest soak_short)

What runs: sim0 serving --worlds worlds of ShortCircuit robots (one TwoWheeled in each world too), sim1
serving one more world, one controller_agent per robot, and two loggers: log0 records everything and is
never touched; log1 is killed with SIGKILL and started again. Throughout, at random: an agent killed with
SIGKILL and started again, a hot swap (a spare agent takes a robot over), log1 killed and restarted, a
parameter changed with `lpz param set`; sim1 is stopped and started again halfway (at most after 2 minutes)
and every 2 minutes after that.

At the end, checked (any failure: exit 1):
  - memory (VmRSS) and file descriptors of each process that lived through the whole soak: flat after the
    warm-up (the first quarter, at least 30 s): growth from the end of the warm-up to the end within
    --rss-growth (a short run is too short to tell a slow leak from caches filling: give it a large bound);
  - every frame accounted for: log0's summary names no MISSING frame (frames that died with a killed
    agent are named as such, not missing);
  - no NaN ever sent to a robot: no NULL (NaN) in any motors table of log0's recording;
  - every recording of log0 and of log1 (killed and started again, so joining the running servers late)
    passes `lpz_log check`: complete, or the frames it lacks named with their cause (a server that gave the
    logger up after logger_timeout did not keep them for it).
Prints a table of the figures. Run it inside a network namespace of its own (its DDS stays on loopback)."""

import argparse
import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time

import yaml

SOURCE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class Proc:
    def __init__(self, name, argv, folder, generation):
        self.name = name
        self.log_path = os.path.join(folder, f"{name}.{generation}.log")
        self.log = open(self.log_path, "w")
        self.popen = subprocess.Popen(argv, stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True)
        self.started = time.monotonic()
        self.samples = []  # (t, rss_kb, fds)

    def alive(self):
        return self.popen.poll() is None

    def signal(self, sig):
        if self.alive():
            os.killpg(self.popen.pid, sig)

    def wait(self, timeout):
        try:
            return self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self.signal(signal.SIGKILL)
            return self.popen.wait(10)

    def sample(self, t):
        try:
            with open(f"/proc/{self.popen.pid}/status") as f:
                rss = next(int(l.split()[1]) for l in f if l.startswith("VmRSS:"))
            fds = len(os.listdir(f"/proc/{self.popen.pid}/fd"))
        except (OSError, StopIteration):
            return
        self.samples.append((t, rss, fds))

    def output(self):
        self.log.flush()
        with open(self.log_path) as f:
            return f.read()


def experiment(args, domain, folder):
    worlds = []
    robot_ids = []
    for w in range(args.worlds):
        robots = []
        for r in range(args.robots // (args.worlds + 1)):
            rid = f"w{w}r{r}"
            robots.append({"id": rid, "kind": "ShortCircuit", "channels": 2})
            robot_ids.append(("sim0", rid))
        rid = f"w{w}nimm"
        robots.append({"id": rid, "kind": "TwoWheeled", "position": [0, 0]})
        robot_ids.append(("sim0", rid))
        worlds.append({"name": f"w{w}", "arena": {"shape": "rectangle", "size": [6, 6], "wall_height": 0.3},
                       "robots": robots})
    sim = {"id": "sim0", "mode": "lockstep", "step_size": 0.01, "control_interval": 1,
           "realtime_factor": args.realtime, "motor_timeout": 1.0, "start_timeout": 60, "logger_timeout": 1,
           "pose_interval": 10, "worlds": worlds}
    agents = []
    for n, (_, rid) in enumerate(robot_ids + [("sim1", "s1r0"), ("sim1", "s1r1")]):
        agents.append({"id": f"a{n}", "robot": rid, "controller": {"kind": "sox", "params": {"epsC": 0.1}},
                       "wiring": {"kind": "one_to_one", "noise": "colored", "strength": 0.05, "tau": 0.1}})
    cfg = {"experiment": {"name": "soak", "seed": args.seed, "steps": 0, "domain": domain},
           "sim": sim, "agents": agents, "logger": {"id": "log0", "database": os.path.join(folder, "soak.sqlite")}}
    path = os.path.join(folder, "soak.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(cfg, f, sort_keys=False)
    # sim1: the same experiment, one world of two robots, restarted during the soak.
    cfg1 = dict(cfg, sim=dict(sim, id="sim1", worlds=[{"name": "s1", "robots": [
        {"id": "s1r0", "kind": "ShortCircuit", "channels": 2}, {"id": "s1r1", "kind": "ShortCircuit", "channels": 3}]}]))
    path1 = os.path.join(folder, "soak_sim1.yaml")
    with open(path1, "w") as f:
        yaml.safe_dump(cfg1, f, sort_keys=False)
    return path, path1, [a["id"] for a in agents]


class Soak:
    def __init__(self, args):
        self.args = args
        self.rng = random.Random(args.seed)
        self.build = args.build
        self.folder = args.out or tempfile.mkdtemp(prefix="lpz_soak_")
        os.makedirs(self.folder, exist_ok=True)
        self.domain = int(os.environ.get("LPZ_TEST_DOMAIN", "99"))
        self.config, self.config1, self.agent_ids = experiment(args, self.domain, self.folder)
        self.procs = {}      # name -> current Proc
        self.retired = []    # every Proc that ended before the end
        self.generation = {}
        self.events = {"agent_killed": 0, "hot_swap": 0, "logger_killed": 0, "param_set": 0, "param_refused": 0,
                       "sim_restarted": 0}
        self.swapped = {}    # robot agent id -> the spare agent id that took over
        self.not_held = 0    # recordings with frames a server did not keep for their logger (named)

    def exe(self, *parts):
        return os.path.join(self.build, *parts)

    def start(self, name, argv):
        gen = self.generation.get(name, 0) + 1
        self.generation[name] = gen
        self.procs[name] = Proc(name, argv, self.folder, gen)
        return self.procs[name]

    def retire(self, name):
        p = self.procs.pop(name, None)
        if p:
            self.retired.append(p)
        return p

    def start_agent(self, agent_id, extra=()):
        self.start(agent_id, [self.exe("controller_agent", "controller_agent"), "--config", self.config,
                              "--agent", agent_id, "--dds", self.args.dds] + list(extra))

    def start_logger(self, logger_id):
        db = os.path.join(self.folder, f"{logger_id}.sqlite" if logger_id != "log0" else "soak.sqlite")
        self.start(logger_id, [self.exe("logger_service", "logger_service"), "--config", self.config, "--id",
                               logger_id, "--db", db, "--follow", "--dds", self.args.dds])

    def start_sim(self, sim_id):
        self.start(sim_id, [self.exe("sim_server", "sim_server"), "--config",
                            self.config if sim_id == "sim0" else self.config1, "--dds", self.args.dds])

    # --- the faults -----------------------------------------------------------------------------------
    def kill_agent(self):
        candidates = [a for a in self.agent_ids if a in self.procs and a not in self.stable]
        if not candidates:
            return
        victim = self.rng.choice(candidates)
        self.procs[victim].signal(signal.SIGKILL)
        self.retire(victim)
        time.sleep(self.rng.uniform(0.5, 2.0))
        self.start_agent(victim)
        self.events["agent_killed"] += 1

    def hot_swap(self):
        """A spare agent (same entry, another id) takes the robot over; the first one stops. Or back."""
        candidates = [a for a in self.agent_ids if a not in self.stable]
        agent_id = self.rng.choice(candidates)
        entry_index = self.agent_ids.index(agent_id)
        spare = self.swapped.get(agent_id)
        if spare:  # swap back: the original takes the robot over again
            self.retire(agent_id)
            self.start_agent(agent_id, ["--take-over"])
            self.procs[spare].wait(10)
            self.retire(spare)
            del self.swapped[agent_id]
        else:
            spare = f"x{entry_index}"
            self.start(spare, [self.exe("controller_agent", "controller_agent"), "--config", self.config, "--agent",
                               agent_id, "--id", spare, "--take-over", "--dds", self.args.dds])
            self.swapped[agent_id] = spare
        self.events["hot_swap"] += 1

    def kill_logger(self):
        self.procs["log1"].signal(signal.SIGKILL)
        self.retire("log1")
        time.sleep(self.rng.uniform(0.2, 1.0))
        self.start_logger("log1")
        self.events["logger_killed"] += 1

    def set_param(self):
        agent = self.rng.choice(self.agent_ids)
        value = round(self.rng.uniform(0.01, 0.3), 3)
        r = subprocess.run([self.exe("common", "lpz"), "--config", self.config, "--dds", self.args.dds, "param", "set",
                            self.swapped.get(agent, agent), "epsC", str(value)], capture_output=True, text=True,
                           timeout=30)
        self.events["param_set" if r.returncode == 0 else "param_refused"] += 1

    def restart_sim(self):
        self.procs["sim1"].signal(signal.SIGTERM)
        self.procs["sim1"].wait(30)
        self.retire("sim1")
        time.sleep(1)
        self.start_sim("sim1")
        self.events["sim_restarted"] += 1

    # --- the run --------------------------------------------------------------------------------------
    def run(self):
        a = self.args
        # Agents that are never killed or swapped: theirs are the memory figures of a long-lived agent.
        self.stable = set(self.agent_ids[:2])
        self.start_logger("log0")
        self.start_logger("log1")
        for agent_id in self.agent_ids:
            self.start_agent(agent_id)
        self.start_sim("sim0")
        self.start_sim("sim1")
        begin = time.monotonic()
        next_fault = begin + self.warmup() / 2
        next_sample = begin
        next_sim_restart = begin + min(a.seconds / 2, 120)
        faults = [(self.kill_agent, 4), (self.hot_swap, 2), (self.kill_logger, 1), (self.set_param, 4)]
        while time.monotonic() - begin < a.seconds:
            now = time.monotonic()
            if now >= next_sim_restart:
                self.restart_sim()
                next_sim_restart = time.monotonic() + 120
            if now >= next_sample:
                for p in self.procs.values():
                    p.sample(now - begin)
                next_sample = now + 2
            if now >= next_fault:
                fault = self.rng.choices([f for f, _ in faults], weights=[w for _, w in faults])[0]
                fault()
                next_fault = time.monotonic() + self.rng.uniform(0.5, 2) * a.fault_interval
            for name in ("sim0", "log0"):
                if not self.procs[name].alive():
                    raise SystemExit(f"soak: {name} ended by itself:\n{self.procs[name].output()[-3000:]}")
            time.sleep(0.2)
        return self.finish(begin)

    def finish(self, begin):
        for name, p in self.procs.items():  # the agents first, then the sims, then the loggers drain
            if name.startswith(("a", "x")):
                p.signal(signal.SIGTERM)
        for name in ("sim0", "sim1"):
            self.procs[name].signal(signal.SIGTERM)
        for name, p in self.procs.items():
            if not name.startswith("log"):
                p.wait(30)
        time.sleep(2)
        codes = {}
        for name in ("log0", "log1"):
            self.procs[name].signal(signal.SIGTERM)
            codes[name] = self.procs[name].wait(60)
        return self.report(time.monotonic() - begin, codes)

    # --- the checks -----------------------------------------------------------------------------------
    def warmup(self):
        """Seconds before memory counts: the frame histories and SQLite's page cache fill first."""
        return max(self.args.seconds / 4, min(30, self.args.seconds / 2))

    def growth(self, p):
        """(rss at the end of the warm-up, rss at the end, fds then, fds at the end) from the samples."""
        warm = [s for s in p.samples if s[0] >= self.warmup()]
        if len(warm) < 4:
            return None
        head, tail = warm[: max(1, len(warm) // 4)], warm[-max(1, len(warm) // 4):]
        return (max(s[1] for s in head), max(s[1] for s in tail), max(s[2] for s in head), max(s[2] for s in tail))

    def report(self, elapsed, codes):
        failures = []
        with open(os.path.join(self.folder, "samples.json"), "w") as f:  # (seconds, VmRSS kB, fds) per process
            json.dump({name: p.samples for name, p in self.procs.items()}, f)
        print(f"soak: {elapsed:.0f} s in {self.folder}, faults: {json.dumps(self.events)}")
        print(f"{'process':10} {'RSS after warm-up':>18} {'RSS at end':>11} {'growth':>7} {'fds':>9}")
        for name in sorted(n for n in self.procs if n in ("sim0", "log0") or n in self.stable):
            g = self.growth(self.procs[name])
            if not g:
                continue
            rss0, rss1, fd0, fd1 = g
            pct = 100.0 * (rss1 - rss0) / rss0
            print(f"{name:10} {rss0 / 1024:15.1f} MB {rss1 / 1024:8.1f} MB {pct:6.1f}% {fd0:4d}->{fd1:<4d}")
            if pct > self.args.rss_growth:
                failures.append(f"{name}: memory grew {pct:.1f} % after the warm-up")
            if fd1 > fd0 + 2:
                failures.append(f"{name}: file descriptors {fd0} -> {fd1}")
        log0 = self.procs["log0"].output()
        missing = [l for l in log0.splitlines() if "MISSING" in l]
        accounted = [l for l in log0.splitlines() if " frames" in l and " of " in l and ":" in l]
        print(f"log0 (exit {codes['log0']}): {len(accounted)} streams summarized, {len(missing)} with MISSING frames")
        for line in missing:
            print("  " + line)
        if missing or codes["log0"] not in (0,):
            failures.append(f"log0 exit {codes['log0']}: frames missing (see above)")
        db = os.path.join(self.folder, "soak.sqlite")
        nan_rows, motor_rows = self.nan_motors(db)
        print(f"motors recorded by log0: {motor_rows} frames, {nan_rows} with a NaN")
        if nan_rows:
            failures.append(f"{nan_rows} motor frames held NaN")
        for path in (db, os.path.join(self.folder, "log1.sqlite")):
            for run in self.runs(path):
                r = subprocess.run([self.exe("logger_service", "lpz_log"), "check", "--db", path, "--run", str(run)],
                                   capture_output=True, text=True)
                verdict = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else r.stderr.strip()
                # log1 too (killed with -9 and started again, so joining the running servers late): each run
                # complete, or what it lacks named with its cause (a server that gave it up after
                # logger_timeout: "not kept for this logger"), none plainly missing.
                named = [f"{line.split()[1]} {line.split('not kept for this logger by its server ')[1].split(',')[0]}"
                         for line in r.stdout.splitlines() if "not kept for this logger by its server " in line]
                if named:
                    verdict += " (not kept for this logger by its server: " + ", ".join(named) + ")"
                    self.not_held += 1
                if r.returncode != 0:
                    failures.append(f"lpz_log check {path} --run {run}: exit {r.returncode}\n{r.stdout}")
                print(f"lpz_log check {os.path.basename(path)} run {run}: {verdict}")
        print(f"recordings lacking frames a server did not keep for their logger (named, not failed): {self.not_held}")
        for f in failures:
            print("FAILED: " + f)
        if not failures:
            print("soak passed")
        return 1 if failures else 0

    @staticmethod
    def runs(path):
        con = sqlite3.connect(path)
        try:
            return [r[0] for r in con.execute("select id from runs order by id")]
        finally:
            con.close()

    @staticmethod
    def nan_motors(path):
        con = sqlite3.connect(path)
        try:
            nan = total = 0
            for (table,) in con.execute("select table_name from sources where kind = 'motors'").fetchall():
                cols = [r[1] for r in con.execute(f'pragma table_info("{table}")') if r[1] not in ("step", "sim_time")]
                total += con.execute(f'select count(*) from "{table}"').fetchone()[0]
                if cols:
                    where = " or ".join(f'"{c}" is null' for c in cols)
                    nan += con.execute(f'select count(*) from "{table}" where {where}').fetchone()[0]
            return nan, total
        finally:
            con.close()

    def cleanup(self):
        for p in list(self.procs.values()) + self.retired:
            p.signal(signal.SIGKILL)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=300)
    p.add_argument("--robots", type=int, default=8, help="robots of sim0 (ShortCircuits and one TwoWheeled a world)")
    p.add_argument("--worlds", type=int, default=3)
    p.add_argument("--fault-interval", type=float, default=3, help="mean seconds between two faults")
    p.add_argument("--realtime", type=float, default=1, help="sim realtime factor (1: 100 steps/s)")
    p.add_argument("--rss-growth", type=float, default=10, help="percent allowed after the warm-up")
    p.add_argument("--dds", default="cyclone")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--build", default=os.environ.get("LPZ_BUILD_DIR", os.path.join(SOURCE, "build")))
    p.add_argument("--out", help="folder for the recordings and logs (default: a new temporary one)")
    args = p.parse_args()
    soak = Soak(args)
    try:
        return soak.run()
    finally:
        soak.cleanup()


if __name__ == "__main__":
    sys.exit(main())
