# SPDX-License-Identifier: MIT
"""The viewer process (docs/viewer.md) against real recordings and real runs:
sim_server, controller_agent, logger_service over loopback DDS, the viewer as
a process of its own, and plain WebSocket clients (python3-websocket) in the
page's place."""

import array
import json
import os
import re
import socket
import sqlite3
import struct
import subprocess
import sys
import time
import unittest

import yaml

from lpztest import (AGENT, BUILD_DIR, DOMAIN, LOGGER, LPZ_LOG, SIM, SOURCE_DIR, ProcessTest, class_folder, float32,
                     frames)

try:
    import websocket  # python3-websocket (Debian); tests run with /usr/bin/python3
except ImportError:  # pragma: no cover
    websocket = None

VIEWER = os.path.join(BUILD_DIR, "viewer", "viewer")


def twowheeled_config(tmp, steps, domain=DOMAIN, realtime_factor=0):
    """TwoWheeled nimm2 with two IR sensors in a walled arena with obstacles (one movable), Sox from rest."""
    with open(os.path.join(SOURCE_DIR, "configs", "twowheeled_arena_sox.yaml")) as f:
        cfg = yaml.safe_load(f)
    cfg["experiment"]["steps"] = steps
    cfg["experiment"]["domain"] = domain
    cfg["sim"]["realtime_factor"] = realtime_factor
    cfg["logger"]["database"] = os.path.join(tmp, "run.sqlite")
    return cfg


def thread_nice_values(pid):
    """The nice value of every thread of a process (field 19 of /proc/PID/task/TID/stat)."""
    values = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{tid}/stat") as f:
            values.append(int(f.read().rsplit(")", 1)[1].split()[16]))
    return values


def at_or_before(steps, rows, k):
    """The recorded row of the newest step <= k (poses come every pose_interval steps)."""
    return rows[max(i for i, s in enumerate(steps) if s <= k)]


FRAME_HEADER = struct.Struct("<4sIQdI")  # "LPZF", owners in the table, step, sim_time, entries (docs/viewer.md)
FRAME_ENTRY = struct.Struct("<III")  # owner index, pose values, sensor values; then that many float32s


def decode_frame(data, owners):
    """A binary frame message as a dict of the page's shape: {"type": "frame", "step", "sim_time",
    "bodies": {owner: [7 per body]}, "sensors": {robot: [...]}}; `owners` is the newest "owners" table."""
    magic, owner_count, step, sim_time, entries = FRAME_HEADER.unpack_from(data, 0)
    if magic != b"LPZF":
        raise AssertionError(f"a binary message that is not a frame: {bytes(data[:16])!r}")
    if owner_count > len(owners):
        raise AssertionError(f"a frame of an owner table of {owner_count} before the table (have {len(owners)})")
    bodies, sensors = {}, {}
    at = FRAME_HEADER.size
    for _ in range(entries):
        owner, n_poses, n_sensors = FRAME_ENTRY.unpack_from(data, at)
        at += FRAME_ENTRY.size
        values = array.array("f")
        values.frombytes(data[at:at + 4 * (n_poses + n_sensors)])
        if sys.byteorder == "big":
            values.byteswap()
        at += 4 * (n_poses + n_sensors)
        if n_poses:
            bodies[owners[owner]] = values[:n_poses].tolist()
        if n_sensors:
            sensors[owners[owner]] = values[n_poses:].tolist()
    if at != len(data):
        raise AssertionError(f"a frame of {len(data)} bytes whose entries end at {at}")
    return {"type": "frame", "step": step, "sim_time": sim_time, "bodies": bodies, "sensors": sensors}


