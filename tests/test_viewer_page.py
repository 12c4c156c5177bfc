# SPDX-License-Identifier: MIT
"""The viewer's page in a real browser: Debian's headless Chromium (SwiftShader WebGL) driven
through the DevTools protocol (tests/cdp.py), against the real `viewer` serving a real
experiment (sim_server, controller_agent, logger_service over loopback DDS) or a recording.
What the page draws, plots and shows is compared with what the logger recorded."""

import copy
import json
import os
import re
import sqlite3
import subprocess
import time
import unittest

import yaml

import cdp
import lpztest
from lpztest import AGENT, BUILD_DIR, DOMAIN, LOGGER, LPZ_LOG, SIM, SOURCE_DIR, Proc

VIEWER = os.path.join(BUILD_DIR, "viewer", "viewer")
# Two ports per test, from its DDS domain (unique per test in the pool): the suite runs tests in parallel.
PORT = 18000 + 2 * DOMAIN


def twowheeled_config(folder, steps, realtime_factor):
    with open(os.path.join(SOURCE_DIR, "configs", "twowheeled_sox.yaml")) as f:
        cfg = yaml.safe_load(f)
    cfg["experiment"]["steps"] = steps
    cfg["experiment"]["domain"] = DOMAIN
    cfg["sim"]["realtime_factor"] = realtime_factor
    cfg["logger"]["database"] = os.path.join(folder, "run.sqlite")
    path = os.path.join(folder, "exp.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(cfg, f, sort_keys=False)
    return cfg, path


def recorded(db, kind, name, step, timeout=15):
    """The recorded values of one source at `step` (waits for the logger to write it)."""
    deadline = time.time() + timeout
    while True:
        try:
            steps, _, rows = lpztest.frames(db, kind, name)
            if step in steps:
                return rows[steps.index(step)]
        except (sqlite3.OperationalError, TypeError):
            pass  # not created yet, or locked for a moment by the logger
        if time.time() > deadline:
            raise AssertionError(f"the recording {db} holds no {kind}:{name} frame of step {step}")
        time.sleep(0.3)


def start_viewer(owner, folder, name, args, port):
    p = Proc([VIEWER, "--port", str(port)] + args, os.path.join(folder, name + ".log"))
    owner.procs.append(p)
    deadline = time.time() + 20
    while "listening" not in p.output().lower() and "http://" not in p.output():
        if p.proc.poll() is not None or time.time() > deadline:
            raise AssertionError(f"viewer did not start; log:\n{p.output()[-3000:]}")
        time.sleep(0.1)
    return p


def open_page(owner, folder, url, name="chromium"):
    browser = cdp.Browser(1280, 720, log_path=os.path.join(folder, name + ".log"))
    owner.browsers.append(browser)
    browser.open(url)
    browser.eval("lpzReady.then(function () { return true; })", timeout=40)
    return browser


@unittest.skipUnless(os.access(VIEWER, os.X_OK), "the viewer is not built")
class LivePage(unittest.TestCase):
    """One experiment running in real time (2x), a viewer with --control and one without."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = lpztest.class_folder(cls, "lpz_page_live_")
        cls.procs, cls.browsers = [], []
        cls.addClassCleanup(cls.stop_all)
        cls.cfg, path = twowheeled_config(cls.tmp, 200000, 2.0)
        cls.db = cls.cfg["logger"]["database"]
        cls.robot, cls.agent = cls.cfg["sim"]["robots"][0]["id"], cls.cfg["agents"][0]["id"]
        for name, argv in (("logger", [LOGGER, "--config", path]),
                           ("agent", [AGENT, "--config", path, "--agent", cls.agent]),
                           ("sim", [SIM, "--config", path])):
            cls.procs.append(Proc(argv, os.path.join(cls.tmp, name + ".log")))
        start_viewer(cls, cls.tmp, "viewer", ["--config", path, "--control"], PORT)
        start_viewer(cls, cls.tmp, "viewer_readonly", ["--config", path], PORT + 1)
        cls.page = open_page(cls, cls.tmp, f"http://127.0.0.1:{PORT}/")
        cls.page.wait_for(f"lpz.state().step > 50 && !!lpz.state().robots[{json.dumps(cls.robot)}]", timeout=60,
                          what="frames of the running sim")

    @classmethod
    def stop_all(cls):
        for b in cls.browsers:
            b.close()
        for p in cls.procs:
            p.close()

    def state(self):
        return self.page.eval("lpz.state()")

    def test_page_loads_without_errors(self):
        st = self.state()
        self.assertEqual(st["mode"], "live")
        self.assertTrue(st["control"])
        self.assertEqual(st["connection"], "connected")
        self.assertEqual(self.page.errors(), [])
        self.assertEqual(st["errors"], [])

    def test_hud_shows_time_step_and_driver(self):
        self.page.wait_for("lpz.state().hud.drive.length > 0", what="the drive list in the HUD")
        hud = self.state()["hud"]
        self.assertIn(f"{self.robot} \u2190 {self.agent}", hud["drive"])
        self.assertRegex(hud["sim_time"], r"^\d+\.\d\d s$")
        self.assertGreater(int(hud["step"]), 0)
        self.assertRegex(hud["rtf"], r"\d\.\d\dx")

    def test_scene_holds_the_announced_bodies(self):
        msg = self.page.eval(f"lpzApp.robotMessages[{json.dumps(self.robot)}]")
        self.assertEqual(msg["description"]["kind"], "TwoWheeled")
        drawn = self.state()["robots"][self.robot]
        geometry = msg["geometry"]
        if geometry is None:  # a sim that announces no geometry: a marker at the main body
            self.assertEqual([s["name"] for s in drawn["shapes"]], ["placeholder"])
            self.assertEqual(len(drawn["bodies"]), 1)
        else:
            self.assertEqual(sorted(s["name"] for s in drawn["shapes"]), sorted(s["name"] for s in geometry["shapes"]))
            self.assertEqual(len(drawn["bodies"]), geometry["body_count"])
            self.assertEqual(len(drawn["rays"]), len(geometry["rays"]))

    def drawn_main_body(self):
        """(step, drawn position of body 0), read in one go."""
        r = self.page.eval(f"(function(){{var s=lpz.state(), r=s.robots[{json.dumps(self.robot)}];"
                           "return [r.step, r.bodies[0].position];})()")
        return r[0], r[1]

    def test_drawn_robot_moves_as_its_recorded_pose(self):
        step1, p1 = self.drawn_main_body()
        time.sleep(2.0)
        step2, p2 = self.drawn_main_body()
        self.assertGreater(step2, step1)
        for step, drawn in ((step1, p1), (step2, p2)):
            # The page's step is its clock (the newest frame of any stream); the bodies drawn are those of the
            # newest body-pose frame, which may be a step or two behind it while in flight: the drawn position
            # is, to float32, the recorded pose of one of the last steps up to the one shown.
            near = [lpztest.float32(recorded(self.db, "pose", self.robot, s)) for s in range(max(step - 3, 0), step + 1)]
            self.assertTrue(any(all(abs(drawn[a] - pose[a]) < 1e-6 for a in range(3)) for pose in near),
                            f"step {step}: drawn {drawn[:3]} is none of the recorded poses {[p[:3] for p in near]}")
        rec1, rec2 = (lpztest.float32(recorded(self.db, "pose", self.robot, s)) for s in (step1, step2))
        recorded_move = [rec2[i] - rec1[i] for i in range(3)]
        drawn_move = [p2[i] - p1[i] for i in range(3)]
        self.assertGreater(sum(abs(d) for d in drawn_move), 1e-3, f"the robot did not move between steps {step1} and {step2}")
        for axis in range(3):
            self.assertAlmostEqual(drawn_move[axis], recorded_move[axis], places=6)

    def test_plot_values_equal_the_recording(self):
        panel = self.page.eval(f"lpz.addPanel('sensors:{self.robot}', '*')")
        data = self.page.wait_for(f"(function(){{var d=lpz.panel('{panel}'); return d.steps.length >= 5 ? d : null;}})()",
                                  what="values in the new panel")
        self.assertIsNone(data["error"])
        names = self.page.eval(f"lpzApp.robotMessages['{self.robot}'].description.sensor_names")
        self.assertEqual(data["names"], names)
        for step, values in list(zip(data["steps"], data["values"]))[-5:]:
            row = recorded(self.db, "sensors", self.robot, step)
            self.assertEqual(len(values), len(row))
            for got, want in zip(values, row):
                self.assertAlmostEqual(got, want, places=9, msg=f"step {step}")

    def test_plot_with_a_channel_pattern(self):
        panel = self.page.eval(f"lpz.addPanel('internals:{self.agent}', 'C[0,*]')")
        data = self.page.wait_for(f"(function(){{var d=lpz.panel('{panel}'); return d.steps.length >= 2 ? d : null;}})()",
                                  what="C[0,*] values")
        self.assertTrue(data["names"] and all(n.startswith("C[0,") for n in data["names"]), data["names"])
        bad = self.page.eval(f"lpz.addPanel('internals:{self.agent}', 'nosuch[*]')")
        error = self.page.wait_for(f"lpz.panel('{bad}').error", what="the refusal of a pattern that selects nothing")
        self.assertIn("nosuch", error)

    def test_matrix_view_shows_the_agents_current_C(self):
        views = self.page.wait_for("(function(){var m=lpz.state().matrices; var k=Object.keys(m).filter("
                                   "function(id){return m[id].matrix==='C' && m[id].rows>0;}); return k.length ? m[k[0]] : null;})()",
                                   what="a matrix view of C with values")
        self.assertEqual(views["agent"], self.agent)
        names = self.page.eval(f"lpz.state().sources['internals:{self.agent}'].names")
        row = recorded(self.db, "internals", self.agent, views["step"])
        self.assertEqual(views["rows"] * views["cols"], sum(1 for n in names if n.startswith("C[")))
        for i in range(views["rows"]):
            for j in range(views["cols"]):
                self.assertAlmostEqual(views["values"][i][j], row[names.index(f"C[{i},{j}]")], places=9)
        # current: its step is near the sim's, not a stale one
        self.assertLess(self.state()["step"] - views["step"], 400)  # 2 s at the sim's 200 steps/s

    def test_parameter_set_from_the_page_reaches_the_agent(self):
        self.page.wait_for(f"lpz.state().params['{self.agent}'] && lpz.state().params['{self.agent}'].epsC !== undefined",
                           what="the agent's parameters")
        reply = self.page.eval(f"lpz.setParam('{self.agent}', 'epsC', 0.25)")
        self.assertTrue(reply["ok"], reply)
        self.page.wait_for(f"Math.abs(lpz.state().params['{self.agent}'].epsC - 0.25) < 1e-12",
                           what="the agent's parameter state with epsC 0.25")

    def test_read_only_viewer_refuses_parameters(self):
        page = open_page(self, self.tmp, f"http://127.0.0.1:{PORT + 1}/", name="chromium_readonly")
        self.assertFalse(page.eval("lpz.state().control"))
        page.wait_for(f"!!lpz.state().params['{self.agent}']", what="the agent's parameters")
        self.assertTrue(page.eval("Array.prototype.every.call(document.querySelectorAll('#params input'),"
                                  "function (i) { return i.disabled; })"))
        reply = page.eval(f"lpz.setParam('{self.agent}', 'epsA', 0.33)")
        self.assertFalse(reply["ok"])
        self.assertIn("--control", reply["message"])
        time.sleep(1)
        self.assertNotAlmostEqual(self.state()["params"][self.agent]["epsA"], 0.33)

    def test_camera_keys_and_help(self):
        self.page.press("f")
        self.assertEqual(self.state()["camera"]["mode"], "follow")
        self.page.press("t")
        self.assertEqual(self.state()["camera"]["mode"], "tv")
        self.page.press("o")
        self.assertEqual(self.state()["camera"]["mode"], "orbit")
        self.page.press("h")
        self.assertTrue(self.state()["help_shown"])
        self.page.press("h")
        self.assertFalse(self.state()["help_shown"])

    def test_follow_camera_stays_near_the_robot(self):
        self.page.eval(f"lpz.camera('follow', '{self.robot}')")
        # The camera closes in over the frames the page draws (its smoothing advances at most 0.25 s per frame),
        # so on a loaded machine it takes longer than 2-3 s of wall time: wait for it, up to 20 s.
        where = f"(function(){{var s=lpz.state(); return [s.camera.position, s.robots['{self.robot}'].bodies[0].position];}})()"
        deadline = time.time() + 20
        while True:
            r = self.page.eval(where)
            distance = sum((a - b) ** 2 for a, b in zip(r[0], r[1])) ** 0.5
            if distance < 6.0 or time.time() > deadline:
                break
            time.sleep(0.25)
        self.assertLess(distance, 6.0)
        self.page.eval("lpz.camera('orbit')")

    def test_record_button_makes_a_webm(self):
        self.page.click("#record")
        self.page.wait_for("lpz.state().recording", what="recording")
        self.page.wait_for("lpz.state().frames_drawn", what="frames drawn")
        drawn = self.state()["frames_drawn"]
        self.page.wait_for(f"lpz.state().frames_drawn > {drawn} + 10", timeout=30, what="ten frames recorded")
        result = self.page.eval("lpz.record()")
        self.assertEqual(result["type"], "video/webm")
        self.assertGreater(result["bytes"], 1000)
        self.assertTrue(result["name"].endswith(".webm"))


@unittest.skipUnless(os.access(VIEWER, os.X_OK), "the viewer is not built")
class LiveDrive(lpztest.ProcessTest):
    """The HUD's drive list follows the experiment: an agent killed, the robot lost, a new agent attached."""

    def test_hud_follows_a_killed_and_restarted_agent(self):
        self.browsers = []
        self.addCleanup(lambda: [b.close() for b in self.browsers])
        cfg, path = twowheeled_config(self.tmp, 0, 2.0)  # until stopped
        agent_argv = [AGENT, "--config", path, "--agent", cfg["agents"][0]["id"]]
        self.start("logger", [LOGGER, "--config", path])
        agent = self.start("agent", agent_argv)
        self.start("sim", [SIM, "--config", path])
        start_viewer(self, self.tmp, "viewer", ["--config", path], PORT)
        page = open_page(self, self.tmp, f"http://127.0.0.1:{PORT}/")
        drive = "lpz.state().hud.drive.join('|')"
        page.wait_for(f"{drive} === 'nimm2 \u2190 sox0'", timeout=30, what="nimm2 driven by sox0 in the HUD")
        agent.kill()
        lost = page.wait_for(f"/nimm2 .*\\((lost|free)\\)/.test({drive}) && {drive}", timeout=15,
                             what="the HUD to show nimm2 without its driver")
        self.assertIn("nimm2", lost)
        self.start("agent2", agent_argv)
        page.wait_for(f"{drive} === 'nimm2 \u2190 sox0'", timeout=30, what="nimm2 driven again")
        self.assertEqual(page.errors(), [])


def wait_for_output(proc, pattern, timeout):
    """The first match of `pattern` in proc's output (AssertionError after timeout)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        m = re.search(pattern, proc.output())
        if m:
            return m
        time.sleep(0.05)
    raise AssertionError(f"'{pattern}' not seen within {timeout} s in:\n{proc.output()[-3000:]}")


@unittest.skipUnless(os.access(VIEWER, os.X_OK), "the viewer is not built")
class ReplayDrive(lpztest.ProcessTest):
    """A replay's HUD names who drove the robot at the step shown: a recording with a hot swap."""

    def test_hud_names_the_driver_before_and_after_a_hot_swap(self):
        self.browsers = []
        self.addCleanup(lambda: [b.close() for b in self.browsers])
        cfg, path = twowheeled_config(self.tmp, 1500, 4.0)
        robot, db = cfg["sim"]["robots"][0]["id"], cfg["logger"]["database"]
        agent = [AGENT, "--config", path, "--agent", cfg["agents"][0]["id"]]
        logger = self.start("logger", [LOGGER, "--config", path])
        first = self.start("first", agent + ["--id", "first"])
        sim = self.start("sim", [SIM, "--config", path])
        wait_for_output(sim, r"running in lockstep", 30)
        time.sleep(0.5)
        second = self.start("second", agent + ["--id", "second", "--take-over"])
        swap = int(wait_for_output(sim, rf"agent second took {robot} over from first at step (\d+)", 30).group(1))
        for p in (sim, first, second, logger):
            self.assertEqual(p.wait(120), 0, p.output()[-3000:])
        self.assertGreater(swap, 10)
        self.assertLess(swap, 1490)

        start_viewer(self, self.tmp, "viewer", ["--replay", db], PORT)
        page = open_page(self, self.tmp, f"http://127.0.0.1:{PORT}/")
        drive = "lpz.state().hud.drive.join('|')"
        for step, driver in ((swap - 10, "first"), (swap, "second"), (1400, "second"), (swap - 1, "first")):
            self.assertEqual(page.eval(f"lpz.seek({step})")["step"], step)
            shown = page.wait_for(f"{drive} === '{robot} \u2190 {driver}' && {drive}", timeout=10,
                                  what=f"step {step}: {robot} driven by {driver} in the HUD")
            self.assertEqual(shown, f"{robot} \u2190 {driver}")
        self.assertEqual(page.errors(), [])


class Recorded(unittest.TestCase):
    """A finished recording of TwoWheeled driven by Sox for 8 s (800 steps)."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = lpztest.class_folder(cls, "lpz_page_replay_")
        cls.procs, cls.browsers = [], []
        cls.addClassCleanup(cls.stop_all)
        cfg, path = twowheeled_config(cls.tmp, 800, 0)
        cls.db = cfg["logger"]["database"]
        cls.robot = cfg["sim"]["robots"][0]["id"]
        procs = [Proc(argv, os.path.join(cls.tmp, name + ".log")) for name, argv in (
            ("logger", [LOGGER, "--config", path]), ("agent", [AGENT, "--config", path, "--agent", cfg["agents"][0]["id"]]),
            ("sim", [SIM, "--config", path]))]
        cls.procs.extend(procs)
        for p in reversed(procs):
            if p.wait(120) != 0:
                raise AssertionError(f"{p.argv[0]} failed; log:\n{p.output()[-3000:]}")

    @classmethod
    def stop_all(cls):
        for b in cls.browsers:
            b.close()
        for p in cls.procs:
            p.close()


@unittest.skipUnless(os.access(VIEWER, os.X_OK), "the viewer is not built")
class ReplayPage(Recorded):
    """The recording served by `viewer --replay`: replay bar, seek, play, pause, speed."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        start_viewer(cls, cls.tmp, "viewer", ["--replay", cls.db], PORT)
        cls.page = open_page(cls, cls.tmp, f"http://127.0.0.1:{PORT}/")

    def drawn(self):
        return self.page.eval(f"lpz.state().robots['{self.robot}'].bodies[0].position")

    def test_replay_controls_are_shown(self):
        st = self.page.eval("lpz.state()")
        self.assertEqual(st["mode"], "replay")
        self.assertTrue(self.page.eval("getComputedStyle(document.getElementById('replay')).display !== 'none'"))
        steps, _, _ = lpztest.frames(self.db, "pose", self.robot)
        self.assertEqual(int(self.page.eval("document.getElementById('seek').max")), steps[-1])
        self.assertEqual(self.page.errors(), [])

    def test_seek_shows_the_pose_of_step_k(self):
        positions = {}
        for k in (600, 150):
            shown = self.page.eval(f"lpz.seek({k})")
            self.assertEqual(shown["step"], k)
            positions[k] = self.drawn()
            pose = lpztest.float32(recorded(self.db, "pose", self.robot, k))  # float32 on the wire
            for axis in range(3):
                self.assertAlmostEqual(positions[k][axis], pose[axis], places=6, msg=f"step {k}")
            self.assertEqual(int(self.page.eval("document.getElementById('seek').value")), k)
        self.assertNotEqual(positions[600], positions[150])

    def test_scene_and_body_poses_from_the_recording(self):
        con = sqlite3.connect(self.db)
        try:
            scene = {(kind, name): json.loads(text) for kind, name, text in
                     con.execute("select kind, name, json from scene")}
        finally:
            con.close()
        geometry = scene[("robot", self.robot)]
        shown = self.page.eval(f"lpz.seek(400)")
        self.assertEqual(shown["step"], 400)
        drawn = self.page.eval(f"lpz.state().robots['{self.robot}']")
        self.assertEqual(sorted(s["name"] for s in drawn["shapes"]), sorted(s["name"] for s in geometry["shapes"]))
        self.assertEqual(len(drawn["bodies"]), geometry["body_count"])
        self.assertEqual(len(drawn["rays"]), len(geometry["rays"]))
        worlds = self.page.eval("lpz.state().worlds")
        for (kind, name), g in scene.items():
            if kind == "world":
                self.assertEqual(sorted(s["name"] for s in worlds[f"{g['sim_id']}/{name}"]["shapes"]),
                                 sorted(s["name"] for s in g["shapes"]))
        # every body where the recording has it at step 400 (7 values per body: position, then orientation)
        poses = lpztest.float32(recorded(self.db, "bodies", self.robot, 400))  # float32 on the wire
        for b, body in enumerate(drawn["bodies"]):
            for axis in range(3):
                self.assertAlmostEqual(body["position"][axis], poses[7 * b + axis], places=6, msg=f"body {b}")
            for axis in range(4):
                self.assertAlmostEqual(body["quaternion"][axis], poses[7 * b + 3 + axis], places=6, msg=f"body {b}")

    def test_play_pause_and_speed(self):
        self.page.eval("lpz.seek(100)")
        self.page.eval("lpz.speed(2)")
        self.page.eval("lpz.play()")
        self.page.wait_for("lpz.state().step > 150", what="playing on from step 100")
        self.page.eval("lpz.pause()")
        time.sleep(0.5)
        paused = self.page.eval("lpz.state().step")
        time.sleep(1.0)
        self.assertEqual(self.page.eval("lpz.state().step"), paused)



@unittest.skipUnless(os.access(VIEWER, os.X_OK), "the viewer is not built")
class PageDrawing(Recorded):
    """How the page turns scene messages (the JSON of lpz::scene::to_json) into what it draws: every
    shape kind, the terrain mesh, body poses and IR rays. The page is the viewer's, the messages are
    handed to it directly (lpz.feed) so that each kind is exercised whatever the sim's worlds hold."""

    STATIC = 4294967295

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        start_viewer(cls, cls.tmp, "viewer", ["--replay", cls.db], PORT)
        cls.page = open_page(cls, cls.tmp, f"http://127.0.0.1:{PORT}/")

    def shape(self, name, kind, size, body, position, orientation=(0, 0, 0, 1)):
        return {"name": name, "shape": kind, "size": list(size), "color": [0.5, 0.5, 0.5, 1], "body": body,
                "position": list(position), "orientation": list(orientation)}

    def test_every_shape_kind_and_the_terrain(self):
        heights = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1]  # 4 columns x 3 rows
        world = {"sim_id": "simT", "world": "test", "body_count": 0, "shapes": [
            self.shape("ground", "plane", (0, 0, 0), self.STATIC, (0, 0, 0)),
            self.shape("a_box", "box", (1, 0.5, 0.5), self.STATIC, (1, 2, 0.25)),
            self.shape("a_sphere", "sphere", (0.3, 0, 0), self.STATIC, (-2, 2, 0.3)),
            self.shape("a_cylinder", "cylinder", (0.3, 0.8, 0), self.STATIC, (2, -2, 0.4)),
            self.shape("a_capsule", "capsule", (0.2, 1, 0), self.STATIC, (-2, -2, 0.2), (0.7071068, 0, 0, 0.7071068))],
            "terrain_columns": 4, "terrain_rows": 3, "terrain_size": [6, 4], "terrain_position": [10, 0, 0.5],
            "terrain_color": [0.4, 0.6, 0.3, 1], "terrain_heights": heights}
        self.page.eval(f"lpz.feed({json.dumps({'type': 'world', 'geometry': world})})")
        drawn = self.page.eval("lpz.state().worlds['simT/test']")
        self.assertTrue(drawn["terrain"])
        by_name = {s["name"]: s for s in drawn["shapes"]}
        self.assertEqual(set(by_name), {"ground", "a_box", "a_sphere", "a_cylinder", "a_capsule"})
        for s in world["shapes"]:
            self.assertEqual(by_name[s["name"]]["shape"], s["shape"])
            for got, want in zip(by_name[s["name"]]["position"], s["position"]):
                self.assertAlmostEqual(got, want, places=6)
        # the capsule turned by its quaternion: 90 degrees about x puts its axis (local z) along -y
        extent = self.page.eval("(function(){var o=lpzApp.scene.worlds['simT/test'].set.root.getObjectByName('a_capsule');"
                                "var b=new THREE.Box3().setFromObject(o); return [b.max.x-b.min.x, b.max.y-b.min.y, b.max.z-b.min.z];})()")
        self.assertAlmostEqual(extent[1], 1.4, delta=0.02)
        self.assertAlmostEqual(extent[2], 0.4, delta=0.02)
        vertices = self.page.eval("Array.from(lpzApp.scene.worlds['simT/test'].set.root.getObjectByName('terrain')"
                                  ".geometry.attributes.position.array)")
        self.assertEqual(len(vertices), 12 * 3)
        for row in range(3):
            for col in range(4):
                i = row * 4 + col
                x, y, z = vertices[3 * i:3 * i + 3]
                self.assertAlmostEqual(x, 10 - 3 + col * 2, places=5)
                self.assertAlmostEqual(y, -2 + row * 2, places=5)
                self.assertAlmostEqual(z, 0.5 + heights[i], places=5)

    def test_body_poses_and_rays(self):
        geometry = {"robot_id": "bot", "sim_id": "simT", "world": "test", "body_count": 2, "shapes": [
            self.shape("chassis", "box", (0.4, 0.2, 0.1), 0, (0, 0, 0)),
            self.shape("arm", "cylinder", (0.05, 0.3, 0), 1, (0, 0, 0.15))],
            "rays": [{"channel": 1, "body": 0, "origin": [0.2, 0, 0], "direction": [1, 0, 0], "range": 2.0}]}
        description = {"robot_id": "bot", "kind": "Test", "sim_id": "simT", "world": "test",
                       "sensor_names": ["a", "ir"], "motor_names": []}
        self.page.eval(f"lpz.feed({json.dumps({'type': 'robot', 'description': description, 'geometry': geometry})})")
        yaw90 = [0, 0, 0.7071068, 0.7071068]
        frame = {"type": "frame", "step": 100000, "sim_time": 1000.0,
                 "bodies": {"bot": [1, 2, 0.05] + yaw90 + [3, 4, 0.5, 0, 0, 0, 1]}, "sensors": {"bot": [0, 0.75]}}
        self.page.eval(f"lpz.feed({json.dumps(frame)})")
        drawn = self.page.eval("lpz.state().robots.bot")
        shapes = {s["name"]: s["position"] for s in drawn["shapes"]}
        for got, want in zip(shapes["chassis"], [1, 2, 0.05]):
            self.assertAlmostEqual(got, want, places=6)
        for got, want in zip(shapes["arm"], [3, 4, 0.65]):  # body 1's pose plus the shape's offset
            self.assertAlmostEqual(got, want, places=6)
        self.assertEqual(drawn["rays"], [{"channel": 1, "value": 0.75, "color": drawn["rays"][0]["color"]}])
        # the beam ends at the hit: 1 - d/range = 0.75 -> d = 0.5, from (0.2, 0, 0) along body x, turned 90 degrees
        end = self.page.eval("(function(){var b=lpzApp.scene.robots.bot.rays[0].line; b.updateMatrixWorld(true);"
                             "return new THREE.Vector3(0,1,0).applyMatrix4(b.matrixWorld).toArray();})()")
        for got, want in zip(end, [1, 2 + 0.2 + 0.5, 0.05]):
            self.assertAlmostEqual(got, want, places=5)
        near = drawn["rays"][0]["color"]
        self.page.eval(f"lpz.feed({json.dumps(dict(frame, step=100001, sensors={'bot': [0, 0.0]}))})")
        self.assertNotEqual(self.page.eval("lpz.state().robots.bot.rays[0].color"), near)

    def test_only_the_watched_robots_world_is_drawn(self):
        for world in ("left", "right"):
            geometry = {"sim_id": "simW", "world": world, "body_count": 0, "terrain_columns": 0, "terrain_rows": 0,
                        "terrain_size": [0, 0], "terrain_position": [0, 0, 0], "terrain_color": [0, 0, 0, 1],
                        "terrain_heights": [], "shapes": [self.shape("wall_0", "box", (1, 0.1, 0.5), self.STATIC, (0, 2, 0.25))]}
            self.page.eval(f"lpz.feed({json.dumps({'type': 'world', 'geometry': geometry})})")
            robot = {"robot_id": f"r_{world}", "sim_id": "simW", "world": world, "body_count": 1,
                     "shapes": [self.shape("chassis", "box", (0.2, 0.2, 0.2), 0, (0, 0, 0))], "rays": []}
            description = {"robot_id": f"r_{world}", "kind": "Test", "sim_id": "simW", "world": world,
                           "sensor_names": [], "motor_names": []}
            self.page.eval(f"lpz.feed({json.dumps({'type': 'robot', 'description': description, 'geometry': robot})})")
        shown = ("(function(){lpzApp.scene.render(0); var s=lpz.state();"
                 "return [s.worlds['simW/left'].visible, s.worlds['simW/right'].visible,"
                 "s.robots.r_left.visible, s.robots.r_right.visible];})()")
        self.page.eval("lpz.camera('follow', 'r_left')")
        self.assertEqual(self.page.eval(shown), [True, False, True, False])
        self.page.eval("lpz.camera('tv', 'r_right')")
        self.assertEqual(self.page.eval(shown), [False, True, False, True])
        self.page.eval("lpz.camera('orbit')")


