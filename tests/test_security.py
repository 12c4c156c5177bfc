# SPDX-License-Identifier: MIT
"""DDS Security (docs/security.md): the secured loop in every vendor pairing,
refused agents (unsecured, another CA, no permission for the robot), and a
capture on loopback that must show no plaintext topic names or values.

Every PKI is made fresh in the test's folder by scripts/lpz_pki.sh. The
capture reads loopback with a raw AF_PACKET socket (needs root, no tcpdump);
it listens only and sends nothing. ctest runs each test in its own domain."""

import os
import re
import signal
import socket
import sqlite3
import struct
import subprocess
import sys
import threading
import time
import unittest

import yaml

import test_viewer
from lpztest import AGENT, BUILD_DIR, DOMAIN, LOGGER, SIM, SOURCE_DIR, ProcessTest, frames

PKI = os.path.join(SOURCE_DIR, "scripts", "lpz_pki.sh")


LPZ = os.path.join(BUILD_DIR, "common", "lpz")


def pki(*args):
    r = subprocess.run([PKI, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"lpz_pki.sh {' '.join(args)} failed:\n{r.stdout}{r.stderr}")
    return r.stdout


def make_pki(folder, grants=(("sox0", "sc0"),)):
    """A CA, the default experiment's three identities, and `grants`."""
    pki("init", folder)
    pki("identity", folder, "sim0", "--role", "sim")
    pki("identity", folder, "sox0", "--role", "agent")
    pki("identity", folder, "log0", "--role", "logger")
    for agent, robot in grants:
        pki("grant", folder, agent, robot)
    return folder


def motor_rows(db, robot="sc0"):
    """Motor frames of `robot` the logger recorded (0 if it never saw a writer)."""
    con = sqlite3.connect(db)
    try:
        row = con.execute("select table_name from sources where kind='motors' and name=?", (robot,)).fetchone()
        return 0 if row is None else con.execute(f'select count(*) from "{row[0]}"').fetchone()[0]
    finally:
        con.close()


class SecureTest(ProcessTest):
    def setUp(self):
        super().setUp()
        self.pki = make_pki(os.path.join(self.tmp, "pki"))

    def secure(self, cfg, pki_dir=None):
        cfg["dds"]["security"] = {"enabled": True, "pki_dir": pki_dir or self.pki}
        return cfg


class SecureLoop(SecureTest):
    """1000 lockstep steps, every step answered, with security on."""

    def check_loop(self, sim_dds, agent_dds):
        cfg = self.secure(self.config(steps=1000))
        sim, agent, logger = self.run_loop(cfg, sim_dds, agent_dds, timeout=180)
        self.assertIn("DDS Security on: identity 'sim0'", sim.output(), "each process says whom it presents")
        self.assertIn("DDS Security on: identity 'sox0'", agent.output())
        self.assertIn("DDS Security on: identity 'log0'", logger.output())
        self.assertIn("done: 1000 steps", sim.output())
        self.assertIn("0 motor timeouts", sim.output())
        self.assertIn("none missing", logger.output())
        db = cfg["logger"]["database"]
        s_steps, _, x = frames(db, "sensors", "sc0")
        m_steps, _, y = frames(db, "motors", "sc0")
        self.assertEqual(s_steps, list(range(1000)))
        self.assertEqual(m_steps, list(range(1000)), "every step answered once")
        for k in range(999):  # ShortCircuit: x_{k+1} = y_k, so the answers were applied in lockstep
            self.assertEqual(x[k + 1], y[k], f"step {k}")

    def test_fastdds_fastdds(self):
        self.check_loop("fastdds", "fastdds")

    def test_cyclone_cyclone(self):
        self.check_loop("cyclone", "cyclone")

    def test_fastdds_sim_cyclone_agent(self):
        self.check_loop("fastdds", "cyclone")

    def test_cyclone_sim_fastdds_agent(self):
        self.check_loop("cyclone", "fastdds")


class Refusal(SecureTest):
    """A secured sim (await_agents false, so it runs whether or not anyone
    drives) and a secured logger; a bad agent starts first and tries to drive
    sc0 for the whole run. Zero motor samples may reach the robot."""

    STEPS = 600  # 6 s at real time: ample for an agent that is allowed to attach within 1-2 s

    def run_with_agent(self, sim_dds, agent_dds, agent_security, agent_extra=(), until=None):
        """Runs the scenario for STEPS steps; or, given `until` (a test of the agent's output), with no step
        limit until it holds (60 s at most), then stops the sim with SIGINT: secured discovery across vendors
        can take longer than STEPS on a loaded host, and a good agent must get its chance."""
        cfg = self.secure(self.config(steps=0 if until else self.STEPS))
        cfg["sim"]["await_agents"] = False
        cfg["sim"]["realtime_factor"] = 1
        sim_path = self.write_config(cfg, "sim.yaml")
        agent_cfg = self.config(steps=0 if until else self.STEPS)
        if agent_security is not None:
            agent_cfg["dds"]["security"] = agent_security
        agent_path = self.write_config(agent_cfg, "agent.yaml")
        logger = self.start("logger", [LOGGER, "--config", sim_path, "--dds", sim_dds])
        agent = self.start("agent", [AGENT, "--config", agent_path, "--agent", "sox0", "--dds", agent_dds,
                                     "--attach-timeout", "60" if until else "12", *agent_extra])
        time.sleep(1)  # the agent is looking before the robot appears
        sim = self.start("sim", [SIM, "--config", sim_path, "--dds", sim_dds])
        if until:
            deadline = time.monotonic() + 60
            while not until(agent.output()):
                self.assertLess(time.monotonic(), deadline, f"agent:\n{agent.output()}\nsim:\n{sim.output()[-3000:]}")
                self.assertIsNone(agent.proc.poll(), f"the agent ended:\n{agent.output()}")
                time.sleep(0.1)
            time.sleep(1)  # a second of driving
            os.kill(sim.proc.pid, signal.SIGINT)
        self.assertEqual(sim.wait(60), 0, sim.output()[-3000:])
        self.assertEqual(logger.wait(30), 0, logger.output()[-3000:])
        agent_code = agent.wait(30)
        if not until:
            self.assertIn(f"done: {self.STEPS} steps", sim.output())
        return sim, agent, agent_code, cfg["logger"]["database"]

    def assert_undriven(self, sim, agent, agent_code, db):
        self.assertNotEqual(agent_code, 0, "the refused agent must fail, not pretend to drive")
        self.assertNotIn("driving sc0", agent.output())
        self.assertNotIn("ignoring motors", sim.output(), "no motor frame of anyone reached the sim")
        self.assertNotIn("sox0", sim.output(), "the sim never heard of the agent")
        self.assertEqual(motor_rows(db), 0, "the logger (allowed to read everything) saw no motor frame")

    def test_control_permitted_agent_drives(self):
        # The same scenario with a good agent: it does drive (so the refusals below can fail).
        sim, agent, code, db = self.run_with_agent("cyclone", "fastdds", {"enabled": True, "pki_dir": self.pki},
                                                   until=lambda out: "driving sc0" in out)
        self.assertEqual(code, 0, agent.output())
        self.assertGreater(motor_rows(db), 0)

    def test_unsecured_agent(self):
        sim, agent, code, db = self.run_with_agent("fastdds", "cyclone", None)
        self.assert_undriven(sim, agent, code, db)
        self.assertEqual(code, 3)
        self.assertIn("found no", agent.output())

    def test_agent_from_another_ca(self):
        other = make_pki(os.path.join(self.tmp, "other_ca"))  # same names, same grant, another CA
        sim, agent, code, db = self.run_with_agent("cyclone", "fastdds", {"enabled": True, "pki_dir": other})
        self.assert_undriven(sim, agent, code, db)
        self.assertEqual(code, 3)
        self.assertIn("found no", agent.output())

    def check_no_permission(self, sim_dds, agent_dds):
        pki("revoke", self.pki, "sox0", "sc0")
        pki("grant", self.pki, "sox0", "sc1")  # allowed another robot, not this one
        sim, agent, code, db = self.run_with_agent(sim_dds, agent_dds, {"enabled": True, "pki_dir": self.pki})
        self.assert_undriven(sim, agent, code, db)
        out = agent.output()
        self.assertIn("lpz/robot/sc0/motors", out, "the agent names the topic it may not publish")
        self.assertTrue("security" in out.lower() or "not allowed" in out.lower(), out[-2000:])
        self.assertIn(f"scripts/lpz_pki.sh permissions {self.pki} sox0", out, "and says how to renew its permissions")

    def test_no_permission_fastdds_agent(self):
        self.check_no_permission("cyclone", "fastdds")

    def test_no_permission_cyclone_agent(self):
        self.check_no_permission("fastdds", "cyclone")

    def test_start_timeout_message(self):
        # Lockstep waiting for its agent: the sim gives up with its clear message.
        cfg = self.secure(self.config(steps=100))
        cfg["sim"]["start_timeout"] = 8
        path = self.write_config(cfg, "sim.yaml")
        agent_cfg = self.config(steps=100)
        agent_path = self.write_config(agent_cfg, "agent.yaml")
        agent = self.start("agent", [AGENT, "--config", agent_path, "--agent", "sox0", "--dds", "cyclone",
                                     "--attach-timeout", "10"])
        sim = self.start("sim", [SIM, "--config", path, "--dds", "cyclone"])
        self.assertEqual(sim.wait(40), 3)
        self.assertIn("not started within 8", sim.output())
        self.assertIn("no agent attached to robot sc0", sim.output())
        self.assertEqual(agent.wait(30), 3)


@unittest.skipUnless(os.access(test_viewer.VIEWER, os.X_OK), "the viewer is not built")
class Viewer(SecureTest):
    """The viewer in a secured domain: with an identity (role tool) it shows the robot; without one it
    says what to give it; with an unsecured one it hears nothing."""

    def secured_run(self):
        pki("grant", self.pki, "sox0", "nimm2")
        pki("identity", self.pki, "tool0", "--role", "tool")
        cfg = self.secure(test_viewer.twowheeled_config(self.tmp, steps=0, realtime_factor=2))
        del cfg["logger"]
        path = self.write_config(cfg)
        self.start("agent", [AGENT, "--config", path, "--agent", "sox0"])
        self.start("sim", [SIM, "--config", path])
        return path

    def start_viewer(self, name, *args):
        p = self.start(name, [test_viewer.VIEWER, "--port", "0", *args])
        deadline = time.time() + 30
        while time.time() < deadline:
            found = re.search(r"serving http://127\.0\.0\.1:(\d+)/", p.output())
            if found:
                client = test_viewer.Client(int(found.group(1)))
                self.addCleanup(client.close)
                return p, client
            self.assertIsNone(p.proc.poll(), f"{name} exited:\n{p.output()}")
            time.sleep(0.05)
        raise AssertionError(f"{name} did not start:\n{p.output()}")

    @unittest.skipIf(test_viewer.websocket is None, "python3-websocket is not installed")
    def test_with_an_identity_it_shows_the_robot(self):
        path = self.secured_run()
        viewer, c = self.start_viewer("viewer", "--config", path, "--identity", "tool0")
        robot = c.wait_for(lambda m: m["type"] == "robot" and m["geometry"], timeout=60, what="nimm2's geometry")
        self.assertEqual(robot["description"]["robot_id"], "nimm2")
        # Past step 0: the sim publishes step 0's poses before sox0 attaches, then steps with it.
        frame = c.wait_for(lambda m: m["type"] == "frame" and len(m["bodies"].get("nimm2", [])) == 21
                           and m["step"] > 0, timeout=60, what="a frame past step 0 with nimm2's three bodies")
        self.assertGreater(frame["step"], 0)
        c.wait_for(lambda m: m["type"] == "status" and any(d["robot"] == "nimm2" and d["agent"] == "sox0"
                                                           for d in m["drive"]), timeout=30, what="sox0 drives nimm2")
        self.assertIn("DDS Security on: identity 'tool0'", viewer.output())

        # The same viewer without security hears nothing of the secured domain.
        with open(path) as f:
            unsecured = yaml.safe_load(f)
        del unsecured["dds"]["security"]
        plain_path = self.write_config(unsecured, "plain.yaml")
        plain, p = self.start_viewer("viewer_plain", "--config", plain_path)
        # 5 s: long enough to discover the robot, were it allowed (the secured viewer took less).
        with self.assertRaises(AssertionError, msg="an unsecured viewer sees nothing"):
            p.wait_for(lambda m: m["type"] in ("robot", "frame"), timeout=5, what="a robot or frame")

    def test_without_an_identity_it_says_what_to_give(self):
        path = self.secured_run()
        viewer = self.start("viewer", [test_viewer.VIEWER, "--port", "0", "--config", path])
        self.assertEqual(viewer.wait(30), 2, viewer.output())
        out = viewer.output()
        self.assertIn("DDS Security is on", out)
        self.assertIn("--identity", out)
        self.assertIn(f"scripts/lpz_pki.sh identity {self.pki} NAME --role tool", out)
        # An identity the PKI does not hold is named.
        viewer = self.start("viewer2", [test_viewer.VIEWER, "--port", "0", "--config", path, "--identity", "nobody"])
        self.assertEqual(viewer.wait(30), 2, viewer.output())
        self.assertIn("no identity 'nobody'", viewer.output())

    def test_the_lpz_tool_needs_an_identity_too(self):
        path = self.secured_run()
        plain = subprocess.run([LPZ, "--config", path, "list", "--wait", "1"], capture_output=True, text=True,
                               timeout=30)
        self.assertEqual(plain.returncode, 2, plain.stdout + plain.stderr)
        self.assertIn("the lpz tool has no identity", plain.stderr)
        self.assertIn(f"scripts/lpz_pki.sh identity {self.pki} NAME --role tool", plain.stderr)
        # With a tool identity it sees the secured robot.
        seen = subprocess.run([LPZ, "--config", path, "--identity", "tool0", "list", "--wait", "5"],
                              capture_output=True, text=True, timeout=60)
        self.assertEqual(seen.returncode, 0, seen.stdout + seen.stderr)
        self.assertIn("nimm2", seen.stdout)


class Capture:
    """UDP payloads on loopback to or from the RTPS ports of one domain."""

    def __init__(self, domain):
        base = 7400 + 250 * domain  # RTPS port formula: PB + DG * domain, participant ports above
        self.ports = range(base, base + 250)
        self.payloads = []
        self.sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(0x0003))
        self.sock.bind(("lo", 0))
        self.sock.settimeout(0.2)
        self.running = True
        self.thread = threading.Thread(target=self.loop, daemon=True)
        self.thread.start()

    def loop(self):
        while self.running:
            try:
                pkt = self.sock.recv(65535)
            except socket.timeout:
                continue
            if len(pkt) < 14 + 20 + 8 or pkt[12:14] != b"\x08\x00":
                continue
            ip = pkt[14:]
            ihl = (ip[0] & 0x0F) * 4
            if ip[9] != 17:  # UDP only
                continue
            sport, dport = struct.unpack("!HH", ip[ihl:ihl + 4])
            if sport in self.ports or dport in self.ports:
                self.payloads.append(bytes(ip[ihl + 8:]))

    def stop(self):
        self.running = False
        self.thread.join()
        self.sock.close()
        return self.payloads