class Client:
    """A page's place: a WebSocket to the viewer, JSON messages in and out; binary frames
    decoded as the page decodes them."""

    def __init__(self, port, timeout=10):
        self.ws = websocket.create_connection(f"ws://127.0.0.1:{port}/ws", timeout=timeout)
        self.seen = []
        self.owners = []  # the frames' owner table (the newest "owners" message)
        self.kinds = set()  # "frame:binary", "frame:text": how frames came

    def send(self, **message):
        self.ws.send(json.dumps(message))

    def recv(self):
        data = self.ws.recv()
        if isinstance(data, bytes):
            message = decode_frame(data, self.owners)
            self.kinds.add("frame:binary")
        else:
            message = json.loads(data)
            if message["type"] == "owners":
                self.owners = message["owners"]
            if message["type"] == "frame":
                self.kinds.add("frame:text")
        self.seen.append(message)
        return message

    def wait_for(self, predicate, timeout=15, what="a message"):
        """The first message (already seen or new) for which predicate holds."""
        for m in self.seen:
            if predicate(m):
                self.seen.remove(m)
                return m
        deadline = time.time() + timeout
        while time.time() < deadline:
            self.ws.settimeout(max(0.1, deadline - time.time()))
            try:
                m = self.recv()
            except websocket.WebSocketTimeoutException:
                break
            if predicate(m):
                self.seen.remove(m)
                return m
        raise AssertionError(f"no {what} within {timeout} s; got types "
                             f"{sorted(set(m['type'] for m in self.seen))}, last: {self.seen[-3:]}")

    def reply(self, seq, timeout=15):
        return self.wait_for(lambda m: m["type"] == "reply" and m.get("seq") == seq, timeout, f"reply {seq}")

    def close(self):
        self.ws.close()


class ViewerTest(ProcessTest):
    def setUp(self):
        super().setUp()
        if websocket is None:
            self.skipTest("python3-websocket is not installed (apt install python3-websocket)")
        self.clients = []

    def tearDown(self):
        for c in self.clients:
            try:
                c.close()
            except Exception:
                pass
        super().tearDown()

    def start_viewer(self, *args, name="viewer"):
        """Starts a viewer on a free port; returns (process, port)."""
        p = self.start(name, [VIEWER, "--port", "0"] + list(args))
        deadline = time.time() + 30
        while time.time() < deadline:
            found = re.search(r"serving http://127\.0\.0\.1:(\d+)/", p.output())
            if found:
                return p, int(found.group(1))
            if p.proc.poll() is not None:
                raise AssertionError(f"viewer exited with {p.proc.returncode}:\n{p.output()}")
            time.sleep(0.05)
        raise AssertionError(f"viewer did not start:\n{p.output()}")

    def connect(self, port):
        c = Client(port)
        self.clients.append(c)
        return c


