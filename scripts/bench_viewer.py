#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""What watching costs: the lockstep loop of N TwoWheeled robots (one world, one
controller_agent process with Sox for each) with a viewer following every robot
and a page connected to it, against the same loop without a viewer, measured
alternately in the same run (medians of --repeat runs each).

The sim publishes each robot's pose every k-th step, k chosen from a first run
without a viewer so that poses arrive at about --pose-rate per second per robot;
both kinds of run use the same k, so the only difference is the viewer (and its
page: a WebSocket client that reads and decodes every frame, in this script's process).
With --viewer-before EXE a third kind of run uses another viewer executable (e.g. a build
of an earlier commit), so two versions are compared in the same conditions.

    scripts/bench_viewer.py [--robots 50] [--steps 3000] [--repeat 3] [--pose-rate 25] [--build build]
                            [--viewer-before EXE]
Loopback only; run it inside a network namespace of its own if other DDS runs share the host.
"""

import argparse
import atexit
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import yaml

try:
    import websocket  # python3-websocket
except ImportError:
    raise SystemExit("bench_viewer: needs python3-websocket (apt install python3-websocket); run with /usr/bin/python3")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))
from test_viewer import decode_frame  # noqa: E402 (the binary frames read as the tests' client reads them)

DT = 0.01


def experiment(tmp, robots, steps, domain, pose_interval):
    worlds = [{"name": "w0", "robots": [{"id": f"r{i}", "kind": "TwoWheeled",
                                         "position": [2.0 * (i % 10), 2.0 * (i // 10)]} for i in range(robots)]}]
    agents = [{"id": f"a{i}", "robot": f"r{i}", "controller": {"kind": "sox"},
               "wiring": {"kind": "one_to_one", "noise": "colored", "strength": 0.05, "tau": 0.1}}
              for i in range(robots)]
    cfg = {"experiment": {"name": "bench_viewer", "seed": 1, "steps": steps, "domain": domain},
           "dds": {"vendor": "cyclone", "network": "local"},
           "sim": {"id": "sim0", "mode": "lockstep", "step_size": DT, "control_interval": 1, "realtime_factor": 0,
                   "start_timeout": 120, "pose_interval": pose_interval, "worlds": worlds},
           "agents": agents}
    path = os.path.join(tmp, f"bench_{pose_interval}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(cfg, f)
    return path, [a["id"] for a in agents]


def cpu_seconds(pid):
    """User + system CPU time of a process so far."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Page:
    """A page's place: reads and decodes every message (binary frames into every body's pose), counts frames and
    the robots in them."""

    def __init__(self, port):
        self.ws = websocket.create_connection(f"ws://127.0.0.1:{port}/ws", timeout=5)
        self.frames = 0
        self.robots_seen = 0
        self.first = self.last = None
        self.owners = []
        self.stop = False
        self.thread = threading.Thread(target=self.read, daemon=True)
        self.thread.start()

    def read(self):
        while not self.stop:
            try:
                data = self.ws.recv()
            except websocket.WebSocketTimeoutException:
                continue
            except Exception:
                return
            if not data:  # closed
                return
            if isinstance(data, bytes):
                m = decode_frame(data, self.owners)
            else:
                m = json.loads(data)
                if m["type"] == "owners":
                    self.owners = m["owners"]
            if m["type"] == "frame" and m["bodies"]:
                now = time.time()
                self.first = self.first or now
                self.last = now
                self.frames += 1
                self.robots_seen = max(self.robots_seen, len(m["bodies"]))

    def close(self):
        self.stop = True
        self.ws.close()
        self.thread.join(timeout=5)

    def rate(self):
        return (self.frames - 1) / (self.last - self.first) if self.frames > 1 and self.last > self.first else 0


def loop(build, path, agent_ids, viewer_exe):
    """Real-time factor of one run; with a viewer (the executable viewer_exe) also its frames/s at the page and its
    CPU seconds."""
    viewer = page = None
    if viewer_exe:
        viewer = subprocess.Popen([viewer_exe, "--config", path, "--port", "0",
                                   "--log-level", "warn"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                  text=True)
        line = viewer.stdout.readline()
        m = re.search(r"127\.0\.0\.1:(\d+)/", line)
        if not m:
            raise SystemExit(f"bench_viewer: the viewer did not start: {line}")
        page = Page(int(m.group(1)))
    agent = subprocess.Popen([os.path.join(build, "controller_agent", "controller_agent"), "--config", path,
                              "--attach-timeout", "120"] + [x for a in agent_ids for x in ("--agent", a)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sim = subprocess.Popen([os.path.join(build, "sim_server", "sim_server"), "--config", path],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    # CPU seconds of sim, agent (and viewer, and this process: the page's client reads in a thread of it) while the
    # loop steps: from "running in lockstep" to "done".
    procs = [sim.pid, agent.pid] + ([viewer.pid, os.getpid()] if viewer else [])
    at_start = at_end = None
    output = []
    for line in sim.stdout:
        output.append(line)
        if "running in lockstep" in line:
            at_start = [cpu_seconds(p) for p in procs]
        elif "done:" in line:
            at_end = [cpu_seconds(p) for p in procs]
    sim.wait(timeout=60)
    agent.wait(timeout=60)
    m = re.search(r"done: (\d+) steps in ([\d.]+) s", "".join(output))
    if not m or not at_start or not at_end:
        raise SystemExit("bench_viewer: the loop failed:\n" + "".join(output)[-2000:])
    used = [b - a for a, b in zip(at_start, at_end)]
    rtf = int(m.group(1)) * DT / float(m.group(2))
    extra = None
    if viewer:
        page.close()
        viewer.terminate()
        viewer.wait(timeout=30)
        extra = (page.rate(), page.robots_seen, used[2], float(m.group(2)), used[0] + used[1], used[3])
    return rtf, extra, used[0] + used[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.environ.get("LPZ_BUILD_DIR", os.path.join(ROOT, "build")))
    ap.add_argument("--robots", type=int, default=50)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--pose-rate", type=float, default=25, help="pose updates per second per robot to aim at")
    ap.add_argument("--domain", type=int, default=79)
    ap.add_argument("--viewer-before", metavar="EXE",
                    help="also measure this viewer executable (e.g. a build of an earlier commit) in the same runs")
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="lpzbenchviewer_")
    atexit.register(shutil.rmtree, tmp, ignore_errors=True)

    # The loop's speed decides the pose interval that gives --pose-rate updates per second.
    path, ids = experiment(tmp, args.robots, max(300, args.steps // 5), args.domain, 1)
    steps_per_s = loop(args.build, path, ids, None)[0] / DT
    pose_interval = max(1, round(steps_per_s / args.pose_rate))
    path, ids = experiment(tmp, args.robots, args.steps, args.domain, pose_interval)

    kinds = [("without a viewer", None),
             ("with a viewer and a page following every robot", os.path.join(args.build, "viewer", "viewer"))]
    if args.viewer_before:
        kinds.append((f"with the viewer {args.viewer_before} and a page", os.path.abspath(args.viewer_before)))
    # A B B A A B ... (A B C C B A ...): the load of a shared host drifts; alternating the order cancels a steady drift.
    rtfs = {name: [] for name, _ in kinds}
    loop_cpu = {name: [] for name, _ in kinds}
    extras = {name: [] for name, _ in kinds}
    for i in range(args.repeat):
        for name, exe in (kinds if i % 2 == 0 else kinds[::-1]):
            rtf, extra, cpu = loop(args.build, path, ids, exe)
            rtfs[name].append(rtf)
            loop_cpu[name].append(cpu)
            if extra:
                extras[name].append(extra)
    medians = {name: statistics.median(rtfs[name]) for name, _ in kinds}
    floor = medians[kinds[0][0]]
    print(f"Lockstep loop, {args.robots} TwoWheeled robots in one world, one controller_agent (Sox), cyclone, "
          f"{args.steps} steps of {DT} s, pose every {pose_interval} steps (about {steps_per_s / pose_interval:.0f} "
          f"pose updates per second per robot); runs alternate (A B B A ...), medians of {args.repeat}\n")
    # The loop's own CPU (sim_server + controller_agent) grows with a viewer too: its writers send to one more reader.
    print("| run | real-time factor (runs) | median | slowdown against the loop without a viewer | "
          "sim + agent CPU s (median) |")
    print("|---|---:|---:|---:|---:|")
    for name, exe in kinds:
        slowdown = 100 * (floor - medians[name]) / floor
        print(f"| {name} | {' / '.join(f'{x:.2f}' for x in rtfs[name])} | {medians[name]:.2f} | "
              f"{'(the floor)' if exe is None else f'{slowdown:.1f} %'} | {statistics.median(loop_cpu[name]):.2f} |")
    slowdown = 100 * (floor - medians[kinds[1][0]]) / floor
    print(f"\nslowdown {slowdown:.1f} % (target: at most 5 %) -> {'ok' if slowdown <= 5 else 'NOT MET'}")
    print("\nWhat the viewer costs the host, run by run (load-independent: if the host is saturated, the loop loses "
          "about this share):\n")
    print("| viewer | frames/s at the page | robots per frame | viewer CPU s while stepping | sim + agent CPU s | "
          "viewer / loop CPU | page client CPU s (this script) | client / loop CPU |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, exe in kinds[1:]:
        for rate, robots, cpu, wall, loop_cpu, client_cpu in extras[name]:
            print(f"| {'this build' if exe == kinds[1][1] else args.viewer_before} | {rate:.1f} | {robots} | "
                  f"{cpu:.2f} | {loop_cpu:.1f} | {100 * cpu / loop_cpu:.1f} % | {client_cpu:.2f} | "
                  f"{100 * client_cpu / loop_cpu:.1f} % |")
    print(f"\nload average at the end: {os.getloadavg()[0]:.1f} ({os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