@unittest.skipUnless(os.access(VIEWER, os.X_OK), "the viewer is not built")
class Reconnect(Recorded):
    """A viewer that goes away and comes back: the page says so, reconnects and shows the scene again."""

    def test_page_reconnects_to_a_restarted_viewer(self):
        viewer = start_viewer(self, self.tmp, "viewer", ["--replay", self.db], PORT)
        page = open_page(self, self.tmp, f"http://127.0.0.1:{PORT}/")
        viewer.kill()
        page.wait_for("lpz.state().connection.indexOf('disconnected') === 0", timeout=10, what="the page to notice")
        self.assertTrue(page.eval("getComputedStyle(document.getElementById('connection')).display !== 'none'"))
        start_viewer(self, self.tmp, "viewer2", ["--replay", self.db], PORT)
        page.wait_for("lpz.state().connection === 'connected'", timeout=15, what="the page to reconnect")
        shown = page.eval("lpz.seek(300)")
        self.assertEqual(shown["step"], 300)
        pose = lpztest.float32(recorded(self.db, "pose", self.robot, 300))  # float32 on the wire
        drawn = page.eval(f"lpz.state().robots['{self.robot}'].bodies[0].position")
        for axis in range(3):
            self.assertAlmostEqual(drawn[axis], pose[axis], places=6)


