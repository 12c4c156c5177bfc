#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Frames per second the viewer's page keeps in headless Chromium (SwiftShader WebGL, on
the CPU) while N robots move at 25 pose updates per second.

The page is served as files (viewer/web and Debian's three.js) and fed by a script inside
the page: every 40 ms one frame message for all N robots (TwoWheeled-like: a capsule,
two wheels, two IR rays each), turned into JSON text and parsed as if it came from the
viewer's WebSocket, so the page's own work (parse, pose update, draw) is measured, not the
viewer process. Per N it prints the pose updates drawn per second (25 = every update
shown), in a second pass with the page drawing every animation frame the most frames per
second it reaches, and the median cost of one draw (render + wait for the pixels) with the
rate it allows; the 0-robot row (arena only) is the floor measured in the same run.
With --render, video frames as `lpz_log render` makes them: the page in render mode (high
quality) at each size draws step k (lpzRender) and Chromium takes a PNG screenshot of it, frame
after frame; the empty arena at the same size is the floor. (Without the replay viewer's seek and
ffmpeg, which `lpz_log render` adds: a few percent.)
Beside the wall-clock figures, which a loaded machine stretches, it prints the CPU time all
of Chromium's processes spent per frame (in the fed pass, per frame drawn; in the draw-cost
pass, per draw): a machine shared with other work slows a frame, but hardly changes how much
CPU the frame takes.

    python3 scripts/bench_page.py [--robots 0,1,10,50] [--seconds 8] [--render 1280x720,640x360]
