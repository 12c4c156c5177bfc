# SPDX-License-Identifier: MIT
"""robot_bridge as a process: the board firmware in ecb_emu (real time, on a pty), robot_bridge on DDS,
a Sox controller_agent and logger_service, all over real DDS on loopback. The emulator's status file
says what the firmware outputs (servo pulse widths); bridge_probe prints what DDS carries (robot
descriptions, drive and node status); the logger's database holds the frames and the bridge's events."""

import copy
import os
import pty
import re
import signal
import sqlite3
import time
import unittest

import yaml

from lpztest import AGENT, BUILD_DIR, DOMAIN, LOGGER, SOURCE_DIR, ProcessTest, frames

BRIDGE = os.path.join(BUILD_DIR, "robot_bridge", "robot_bridge")
PROBE = os.path.join(BUILD_DIR, "robot_bridge", "bridge_probe")
EMU = os.path.join(BUILD_DIR, "robot_bridge", "ecb_emu")
FIRMWARE = os.path.join(BUILD_DIR, "robot_bridge", "firmware", "firmware.elf")

ROBOT = "stamper0"


def read_pulses(status_path):
    """The servo pulses in the emulator's status file, or None before the firmware runs its PWM on every
    channel (the emulator reports 0 us then, which is no pulse, not a driven one)."""
    try:
        with open(status_path) as f:
            status = dict(item.split("=", 1) for item in f.read().split() if "=" in item)
    except FileNotFoundError:
        return None
    if not status.get("pulse_us") or any(on != "1" for on in status.get("pwm_on", "").split(",")):
        return None
    return [float(v) for v in status["pulse_us"].split(",")]


def neutral(pulses):
    """Servo pulses of motor value 0 (1500 us; Timer1 resolves it as 1500.1 us). The next byte is 1503.9 us."""
    return pulses is not None and all(abs(p - 1500.0) < 2.0 for p in pulses)


def stamper_config():
    with open(os.path.join(SOURCE_DIR, "configs", "stamper_real.yaml")) as f:
        return yaml.safe_load(f)