class Render(Recorded):
    """`lpz_log render`: the recording as an MP4 with the page's look."""

    def test_render_to_mp4(self):
        out = os.path.join(self.tmp, "run.mp4")
        r = subprocess.run([LPZ_LOG, "render", self.db, "--out", out, "--robot", self.robot, "--camera", "follow",
                            "--size", "320x240", "--fps", "10", "--from", "2", "--to", "6"],
                           capture_output=True, text=True, timeout=240)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        probe = json.loads(subprocess.check_output(
            ["ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries",
             "stream=width,height,r_frame_rate,nb_frames:format=duration", "-of", "json", out]))
        stream = probe["streams"][0]
        self.assertEqual((stream["width"], stream["height"]), (320, 240))
        self.assertEqual(stream["r_frame_rate"], "10/1")
        self.assertAlmostEqual(float(probe["format"]["duration"]), 4.0, delta=0.15)
        raw = subprocess.check_output(["ffmpeg", "-v", "error", "-i", out, "-f", "rawvideo", "-pix_fmt", "gray", "-"])
        size = 320 * 240
        frames = [raw[i:i + size] for i in range(0, len(raw) - size + 1, size)]
        self.assertEqual(len(frames), 40)
        # the robot moves in this span (else the check below proves nothing) ...
        steps, _, poses = lpztest.frames(self.db, "pose", self.robot)
        at = {s: p for s, p in zip(steps, poses)}
        moving = [i for i in range(39) if abs(at[200 + 10 * (i + 1)][0] - at[200 + 10 * i][0]) +
                  abs(at[200 + 10 * (i + 1)][1] - at[200 + 10 * i][1]) > 1e-3]
        self.assertGreater(len(moving), 10, "the robot hardly moves in the rendered span")
        # ... and then consecutive frames differ
        for i in moving:
            diff = sum(abs(a - b) for a, b in zip(frames[i], frames[i + 1])) / size
            self.assertGreater(diff, 0.05, f"frames {i} and {i + 1} are the same though the robot moved")


if __name__ == "__main__":
    unittest.main()