@unittest.skipUnless(os.geteuid() == 0, "a raw capture socket needs root")
class NoPlaintext(SecureTest):
    """Capture a whole run on loopback; secured, no topic name or value may show.
    Fast DDS <-> Fast DDS uses shared memory, so the pairings include Cyclone (UDP)."""

    def captured_run(self, sim_dds, agent_dds, secured):
        cfg = self.config(steps=300)
        if secured:
            self.secure(cfg)
        cap = Capture(DOMAIN)
        try:
            self.run_loop(cfg, sim_dds, agent_dds, timeout=120)
        finally:
            packets = cap.stop()
        _, _, x = frames(cfg["logger"]["database"], "sensors", "sc0")
        values = [struct.pack("<d", v) for row in x[1:50] for v in row if v != 0.0]
        return packets, values

    def leaks(self, data, values):
        found = [w for w in (b"lpz/robot", b"lpz/", b"ShortCircuit", b"sox0", b"sim0", b"MotorFrame") if w in data]
        found += [f"value {struct.unpack('<d', v)[0]!r}" for v in values if v in data][:5]
        return found

    def test_control_unsecured_shows_plaintext(self):
        # Without security the same capture does see names and values: the capture works.
        packets, values = self.captured_run("cyclone", "cyclone", secured=False)
        data = b"".join(packets)
        self.assertIn(b"lpz/robot", data)
        self.assertTrue(any(v in data for v in values), "sensor values are on the wire in the clear")

    def check_secured(self, sim_dds, agent_dds):
        packets, values = self.captured_run(sim_dds, agent_dds, secured=True)
        # The authentication handshake carries each participant's certificate
        # and signed permissions document in the clear (DDS Security 9.3.2):
        # names and the topic patterns it may use. Everything else is encrypted.
        # Handshake messages travel on the stateless-message writer (entity id
        # 00.02.01.c3), in fragments when large (Cyclone); find them by that id.
        stateless = b"\x00\x02\x01\xc3"
        # Participant announcements (SPDP, writer 00.01.00.c2) are never
        # encrypted either: they carry the identity token and, from Fast DDS,
        # the participant's name. Node names may show there, nothing else.
        spdp = b"\x00\x01\x00\xc2"
        handshake = [p for p in packets if stateless in p]
        rest = b"".join(p for p in packets if stateless not in p and spdp not in p)
        announcements = b"".join(p for p in packets if spdp in p and stateless not in p)
        self.assertEqual([w for w in (b"lpz/", b"ShortCircuit") if w in announcements], [], "no topic in SPDP")
        self.assertGreater(len(handshake), 0, "the handshake was captured")
        self.assertGreater(len(rest), 100_000, "the run's traffic was captured")
        self.assertIn(b"RTPS", rest, "RTPS headers stay readable")
        self.assertEqual(self.leaks(rest, values), [], "plaintext on the wire outside the handshake")
        self.assertEqual([v for v in values if v in b"".join(handshake)], [], "no sample value in the handshake")

    def test_secured_cyclone(self):
        self.check_secured("cyclone", "cyclone")

    def test_secured_mixed(self):
        self.check_secured("fastdds", "cyclone")


if __name__ == "__main__":
    unittest.main(argv=sys.argv)