def wait_for(predicate, timeout, what, interval=0.02):
    """Polls until predicate() returns something true; returns it, or fails naming `what`."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(interval)


def counters(text):
    """{'cycles_ok': 12, ...} from a 'link' event or a node status detail."""
    return {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)", text)}


class Bridge(ProcessTest):
    # ---- processes -------------------------------------------------------------------------------
    def setUp(self):
        super().setUp()
        self.link = os.path.join(self.tmp, "robot0")
        self.status_path = os.path.join(self.tmp, "emu.status")
        self.db = os.path.join(self.tmp, "run.sqlite")
        self.emulator = None
        self.emulator_runs = 0

    def config(self, cycle=0.02, steps=0, **bridge):
        cfg = copy.deepcopy(stamper_config())
        cfg["experiment"]["domain"] = DOMAIN
        cfg["experiment"]["steps"] = steps
        cfg["bridge"].update({"device": self.link, "cycle": cycle}, **bridge)
        cfg["logger"]["database"] = self.db
        return self.write_config(cfg)

    @staticmethod
    def load_config(path):
        with open(path) as f:
            return yaml.safe_load(f)

    def start_emulator(self, *extra):
        """ecb_emu in real time on our pty link; waits for the link and the first status."""
        if os.path.exists(self.status_path):
            os.remove(self.status_path)
        self.emulator_runs += 1
        self.emulator = self.start(f"emu{self.emulator_runs}", [
            EMU, "--firmware", FIRMWARE, "--pty-link", self.link, "--status-file", self.status_path,
            "--status-interval-ms", "10", *extra])
        wait_for(lambda: os.path.exists(self.link) and os.path.exists(self.status_path), 10, "the emulator's pty")
        return self.emulator

    def stop_emulator(self):
        self.emulator.kill(signal.SIGTERM)
        wait_for(lambda: not os.path.exists(self.link), 5, "the pty link to go away")

    def emu_status(self):
        try:
            with open(self.status_path) as f:
                line = f.read().strip()
        except FileNotFoundError:
            return {}
        return dict(item.split("=", 1) for item in line.split() if "=" in item)

    def pulses(self):
        return read_pulses(self.status_path)

    def start_bridge(self, path, dds="cyclone", name="bridge", *extra):
        return self.start(name, [BRIDGE, "--config", path, "--dds", dds, *extra])

    def start_agent(self, path, dds="cyclone", name="agent"):
        return self.start(name, [AGENT, "--config", path, "--agent", "sox0", "--dds", dds])

    def start_logger(self, path, dds="cyclone"):
        return self.start("logger", [LOGGER, "--config", path, "--dds", dds, "--follow"])

    def start_probe(self, dds="cyclone", duration=60):
        return self.start("probe", [PROBE, "--domain", str(DOMAIN), "--dds", dds, "--duration", str(duration)])

    def stop(self, proc, what):
        """SIGTERM and expect a clean exit."""
        proc.kill(signal.SIGTERM)
        code = proc.proc.returncode
        self.assertIn(code, (0, 5) if what == "logger" else (0,), f"{what} exited with {code}:\n{proc.output()[-3000:]}")

    # ---- what the probe saw ---------------------------------------------------------------------
    @staticmethod
    def probe_lines(probe, kind):
        """The probe's lines of one kind as dicts; the free text at the end (message=, detail=) may hold spaces."""
        text_key = {"drive": "message", "node": "detail"}.get(kind)
        out = []
        for line in probe.output().splitlines():
            if not line.startswith(kind + " "):
                continue
            head, text = line, ""
            if text_key and f" {text_key}=" in line:
                head, text = line.split(f" {text_key}=", 1)
            fields = dict(re.findall(r"(\w+)=(\S*)", head))
            if text_key:
                fields[text_key] = text
            out.append(fields)
        return out

    def bridge_step(self, probe):
        steps = [int(n["step"]) for n in self.probe_lines(probe, "node") if n["id"] == "bridge0"]
        return steps[-1] if steps else -1

    def drive(self, probe):
        states = [d for d in self.probe_lines(probe, "drive") if d["robot"] == ROBOT]
        return states[-1] if states else None

    def descriptions(self, probe):
        return [d for d in self.probe_lines(probe, "robot") if d["id"] == ROBOT]

    # ---- the database ------------------------------------------------------------------------------
    def events(self, kind=None):
        con = sqlite3.connect(self.db)
        try:
            rows = con.execute("select source, step, sim_time, kind, text from events order by id").fetchall()
        finally:
            con.close()
        return [r for r in rows if kind is None or r[3] == kind]

    # ---- tests ---------------------------------------------------------------------------------------
    def test_loop(self):
        """400 cycles of 20 ms: the bridge (Fast DDS) and Sox (Cyclone DDS) close the loop through the firmware."""
        self.start_emulator()
        path = self.config(cycle=0.02, steps=400)
        logger = self.start_logger(path)
        probe = self.start_probe()
        bridge = self.start_bridge(path, dds="fastdds")
        wait_for(lambda: self.bridge_step(probe) >= 50, 15, "50 steps without an agent")
        agent = self.start_agent(path)
        self.assertEqual(bridge.wait(40), 0, bridge.output()[-3000:])
        self.assertIn("done: 400 steps", bridge.output())
        self.stop(agent, "agent")
        self.stop(logger, "logger")

        described = self.descriptions(probe)
        self.assertTrue(described, probe.output()[-2000:])
        d = described[-1]
        self.assertEqual((d["kind"], d["sim"], d["world"], d["lockstep"]), ("RockingStamper", "bridge0", "real", "0"))
        self.assertEqual((d["motors"], d["sensors"]), ("servo_x,servo_y", "ir_left,ir_right"), "names from DIMENSION")
        self.assertEqual(float(d["step_size"]), 0.02)

        steps, times, x = frames(self.db, "sensors", ROBOT)
        m_steps, _, y = frames(self.db, "motors", ROBOT)
        self.assertEqual(steps, list(range(400)), "one sensor frame per cycle, none lost")
        rate = 399 / (times[-1] - times[0])
        self.assertGreater(rate, 40, "paced near 50 Hz")
        self.assertLess(rate, 51, "paced near 50 Hz, not faster")
        self.assertGreater(len(m_steps), 250, "Sox answered most frames")
        # Before the agent drives, the motors are zero: the pole rests and the IR sensors read constant values.
        first = m_steps[0]
        self.assertGreaterEqual(first, 50, "the agent attached after 50 steps")
        self.assertEqual(len({tuple(r) for r in x[:first]}), 1, "sensors constant while the motors are zero")
        # Driven: the motors move, so do the sensors, and the sensors follow the motors a few cycles later
        # (servo 0 pitches the front down: both IR values rise; servo 1 rolls: right minus left rises).
        self.assertGreater(max(abs(v) for row in y for v in row), 0.1, "Sox moves the servos")
        driven = x[first + 20:]
        self.assertGreater(max(r[0] for r in driven) - min(r[0] for r in driven), 0.02, "sensors vary while driven")
        sensor = dict(zip(steps, x))
        motor = dict(zip(m_steps, y))

        def best_correlation(motor_value, sensor_value):
            results = []
            for lag in range(1, 25):
                ks = [k for k in m_steps if k + lag in sensor]
                results.append(self.correlation([motor_value(motor[k]) for k in ks],
                                                [sensor_value(sensor[k + lag]) for k in ks]))
            return max(results)

        self.assertGreater(best_correlation(lambda m: m[0], lambda s: s[0] + s[1]), 0.3, "IR sum follows servo 0")
        self.assertGreater(best_correlation(lambda m: m[1], lambda s: s[1] - s[0]), 0.3, "IR difference follows servo 1")

        links = self.events("link")
        self.assertTrue(links, "link counters are published as events and logged")
        self.assertGreater(counters(links[-1][4])["cycles_ok"], 390)
        self.assertTrue(any("sox0 drives stamper0" in e[4] for e in self.events("attach")))

    @staticmethod
    def correlation(a, b):
        n = len(a)
        ma, mb = sum(a) / n, sum(b) / n
        va = sum((v - ma) ** 2 for v in a)
        vb = sum((v - mb) ** 2 for v in b)
        if va == 0 or vb == 0:
            return 0.0
        return sum((p - ma) * (q - mb) for p, q in zip(a, b)) / (va * vb) ** 0.5

    def test_garbage(self):
        """Bit flips and garbage both ways: counted in the published counters, and the loop goes on."""
        self.start_emulator("--flip-to-host", "61", "--garbage-to-host", "53",
                            "--flip-to-board", "67", "--garbage-to-board", "59")
        path = self.config(cycle=0.02, steps=300)
        logger = self.start_logger(path)
        probe = self.start_probe()
        bridge = self.start_bridge(path)
        agent = self.start_agent(path)
        self.assertEqual(bridge.wait(40), 0, bridge.output()[-3000:])
        self.stop(agent, "agent")
        self.stop(logger, "logger")

        emu = self.emu_status()
        self.assertGreater(int(emu["flips_to_host"]) + int(emu["garbage_to_host"]), 20, "noise was injected")
        c = counters(self.events("link")[-1][4])
        self.assertGreater(c["bytes_dropped"], 0)
        self.assertGreater(c["checksum_errors"] + c["truncated_frames"] + c["oversized_frames"], 5)
        self.assertGreater(c["timeouts"], 0, "requests the board dropped were retried")
        self.assertEqual(c["cycles_ok"], 300)
        details = [n["detail"] for n in self.probe_lines(probe, "node") if n["id"] == "bridge0" and n["detail"]]
        self.assertTrue(details and counters(details[-1]).get("checksum_errors", 0) > 0,
                        "the node status carries the counters too")
        steps, _, _ = frames(self.db, "sensors", ROBOT)
        m_steps, _, _ = frames(self.db, "motors", ROBOT)
        self.assertEqual(steps, list(range(300)))
        self.assertGreater(max(m_steps), 280, "the agent still answers at the end")

    def test_replug(self):
        """The pty disappears (emulator stopped) and comes back: the bridge reopens it and steps continue."""
        self.start_emulator()
        path = self.config(cycle=0.02)
        logger = self.start_logger(path)
        probe = self.start_probe()
        bridge = self.start_bridge(path)
        agent = self.start_agent(path)
        wait_for(lambda: self.drive(probe) and self.drive(probe)["state"] == "driven", 15, "the agent to attach")
        wait_for(lambda: self.bridge_step(probe) > 100, 10, "100 steps")
        self.stop_emulator()
        time.sleep(0.5)
        before = self.bridge_step(probe)
        time.sleep(1.0)
        self.assertLessEqual(self.bridge_step(probe) - before, 0, "no steps while the device is gone")
        self.start_emulator()
        wait_for(lambda: self.bridge_step(probe) > before + 100, 15, "100 steps after the device came back")
        self.stop(bridge, "bridge")
        self.stop(agent, "agent")
        self.stop(logger, "logger")

        self.assertTrue(self.events("link_down") and self.events("link_up"), "both transitions are events")
        c = counters(self.events("link")[-1][4])
        self.assertGreaterEqual(c["disconnects"], 1)
        self.assertGreaterEqual(c["reopens"], 1)
        self.assertGreaterEqual(c["handshakes"], 2)
        steps, times, _ = frames(self.db, "sensors", ROBOT)
        self.assertEqual(steps, list(range(len(steps))), "steps go on where they stopped")
        gaps = [(steps[i], times[i + 1] - times[i]) for i in range(len(steps) - 1) if times[i + 1] - times[i] > 1.0]
        self.assertEqual(len(gaps), 1, "one pause: the time the device was gone")
        m_steps, _, _ = frames(self.db, "motors", ROBOT)
        self.assertGreater(max(m_steps), gaps[0][0] + 50, "the agent drives again after the reconnect")
        self.assertEqual(self.drive(probe)["agent"], "sox0", "the agent stays attached through the outage")

    def test_agent_killed(self):
        """SIGKILL the agent: the firmware gets neutral servos within the bound; a new agent drives again."""
        self.start_emulator()
        path = self.config(cycle=0.02, motor_timeout=0.5)
        logger = self.start_logger(path)
        probe = self.start_probe()
        bridge = self.start_bridge(path)
        agent = self.start_agent(path)
        wait_for(lambda: self.drive(probe) and self.drive(probe)["state"] == "driven", 15, "the agent to attach")
        wait_for(lambda: self.pulses() and not neutral(self.pulses()), 10, "servo pulses away from neutral")
        time.sleep(0.5)
        self.assertFalse(neutral(self.pulses()), "the agent drives the servos")
        agent.kill()  # SIGKILL: no detach, no last words
        killed = time.monotonic()
        wait_for(lambda: neutral(self.pulses()), 2.0, "neutral servo pulses", interval=0.005)
        latency = time.monotonic() - killed
        self.assertLess(latency, 1.0, f"neutral after {latency:.3f} s")
        for _ in range(50):  # and they stay neutral: no stale motors
            self.assertTrue(neutral(self.pulses()), self.pulses())
            time.sleep(0.01)
        # Freed as "lost", not "free": the dead agent's last answers may never reach the logger.
        wait_for(lambda: self.drive(probe)["state"] == "lost", 3, "the robot of a dead agent to be freed")
        self.assertIn("no liveliness within the lease", self.drive(probe)["message"])

        agent2 = self.start_agent(path, name="agent2")
        wait_for(lambda: self.drive(probe)["state"] == "driven", 15, "the new agent to attach")
        wait_for(lambda: self.pulses() and not neutral(self.pulses()), 10, "the servos to move again (MOTOR_START)")
        self.stop(bridge, "bridge")
        self.assertTrue(neutral(self.pulses()), "MOTOR_STOP when the bridge ends")
        self.stop(agent2, "agent")
        # The steps from the killed agent's last frame until its death was noticed are named, not lost:
        # the logger exits 0, for its motors and for its internals (agent2 records under the same id).
        logger.kill(signal.SIGTERM)
        self.assertEqual(logger.proc.returncode, 0, logger.output()[-3000:])
        self.assertIn("none missing", logger.output())
        self.assertRegex(logger.output(), rf"motors {ROBOT}: .*died with the agent that drove it")
        self.assertRegex(logger.output(), r"internals sox0: .*died with the agent that drove it")
        self.assertTrue(self.events("motor_stop"), "the stop is an event in the log")
        died = self.events("driver_died")
        self.assertEqual([(e[0], e[4]) for e in died], [(ROBOT, "sox0")], "the logger recorded the driver's death")
        print(f"\nneutral servos {latency * 1000:.0f} ms after SIGKILL of the agent")

    def test_dimensions(self):
        """The board comes back with 1 motor and 4 sensors: the description follows, the old driver is let
        go, and a new agent drives the new board."""
        self.start_emulator()
        path = self.config(cycle=0.02)
        logger = self.start_logger(path)  # the agent waits for it to read its motors
        probe = self.start_probe()
        bridge = self.start_bridge(path)
        agent = self.start_agent(path)
        wait_for(lambda: self.drive(probe) and self.drive(probe)["state"] == "driven", 15, "the agent to attach")
        wait_for(lambda: self.pulses() and not neutral(self.pulses()), 10, "the agent to drive the servos")
        self.assertEqual(self.descriptions(probe)[-1]["sensors"], "ir_left,ir_right")
        self.stop_emulator()
        self.start_emulator("--motors", "1", "--sensors", "4")
        d = wait_for(lambda: [x for x in self.descriptions(probe) if x["motors"] == "servo_x"], 10,
                     "the new description")[-1]
        self.assertEqual(d["sensors"], "ir_left,ir_right,adc2,adc3")
        wait_for(lambda: any(x["state"] == "free" and "now has 1 motors and 4 sensors" in x["message"]
                             for x in self.probe_lines(probe, "drive")), 5, "the old driver to be let go")
        # The old agent is sized for the old board: whether it stops or asks again, it goes now.
        self.stop(agent, "agent")
        wait_for(lambda: self.drive(probe)["state"] == "free", 5, "the robot to be free")

        agent2 = self.start_agent(path, name="agent2")
        wait_for(lambda: self.drive(probe)["state"] == "driven", 15, "the new agent to attach")
        wait_for(lambda: self.pulses() and not neutral(self.pulses()[:1]), 10, "servo 0 driven on the new board")
        self.stop(bridge, "bridge")
        self.stop(agent2, "agent")
        self.stop(logger, "logger")

    def test_attach_rules(self):
        """sim_server's rules on the bridge: another agent is refused, take-over replaces the driver."""
        self.start_emulator()
        path = self.config(cycle=0.02)
        logger = self.start_logger(path)
        probe = self.start_probe()
        bridge = self.start_bridge(path)
        agent = self.start_agent(path)
        wait_for(lambda: self.drive(probe) and self.drive(probe)["agent"] == "sox0", 15, "sox0 to attach")
        other = ["--domain", str(DOMAIN), "--dds", "cyclone", "--robot", ROBOT, "--controller", "sox", "--id", "sox9",
                 "--attach-timeout", "10"]
        refused = self.start("refused", [AGENT, *other])
        self.assertEqual(refused.wait(20), 3, refused.output())
        self.assertIn("refused agent sox9: robot stamper0 is driven by sox0", refused.output())
        # Another id: the refusal of sox9 stays the robot's last drive status (transient local), and
        # controller_agent takes any refusal naming it as final, even when it asks to take over.
        other[other.index("sox9")] = "sox8"
        taker = self.start("taker", [AGENT, *other, "--take-over"])
        wait_for(lambda: self.drive(probe)["agent"] == "sox8", 15, "sox8 to take over")
        self.assertIn("took stamper0 over from sox0", self.drive(probe)["message"])
        self.assertEqual(agent.wait(10), 0, "the replaced agent stops")
        self.assertIn("taken over by sox8", agent.output())
        time.sleep(1.0)
        self.assertEqual(self.drive(probe)["agent"], "sox8", "the new driver keeps the robot")
        wait_for(lambda: self.pulses() and not neutral(self.pulses()), 10, "sox8 to move the servos")
        self.stop(bridge, "bridge")
        self.stop(taker, "agent")
        self.stop(logger, "logger")
        self.assertTrue(self.events("attach_refused"))

    def test_bad_input(self):
        """Clear messages and exit codes: 2 for configuration errors, 3 when the board cannot be reached."""
        path = self.config()
        cases = [
            (["--baud", "12345"], 2, "unsupported baud rate 12345"),
            (["--cycle", "-1"], 2, "bridge.cycle"),
            (["--device", os.path.join(self.tmp, "nothing")], 3, "cannot open the board's serial device"),
        ]
        for argv, code, text in cases:
            p = self.start("bad", [BRIDGE, "--config", path, "--connect-timeout", "0.3", *argv])
            self.assertEqual(p.wait(20), code, p.output())
            self.assertIn(text, p.output())

        cfg = self.load_config(path)
        cfg["bridge"]["cylce"] = 0.02
        typo = self.write_config(cfg, "typo.yaml")
        p = self.start("typo", [BRIDGE, "--config", typo])
        self.assertEqual(p.wait(20), 2, p.output())
        self.assertIn("cylce", p.output())

        # A pty nobody answers on: the board is silent.
        master, slave = pty.openpty()
        try:
            cfg = self.load_config(path)
            cfg["bridge"].update({"device": os.ttyname(slave), "handshake_timeout": 0.5, "connect_timeout": 0.5})
            silent = self.write_config(cfg, "silent.yaml")
            p = self.start("silent", [BRIDGE, "--config", silent])
            self.assertEqual(p.wait(20), 3, p.output())
            self.assertIn("did not answer RESET with DIMENSION", p.output())
        finally:
            os.close(master)
            os.close(slave)


if __name__ == "__main__":
    unittest.main()