"""

import argparse
import base64
import http.server
import json
import os
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))
import cdp  # noqa: E402

THREE = "/usr/share/javascript/three"
EXTRA_FLAGS = []  # --chromium-flag

# The bench scene: an arena with N robots; lpzBench.frame(step) feeds the frame of that step
# (encoded as the viewer's binary frame message and decoded by the page's own decoder, as if it
# came from the viewer's WebSocket).
SCENE = r"""
window.lpzBench = (function (robots) {
  var S = 4294967295, Q = [0, Math.SQRT1_2, 0, Math.SQRT1_2];
  function shape(name, kind, size, color, body, pos) {
    return {name: name, shape: kind, size: size, color: color, body: body, position: pos || [0, 0, 0],
            orientation: kind === 'capsule' ? Q : [0, 0, 0, 1]};
  }
  lpz.feed({type: 'hello', mode: 'live', control: false, experiment: 'bench_' + robots});
  var walls = [[[0, 8, 0.25], [16, 0.1, 0.5]], [[0, -8, 0.25], [16, 0.1, 0.5]], [[8, 0, 0.25], [0.1, 16, 0.5]], [[-8, 0, 0.25], [0.1, 16, 0.5]]];
  lpz.feed({type: 'world', geometry: {sim_id: 'sim0', world: 'arena', body_count: 0, terrain_columns: 0, terrain_rows: 0,
    terrain_size: [0, 0], terrain_position: [0, 0, 0], terrain_color: [0, 0, 0, 1], terrain_heights: [],
    shapes: [shape('ground', 'plane', [0, 0, 0], [0.6, 0.65, 0.55, 1], S)].concat(walls.map(function (w, i) {
      return shape('wall_' + i, 'box', w[1], [0.55, 0.45, 0.4, 1], S, w[0]); }))}});
  var ids = [];
  for (var r = 0; r < robots; r++) {
    var id = 'nimm' + r;
    ids.push(id);
    lpz.feed({type: 'robot', description: {robot_id: id, kind: 'TwoWheeled', sim_id: 'sim0', world: 'arena',
              sensor_names: ['wheel_left', 'wheel_right', 'ir_left', 'ir_right'], motor_names: ['wheel_left', 'wheel_right']},
      geometry: {robot_id: id, sim_id: 'sim0', world: 'arena', body_count: 3,
        shapes: [shape('chassis', 'capsule', [0.2, 0.6, 0], [0.85, 0.75, 0.1, 1], 0),
                 shape('wheel_left', 'sphere', [0.255, 0, 0], [0.9, 0.2, 0.1, 1], 1),
                 shape('wheel_right', 'sphere', [0.255, 0, 0], [0.9, 0.2, 0.1, 1], 2)],
        rays: [{channel: 2, body: 0, origin: [0.45, 0.1, 0], direction: [0.97, 0.24, 0], range: 1},
               {channel: 3, body: 0, origin: [0.45, -0.1, 0], direction: [0.97, -0.24, 0], range: 1}]}});
  }
  lpz.feed({type: 'owners', owners: ids});
  // The viewer's frame message (docs/viewer.md, Frames): header, then per robot 21 pose and 4 sensor float32s.
  function encode(step, t, bodies, sensors) {
    var buffer = new ArrayBuffer(28 + ids.length * (12 + 4 * 25)), view = new DataView(buffer), at = 28;
    view.setUint32(0, 0x4C505A46, false);
    view.setUint32(4, ids.length, true);
    view.setBigUint64(8, BigInt(step), true);
    view.setFloat64(16, t, true);
    view.setUint32(24, ids.length, true);
    ids.forEach(function (id, i) {
      view.setUint32(at, i, true); view.setUint32(at + 4, 21, true); view.setUint32(at + 8, 4, true);
      new Float32Array(buffer, at + 12, 25).set(bodies[id].concat(sensors[id]));
      at += 12 + 4 * 25;
    });
    return buffer;
  }
  function frame(step) {
    var t = step * 0.01, bodies = {}, sensors = {};
    ids.forEach(function (id, i) {
      var cx = -3.85 + 1.1 * (i % 8), cy = -3.3 + 1.1 * Math.floor(i / 8), a = t / 2 + i, yaw = a + Math.PI / 2;
      var x = cx + 0.3 * Math.cos(a), y = cy + 0.3 * Math.sin(a), qz = Math.sin(yaw / 2), qw = Math.cos(yaw / 2);
      var px = -Math.sin(yaw) * 0.3, py = Math.cos(yaw) * 0.3;
      bodies[id] = [x, y, 0.26, 0, 0, qz, qw, x + px, y + py, 0.255, 0, 0, 0, 1, x - px, y - py, 0.255, 0, 0, 0, 1];
      sensors[id] = [0, 0, 0.5 + 0.5 * Math.sin(t + i), 0.5 + 0.5 * Math.cos(t + i)];
    });
    lpzApp.handle(lpzDecodeFrame(encode(step, t, bodies, sensors), lpzApp.frameOwners));
  }
  // the whole arena in view, every robot drawn
  function overview() {
    lpzApp.scene.camera.position.set(0, -10, 8);
    lpzApp.scene.controls.target.set(0, 0, 0);
    lpzApp.scene.controls.update();
  }
  overview();
  return {frame: frame, overview: overview};
})(ROBOTS);
"""

# Live: every 40 ms one frame for all robots, for SECONDS; counts what reached the canvas.
FEEDER = r"""
(function (seconds) {
  var step = 0;
  return new Promise(function (resolve) {
    var timer = setInterval(function () { step += 4; lpzBench.frame(step); }, 40);
    var start = performance.now(), drawn0 = lpzApp.framesDrawn, updates = 0;
    // count the distinct frames that reached the canvas
    var origRender = lpzApp.scene.render.bind(lpzApp.scene), shownStep = null;
    lpzApp.scene.render = function (dt) { origRender(dt); if (lpzApp.frame && lpzApp.frame.step !== shownStep) { shownStep = lpzApp.frame.step; updates++; } };
    setTimeout(function () {
      clearInterval(timer);
      var secs = (performance.now() - start) / 1000;
      resolve({fed: step / 4 / secs, updates: updates / secs, fps: (lpzApp.framesDrawn - drawn0) / secs,
               canvas: [lpzApp.scene.canvas.width, lpzApp.scene.canvas.height]});
    }, seconds * 1000);
  });
})(SECONDS)
"""


class Files(http.server.SimpleHTTPRequestHandler):
    """/ -> viewer/web/index.html, /static/ -> viewer/web/, /three/ -> Debian's three.js (as the viewer maps them)."""
    web = os.path.join(ROOT, "viewer", "web")  # --web: another copy of the page, e.g. an older commit's

    def translate_path(self, path):
        path = path.split("?")[0]
        if path == "/":
            return os.path.join(self.web, "index.html")
        if path.startswith("/static/"):
            return os.path.join(self.web, path[len("/static/"):])
        if path.startswith("/three/"):
            return os.path.join(THREE, path[len("/three/"):])
        return "/nonexistent"

    def log_message(self, *args):
        pass