class Replay(ViewerTest):
    """A real TwoWheeled run, recorded once, replayed."""

    @classmethod
    def setUpClass(cls):
        cls.folder = class_folder(cls, "lpz_viewer_replay_")
        cfg = twowheeled_config(cls.folder, steps=300)
        path = os.path.join(cls.folder, "exp.yaml")
        with open(path, "w") as f:
            yaml.safe_dump(cfg, f, sort_keys=False)
        logs = {n: open(os.path.join(cls.folder, n + ".log"), "w") for n in ("logger", "agent", "sim")}
        procs = [subprocess.Popen([LOGGER, "--config", path], stdout=logs["logger"], stderr=subprocess.STDOUT),
                 subprocess.Popen([AGENT, "--config", path, "--agent", "sox0"], stdout=logs["agent"],
                                  stderr=subprocess.STDOUT),
                 subprocess.Popen([SIM, "--config", path], stdout=logs["sim"], stderr=subprocess.STDOUT)]
        for p in reversed(procs):
            assert p.wait(timeout=120) == 0, f"the recording run failed; see {cls.folder}"
        for f in logs.values():
            f.close()
        cls.db = cfg["logger"]["database"]
        cls.steps, cls.times, cls.poses = frames(cls.db, "pose", "nimm2")
        cls.body_steps, _, cls.bodies = frames(cls.db, "bodies", "nimm2")
        con = sqlite3.connect(cls.db)
        try:
            scene = {kind: json.loads(text) for kind, text in
                     con.execute("select kind, json from scene").fetchall()}
        finally:
            con.close()
        cls.robot_geometry, cls.world_geometry = scene.get("robot"), scene.get("world")

    def test_hello_describes_the_recording(self):
        _, port = self.start_viewer("--replay", self.db)
        c = self.connect(port)
        hello = c.wait_for(lambda m: m["type"] == "hello")
        self.assertEqual(hello["mode"], "replay")
        self.assertFalse(hello["control"])
        self.assertEqual(hello["experiment"], "twowheeled_arena_sox")
        self.assertEqual(hello["replay"]["last_step"], frames(self.db, "sensors", "nimm2")[0][-1])
        self.assertAlmostEqual(hello["replay"]["step_size"], 0.01)
        self.assertEqual(hello["warnings"], [])
        robot = c.wait_for(lambda m: m["type"] == "robot" and m["geometry"], what="the robot with its geometry")
        self.assertEqual(robot["description"]["robot_id"], "nimm2")
        self.assertEqual(robot["description"]["kind"], "TwoWheeled")
        self.assertEqual(robot["description"]["world"], "arena")
        self.assertEqual(robot["geometry"], self.robot_geometry, "the geometry as recorded")
        self.assertEqual(len(robot["geometry"]["rays"]), 2, "ir_front: two IR rays")
        world = c.wait_for(lambda m: m["type"] == "world")
        self.assertEqual(world["geometry"], self.world_geometry)
        sources = set()
        while not {"sensors:nimm2", "motors:nimm2", "pose:nimm2", "bodies:nimm2", "internals:sox0"} <= sources:
            sources.add(c.wait_for(lambda m: m["type"] == "source", what="every source")["source"])
        c.wait_for(lambda m: m["type"] == "params" and m["owner"] == "sox0")

    def test_seek_sends_that_steps_pose_and_values(self):
        viewer, port = self.start_viewer("--replay", self.db)
        c = self.connect(port)
        c.wait_for(lambda m: m["type"] == "frame")
        self.assertEqual(c.kinds, {"frame:binary"}, "frames come as binary messages only")
        self.assertEqual(set(thread_nice_values(viewer.proc.pid)), {os.nice(0)}, "a replay keeps its nice value")
        self.assertEqual(sorted(c.owners), ["arena", "nimm2"], "the owner table: the robot, the world's movable obstacle")
        c.send(type="subscribe", id="m", source="motors:nimm2", pattern="*", seq=1)
        self.assertTrue(c.reply(1)["ok"])
        motor_steps, _, motors = frames(self.db, "motors", "nimm2")
        for k in (250, 17, 123):
            c.send(type="seek", step=k, seq=10 + k)
            frame = c.wait_for(lambda m: m["type"] == "frame" and m["step"] == k, what=f"frame of step {k}")
            self.assertEqual(frame["bodies"]["nimm2"], float32(at_or_before(self.body_steps, self.bodies, k)),
                             f"bodies of step {k}")
            self.assertEqual(len(frame["bodies"]["nimm2"]), 7 * self.robot_geometry["body_count"])
            self.assertIn("arena", frame["bodies"], "the world's movable obstacle")
            self.assertEqual(len(frame["sensors"]["nimm2"]), 2 + 2)
            values = c.wait_for(lambda m: m["type"] == "values" and m["step"] == k, what=f"values of step {k}")
            self.assertEqual(values["values"], motors[motor_steps.index(k)])
            self.assertTrue(c.reply(10 + k)["ok"])
        # The robot moved in this run: two steps far apart show different positions.
        self.assertNotEqual(at_or_before(self.steps, self.poses, 17)[:2], at_or_before(self.steps, self.poses, 250)[:2])

    def test_play_moves_on_at_the_asked_speed(self):
        _, port = self.start_viewer("--replay", self.db)
        c = self.connect(port)
        c.wait_for(lambda m: m["type"] == "frame")
        c.send(type="speed", value=0.5, seq=1)
        self.assertTrue(c.reply(1)["ok"])
        c.send(type="play", seq=2)
        self.assertTrue(c.reply(2)["ok"])
        t0 = time.time()
        c.wait_for(lambda m: m["type"] == "frame" and m["step"] >= 50, timeout=30, what="step 50")
        elapsed = time.time() - t0
        # 50 steps of 0.01 s at half speed: 1 s of wall time.
        self.assertGreater(elapsed, 0.7)
        self.assertLess(elapsed, 3.0)
        status = c.wait_for(lambda m: m["type"] == "status" and m.get("replay", {}).get("playing"), what="playing")
        self.assertAlmostEqual(status["replay"]["speed"], 0.5)
        c.send(type="speed", value=-1, seq=3)
        self.assertIn("speed must be > 0", c.reply(3)["message"])

    def test_frames_are_sent_at_most_25_per_second(self):
        _, port = self.start_viewer("--replay", self.db)
        c = self.connect(port)
        c.wait_for(lambda m: m["type"] == "frame")
        c.send(type="speed", value=1000)
        c.send(type="play")
        c.send(type="seek", step=0)
        t0 = time.time()
        count = 0
        while time.time() - t0 < 1.0:
            try:
                if c.recv()["type"] == "frame":
                    count += 1
            except websocket.WebSocketTimeoutException:
                break
        self.assertLessEqual(count, 28)

    def test_ten_clients_at_once_and_one_that_disconnects_mid_stream(self):
        viewer, port = self.start_viewer("--replay", self.db)
        clients = [self.connect(port) for _ in range(10)]
        for c in clients:
            c.wait_for(lambda m: m["type"] == "robot")
            c.wait_for(lambda m: m["type"] == "frame")
        clients[0].send(type="speed", value=2)
        clients[0].send(type="play")
        clients[0].wait_for(lambda m: m["type"] == "frame" and m["step"] > 20)
        # One goes away without a close handshake, another closes properly, mid-stream.
        clients[1].ws.sock.shutdown(socket.SHUT_RDWR)
        clients[1].ws.sock.close()
        clients[2].close()
        for c in clients[3:]:
            c.wait_for(lambda m: m["type"] == "frame" and m["step"] > 40, what="frames after the disconnects")
        self.assertIsNone(viewer.proc.poll(), viewer.output())
        late = self.connect(port)
        late.wait_for(lambda m: m["type"] == "frame")

    def test_a_client_that_does_not_read_does_not_hold_up_the_others(self):
        viewer, port = self.start_viewer("--replay", self.db)
        lazy = self.connect(port)  # never reads again
        lazy.send(type="speed", value=0.2)
        lazy.send(type="play")
        c = self.connect(port)
        c.wait_for(lambda m: m["type"] == "frame")
        t0, count = time.time(), 0
        while time.time() - t0 < 2.0:
            if c.recv()["type"] == "frame":
                count += 1
        self.assertGreaterEqual(count, 30, "the reading client gets its frames (25/s)")
        self.assertIsNone(viewer.proc.poll())

    def render(self, *args):
        return subprocess.run([LPZ_LOG, "render", self.db] + list(args), capture_output=True, text=True, timeout=240)

    def test_render_a_short_video(self):
        out = os.path.join(self.tmp, "short.mp4")
        r = self.render("--out", out, "--size", "160x120", "--fps", "5", "--from", "1", "--to", "2.6")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertRegex(r.stdout, r"8 frames .* frames/s")
        probe = json.loads(subprocess.check_output(
            ["ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries",
             "stream=width,height,r_frame_rate,nb_frames:format=duration", "-of", "json", out]))
        self.assertEqual((probe["streams"][0]["width"], probe["streams"][0]["height"]), (160, 120))
        self.assertEqual(probe["streams"][0]["r_frame_rate"], "5/1")
        self.assertAlmostEqual(float(probe["format"]["duration"]), 1.6, delta=0.05)

    def test_render_bad_input_is_named(self):
        out = os.path.join(self.tmp, "bad.mp4")
        for args, expected in ((["--robot", "ghost"], "--robot ghost: no such robot in the recording (robots: nimm2)"),
                               (["--size", "321x240"], "must be even"),
                               (["--size", "big"], "expected WIDTHxHEIGHT"),
                               (["--from", "2", "--to", "1"], "from must be before to"),
                               (["--to", "999"], "the recording spans 0 .. 2.99 s")):
            r = self.render("--out", out, *args)
            self.assertEqual(r.returncode, 2, f"{args}: {r.stderr}")
            self.assertIn(expected, r.stderr, args)
        self.assertFalse(os.path.exists(out))
        r = self.render("--out", out, "--chromium", "/nonexistent/chromium")
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("/nonexistent/chromium: not found", r.stderr)

    def test_render_a_recording_without_poses_says_so(self):
        db = os.path.join(self.tmp, "demo.sqlite")
        subprocess.run([LPZ_LOG, "demo", "--db", db, "--steps", "100"], check=True, capture_output=True)
        r = subprocess.run([LPZ_LOG, "render", db, "--out", os.path.join(self.tmp, "x.mp4")], capture_output=True,
                           text=True, timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("holds no poses", r.stderr)


class BadInput(ViewerTest):
    def test_a_recording_without_poses_says_so_and_still_replays(self):
        db = os.path.join(self.tmp, "demo.sqlite")
        subprocess.run([LPZ_LOG, "demo", "--db", db, "--steps", "100"], check=True, capture_output=True)
        viewer, port = self.start_viewer("--replay", db)
        self.assertIn("no poses", viewer.output())
        c = self.connect(port)
        hello = c.wait_for(lambda m: m["type"] == "hello")
        self.assertEqual(len(hello["warnings"]), 1)
        self.assertIn("holds no poses", hello["warnings"][0])
        c.send(type="subscribe", id="p", source="sensors:sc0", pattern="x[0..1]", seq=1)
        self.assertTrue(c.reply(1)["ok"])
        c.send(type="seek", step=42, seq=2)
        values = c.wait_for(lambda m: m["type"] == "values" and m["step"] == 42)
        self.assertEqual(len(values["values"]), 2)

    def test_not_a_database_and_a_missing_file(self):
        bad = os.path.join(self.tmp, "bad.sqlite")
        with open(bad, "w") as f:
            f.write("not a database")
        r = subprocess.run([VIEWER, "--replay", bad, "--port", "0"], capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn(bad, r.stderr)
        r = subprocess.run([VIEWER, "--replay", bad + ".missing", "--port", "0"], capture_output=True, text=True,
                           timeout=30)
        self.assertEqual(r.returncode, 2)
        self.assertIn("missing", r.stderr)

    def test_a_port_in_use_is_named(self):
        db = os.path.join(self.tmp, "demo.sqlite")
        subprocess.run([LPZ_LOG, "demo", "--db", db, "--steps", "10"], check=True, capture_output=True)
        _, port = self.start_viewer("--replay", db)
        r = subprocess.run([VIEWER, "--replay", db, "--port", str(port)], capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn(f"127.0.0.1:{port}", r.stderr)
        self.assertIn("in use", r.stderr)
        r = subprocess.run([VIEWER, "--replay", db, "--listen", "not-an-address"], capture_output=True, text=True,
                           timeout=30)
        self.assertEqual(r.returncode, 2)
        self.assertIn("not-an-address", r.stderr)

    def test_unknown_sources_patterns_and_messages_are_answered_and_the_stream_goes_on(self):
        db = os.path.join(self.tmp, "demo.sqlite")
        subprocess.run([LPZ_LOG, "demo", "--db", db, "--steps", "100"], check=True, capture_output=True)
        _, port = self.start_viewer("--replay", db)
        c = self.connect(port)
        c.wait_for(lambda m: m["type"] == "frame")
        c.send(type="subscribe", id="p", source="sensors:nosuchrobot", pattern="*", seq=1)
        r = c.reply(1)
        self.assertFalse(r["ok"])
        self.assertIn("unknown source 'sensors:nosuchrobot'", r["message"])
        self.assertIn("sensors:sc0", r["message"])
        c.send(type="subscribe", id="p", source="internals:ag0", pattern="Q[*]", seq=2)
        r = c.reply(2)
        self.assertFalse(r["ok"])
        self.assertIn("C[0,0]", r["message"])
        c.send(type="subscribe", id="p", source="internals:ag0", pattern="C[0", seq=3)
        self.assertFalse(c.reply(3)["ok"])
        c.ws.send("this is not json")
        self.assertIn("bad message", c.wait_for(lambda m: m["type"] == "error")["message"])
        c.send(type="teleport", seq=4)
        self.assertIn("unknown message type 'teleport'", c.reply(4)["message"])
        c.send(type="seek", step=100000, seq=5)
        self.assertIn("outside the recording", c.reply(5)["message"])
        c.send(type="set_param", owner="ag0", name="epsC", value=0.5, seq=6)
        self.assertIn("read-only viewer", c.reply(6)["message"])
        c.send(type="seek", step=7, seq=7)
        self.assertEqual(c.wait_for(lambda m: m["type"] == "frame" and m["step"] == 7)["step"], 7)

    def test_http_serves_the_page_and_three_and_nothing_else(self):
        import urllib.error
        import urllib.request
        db = os.path.join(self.tmp, "demo.sqlite")
        subprocess.run([LPZ_LOG, "demo", "--db", db, "--steps", "10"], check=True, capture_output=True)
        web = os.path.join(self.tmp, "web")
        os.makedirs(web)
        with open(os.path.join(web, "index.html"), "w") as f:
            f.write("<html>test page</html>")
        _, port = self.start_viewer("--replay", db, "--web", web)
        base = f"http://127.0.0.1:{port}"
        with urllib.request.urlopen(base + "/") as r:
            self.assertEqual(r.read(), b"<html>test page</html>")
            self.assertIn("text/html", r.headers["Content-Type"])
        with urllib.request.urlopen(base + "/three/build/three.min.js") as r:
            self.assertGreater(len(r.read()), 100000)
        for path in ("/static/missing.js", "/static/../index.html", "/etc/passwd"):
            with self.assertRaises(urllib.error.HTTPError, msg=path) as e:
                urllib.request.urlopen(base + path)
            self.assertEqual(e.exception.code, 404)


class Live(ViewerTest):
    """A running TwoWheeled experiment watched live."""

    def start_run(self, steps=0, realtime_factor=2):
        cfg = twowheeled_config(self.tmp, steps=steps, realtime_factor=realtime_factor)
        del cfg["logger"]
        self.path = self.write_config(cfg)
        self.agent = self.start("agent", [AGENT, "--config", self.path, "--agent", "sox0"])
        self.sim = self.start("sim", [SIM, "--config", self.path])

    def test_live_scene_status_values_and_parameters_with_control(self):
        self.start_run()
        _, port = self.start_viewer("--config", self.path, "--control")
        c = self.connect(port)
        hello = c.wait_for(lambda m: m["type"] == "hello")
        self.assertEqual(hello["mode"], "live")
        self.assertTrue(hello["control"])
        robot = c.wait_for(lambda m: m["type"] == "robot" and m["geometry"], timeout=30, what="robot geometry")
        self.assertEqual(robot["description"]["robot_id"], "nimm2")
        self.assertEqual(robot["geometry"]["body_count"], 3)
        self.assertEqual(len(robot["geometry"]["rays"]), 2)
        world = c.wait_for(lambda m: m["type"] == "world", timeout=30)
        self.assertEqual(world["geometry"]["world"], "arena")
        self.assertGreater(len(world["geometry"]["shapes"]), 4, "ground, walls, obstacles")
        status = c.wait_for(lambda m: m["type"] == "status" and any(
            d["robot"] == "nimm2" and d["state"] == "driven" for d in m["drive"]), timeout=30, what="driven")
        self.assertEqual([d["agent"] for d in status["drive"] if d["robot"] == "nimm2"], ["sox0"])
        first = c.wait_for(lambda m: m["type"] == "frame" and "nimm2" in m["bodies"], timeout=30)
        later = c.wait_for(lambda m: m["type"] == "frame" and m["step"] > first["step"] + 100, timeout=30)
        self.assertEqual(len(later["bodies"]["nimm2"]), 7 * 3, "every body of the robot")
        self.assertIn("arena", later["bodies"], "the world's movable obstacle")
        self.assertEqual(len(later["sensors"]["nimm2"]), 4, "sensors for the IR rays' colours")
        self.assertNotEqual(first["bodies"]["nimm2"][:2], later["bodies"]["nimm2"][:2], "the robot moves")

        c.send(type="subscribe", id="S", source="sensors:nimm2", pattern="*", seq=5)
        self.assertTrue(c.reply(5)["ok"])
        sensors = c.wait_for(lambda m: m["type"] == "values" and m["id"] == "S", timeout=30, what="sensor values")
        self.assertEqual(len(sensors["values"]), len(robot["description"]["sensor_names"]))
        # The main body's pose is read apart only for a plot of it (the frames have every body).
        c.send(type="subscribe", id="P", source="pose:nimm2", pattern="px,py", seq=6)
        self.assertTrue(c.reply(6)["ok"])
        pose = c.wait_for(lambda m: m["type"] == "values" and m["id"] == "P", timeout=30, what="pose values")
        self.assertEqual(len(pose["values"]), 2)

        c.wait_for(lambda m: m["type"] == "source" and m["source"] == "internals:sox0", timeout=30)
        c.send(type="subscribe", id="C", source="internals:sox0", pattern="C[*]", seq=1)
        self.assertTrue(c.reply(1)["ok"])
        values = c.wait_for(lambda m: m["type"] == "values" and m["source"] == "internals:sox0", timeout=30)
        self.assertGreater(len(values["values"]), 0)

        c.wait_for(lambda m: m["type"] == "params" and m["owner"] == "sox0", timeout=30)
        c.send(type="set_param", owner="sox0", name="epsC", value=0.25, seq=2)
        r = c.reply(2, timeout=20)
        self.assertTrue(r["ok"], r)
        params = c.wait_for(lambda m: m["type"] == "params" and m["owner"] == "sox0" and any(
            p["name"] == "epsC" and abs(p["value"] - 0.25) < 1e-12 for p in m["parameters"]), timeout=20,
            what="the agent's new epsC")
        self.assertTrue(params)
        c.send(type="set_param", owner="sox0", name="epsC", value=1e9, seq=3)
        r = c.reply(3, timeout=20)
        self.assertFalse(r["ok"])
        self.assertIn("epsC", r["message"])
        c.send(type="set_param", owner="nobody", name="epsC", value=0.1, seq=4)
        r = c.reply(4, timeout=20)
        self.assertFalse(r["ok"])
        self.assertIn("nobody", r["message"])

    def test_a_fast_dds_viewer_watches_a_cyclone_run(self):
        self.start_run()
        _, port = self.start_viewer("--config", self.path, "--dds", "fastdds")
        c = self.connect(port)
        robot = c.wait_for(lambda m: m["type"] == "robot" and m["geometry"], timeout=30, what="robot geometry")
        self.assertGreater(len(robot["geometry"]["shapes"]), 0)
        c.wait_for(lambda m: m["type"] == "world", timeout=30)
        frame = c.wait_for(lambda m: m["type"] == "frame" and len(m["bodies"].get("nimm2", [])) == 21, timeout=30,
                           what="a frame with nimm2's three bodies")
        self.assertGreater(frame["step"], 0)

    def test_read_only_without_control(self):
        self.start_run()
        _, port = self.start_viewer("--config", self.path)
        c = self.connect(port)
        self.assertFalse(c.wait_for(lambda m: m["type"] == "hello")["control"])
        c.wait_for(lambda m: m["type"] == "params" and m["owner"] == "sox0", timeout=30)
        c.send(type="set_param", owner="sox0", name="epsC", value=0.25, seq=1)
        r = c.reply(1)
        self.assertFalse(r["ok"])
        self.assertEqual(r["message"], "read-only viewer: start it with --control")

    def test_the_viewer_yields_the_cpu_to_the_experiment(self):
        self.start_run()
        own = os.nice(0)
        viewer, port = self.start_viewer("--config", self.path)
        c = self.connect(port)
        c.wait_for(lambda m: m["type"] == "frame" and "nimm2" in m["bodies"], timeout=30, what="a frame of nimm2")
        nice = thread_nice_values(viewer.proc.pid)
        self.assertGreater(len(nice), 3, "the middleware's threads too")
        self.assertEqual(set(nice), {max(own, 10)}, "every thread at nice 10 (the default)")
        as_started, _ = self.start_viewer("--config", self.path, "--nice", "0", name="viewer_nice0")
        self.assertEqual(set(thread_nice_values(as_started.proc.pid)), {own})

    def test_a_sim_that_restarts_is_followed(self):
        self.start_run()
        viewer, port = self.start_viewer("--config", self.path)
        c = self.connect(port)
        c.wait_for(lambda m: m["type"] == "frame" and m["step"] > 200, timeout=60, what="step 200")
        self.sim.kill()
        self.agent.kill()
        time.sleep(1)
        self.agent = self.start("agent2", [AGENT, "--config", self.path, "--agent", "sox0"])
        self.sim = self.start("sim2", [SIM, "--config", self.path])
        restarted = c.wait_for(lambda m: m["type"] == "frame" and m["step"] < 150 and "nimm2" in m["bodies"],
                               timeout=60, what="a frame of the restarted sim")
        c.wait_for(lambda m: m["type"] == "frame" and m["step"] > restarted["step"], timeout=30)
        self.assertIsNone(viewer.proc.poll(), viewer.output())


if __name__ == "__main__":
    unittest.main()