# One draw of the scene, waited for (readPixels): the median of 30 is the page's drawing cost per
# frame, less disturbed by other processes than a rate is on a busy machine.
DRAW_COST = r"""
(function () {
  var r = lpzApp.scene.renderer, gl = r.getContext(), px = new Uint8Array(4), times = [];
  for (var i = 0; i < 31; i++) {
    var t = performance.now();
    lpzApp.scene.render(0.04);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    if (i > 0) times.push(performance.now() - t);
  }
  times.sort(function (a, b) { return a - b; });
  return {ms: times[15], calls: r.info.render.calls, triangles: r.info.render.triangles};
})()
"""


def session_cpu(session):
    """CPU seconds (user + system) of every live process in the session (the browser and its children)."""
    total = 0
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # from field 3 (state) on
        if int(fields[3]) == session:
            total += int(fields[11]) + int(fields[12])
    return total / os.sysconf("SC_CLK_TCK")


def measure(port, robots, seconds, continuous, size):
    browser = cdp.Browser(size[0], size[1], extra_flags=EXTRA_FLAGS)  # its own session: session id = its pid
    try:
        browser.open(f"http://127.0.0.1:{port}/?nows=1" + ("&continuous=1" if continuous else ""))
        browser.eval(SCENE.replace("ROBOTS", str(robots)))
        cpu = session_cpu(browser.proc.pid)
        result = browser.eval(FEEDER.replace("SECONDS", str(seconds)), timeout=seconds + 60)
        result["cpu_frame_ms"] = 1000 * (session_cpu(browser.proc.pid) - cpu) / max(1, result["fps"] * seconds)
        cpu = session_cpu(browser.proc.pid)
        result.update(browser.eval(DRAW_COST, timeout=120))
        result["cpu_draw_ms"] = 1000 * (session_cpu(browser.proc.pid) - cpu) / 31
        return result
    finally:
        browser.close()


def measure_render(port, robots, size, frames):
    """Video frames drawn and captured one after the other: {fps, draw_ms, capture_ms, cpu_ms, kb}."""
    width, height = size
    # the window at least 640x480 (a smaller headless window never finishes a screenshot), the page at the size
    browser = cdp.Browser(max(width, 640), max(height, 480), extra_flags=EXTRA_FLAGS)
    try:
        browser.call("Emulation.setDeviceMetricsOverride",
                     {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})
        browser.open(f"http://127.0.0.1:{port}/?nows=1&render=1&camera=orbit&fps=25")
        browser.eval(SCENE.replace("ROBOTS", str(robots)) + "lpzBench.frame(0); 0")
        browser.eval("Promise.resolve(window.lpzReady).then(function () { lpzBench.overview(); return true; })")
        opts = json.dumps({"width": width, "height": height})
        render = ("(function (k) { lpzBench.frame(k); "
                  "return window.lpzRender(k, %s).then(function (r) { return r.step; }); })" % opts)
        draw = capture = 0
        cpu = session_cpu(browser.proc.pid)
        start = time.time()
        for i in range(frames + 1):
            if i == 1:  # the first frame compiles the shaders: not counted
                draw = capture = 0
                cpu = session_cpu(browser.proc.pid)
                start = time.time()
            t0 = time.time()
            browser.eval(render + f"({4 * (i + 1)})")
            t1 = time.time()
            shot = browser.call("Page.captureScreenshot", {"format": "png", "fromSurface": True})
            image = base64.b64decode(shot["data"])
            draw += t1 - t0
            capture += time.time() - t1
        wall = time.time() - start
        return {"fps": frames / wall, "draw_ms": 1000 * draw / frames, "capture_ms": 1000 * capture / frames,
                "cpu_ms": 1000 * (session_cpu(browser.proc.pid) - cpu) / frames, "kb": len(image) / 1024}
    finally:
        browser.close()


def render_table(port, sizes, counts, frames):
    print(f"\nvideo frames as lpz_log render makes them (render mode, high quality, PNG screenshots), "
          f"{frames} frames per row, load {os.getloadavg()[0]:.1f}")
    print(f"{'size':>9} {'robots':>6} {'frames/s':>9} {'draw ms':>8} {'capture ms':>11} {'cpu/frame':>10} "
          f"{'vs 0 robots':>12} {'png kB':>7}")
    for size in sizes:
        floor = None
        for n in counts:
            r = measure_render(port, n, size, frames)
            if floor is None:
                floor = r["cpu_ms"]
            print(f"{size[0]:>4}x{size[1]:<4} {n:>6} {r['fps']:>9.2f} {r['draw_ms']:>8.0f} {r['capture_ms']:>11.0f} "
                  f"{r['cpu_ms']:>10.0f} {r['cpu_ms'] / floor:>11.2f}x {r['kb']:>7.0f}")
            sys.stdout.flush()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", default="0,1,10,50")
    ap.add_argument("--seconds", type=float, default=8)
    ap.add_argument("--window", default="1280x720", help="browser window (the canvas is the window less the side panel)")
    ap.add_argument("--render", default="", help="video sizes to measure as well, e.g. 1280x720,640x360")
    ap.add_argument("--render-robots", default="0,1", help="robots in the video rows (the first is the floor)")
    ap.add_argument("--frames", type=int, default=20, help="video frames per row")
    ap.add_argument("--chromium-flag", action="append", default=[], help="one more Chromium flag (repeatable)")
    ap.add_argument("--web", help="the page's folder (default viewer/web; e.g. an older version, "
                    "from git archive, to compare in the same conditions)")
    args = ap.parse_args()
    EXTRA_FLAGS.extend(args.chromium_flag)
    if args.web:
        Files.web = os.path.abspath(args.web)
    size = [int(v) for v in args.window.split("x")]
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Files)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    port = server.server_address[1]
    counts = [int(n) for n in args.robots.split(",") if n]
    print(f"page fps in headless Chromium (SwiftShader), window {args.window}, {args.seconds:g} s per row, "
          f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}, page {os.path.relpath(Files.web, ROOT)}"
          + (f", flags {' '.join(EXTRA_FLAGS)}" if EXTRA_FLAGS else ""))
    print("(frames per second and draw ms: wall clock; cpu/frame, cpu/draw: ms of CPU the browser spent per frame)")
    print(f"{'robots':>6} {'canvas':>9} {'calls':>6} {'fed/s':>6} {'drawn/s':>8} {'of fed':>7} {'max fps':>8} "
          f"{'draw ms':>8} {'draw fps':>9} {'vs 0 robots':>12} {'cpu/frame':>10} {'cpu/draw':>9} {'vs 0 robots':>12}")
    floor = cpu_floor = None
    for n in counts:
        fed = measure(port, n, args.seconds, False, size)
        top = measure(port, n, args.seconds, True, size)
        draw_ms = min(fed["ms"], top["ms"])
        cpu_draw = min(fed["cpu_draw_ms"], top["cpu_draw_ms"])
        if floor is None:
            floor, cpu_floor = draw_ms, cpu_draw
        print(f"{n:>6} {fed['canvas'][0]:>4}x{fed['canvas'][1]:<4} {fed['calls']:>6} {fed['fed']:>6.1f} {fed['updates']:>8.1f} "
              f"{100 * fed['updates'] / max(fed['fed'], 1e-9):>6.0f}% {top['fps']:>8.1f} {draw_ms:>8.1f} "
              f"{1000 / draw_ms:>9.1f} {draw_ms / floor:>11.2f}x {fed['cpu_frame_ms']:>10.1f} {cpu_draw:>9.1f} "
              f"{cpu_draw / cpu_floor:>11.2f}x")
        sys.stdout.flush()
    if args.render:
        sizes = [[int(v) for v in text.split("x")] for text in args.render.split(",")]
        render_table(port, sizes, [int(n) for n in args.render_robots.split(",")], args.frames)
    print(f"load {os.getloadavg()[0]:.1f} at the end")
    server.shutdown()


if __name__ == "__main__":
    main()
