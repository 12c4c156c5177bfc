# SPDX-License-Identifier: MIT
"""Q-learning over primitives over real DDS: a TwoWheeled with its front IR sensors in a small arena, driven by
a qprimitives agent (sim, agent and logger as three processes over Cyclone DDS). From the recording alone:
a new primitive is chosen only every `interval` steps, the recorded state is the bins of the sensors the agent
got at that step, the recorded reward of every step is the sensor reward of that step's sensors, and the motors
are the chosen primitive's. The offline runner (lpz_guided_runner) runs the shipped obstacle configs."""

import os
import subprocess
import unittest

from lpztest import BUILD_DIR, DOMAIN, ProcessTest, SOURCE_DIR, frames, table

INTERVAL = 8
NEAR, PENALTY, TURN = 0.5, 2.0, 0.25
# (left, right) of the four constant primitives
PRIMITIVES = [(0.6, 0.6), (-0.5, -0.5), (-0.5, 0.5), (0.5, -0.5)]
THRESHOLDS = [0.2, 0.6]


def internals(db, name):
    return table(db, "internals", name)


def state_of(ir_left, ir_right):
    def bin_of(v):
        return sum(1 for t in THRESHOLDS if abs(v) >= t)
    return bin_of(ir_left) + 3 * bin_of(ir_right)


def sensor_reward(x):
    proximity = max(abs(x[2]), abs(x[3]))
    if proximity > NEAR:
        return -PENALTY
    return (x[0] + x[1]) / 2 - TURN * abs(x[0] - x[1]) / 2


class QPrimitivesOverDds(ProcessTest):
    def test_choices_states_rewards_and_motors_agree_with_the_recording(self):
        cfg = self.config(steps=1500, domain=DOMAIN)
        cfg["sim"].pop("robots", None)
        cfg["sim"]["worlds"] = [{
            "name": "box",
            "arena": {"shape": "rectangle", "size": [3, 3], "wall_height": 1.0},
            "robots": [{"id": "nimm2", "kind": "TwoWheeled", "ir_front": True}],
        }]
        primitives = [{"kind": "constant",
                       "params": {"per_motor": 1, "value[0]": left, "value[1]": right}} for left, right in PRIMITIVES]
        agent = cfg["agents"][0]
        agent["robot"] = "nimm2"
        agent["controller"] = {
            "kind": "qprimitives",
            "params": {"interval": INTERVAL, "exploration": 0.3, "blend": 0, "near": NEAR, "penalty": PENALTY,
                       "turn": TURN},
            "primitives": primitives,
            "q_state": {"sensors": [2, 3], "thresholds": THRESHOLDS},
            "q_reward": {"speed": [0, 1], "proximity": [2, 3]},
        }
        agent["wiring"] = {"kind": "one_to_one", "noise": "none"}
        db = cfg["logger"]["database"]
        self.run_loop(cfg, "cyclone", "cyclone")  # fails unless all three exit 0

        cols, rows = internals(db, agent["id"])
        self.assertEqual(cols[2:6], ["state", "action", "reward", "interval_reward"])
        self.assertIn("Q[8,3]", cols, "9 states x 4 primitives")
        sensor_steps, _, sensors = frames(db, "sensors", "nimm2")
        motor_steps, _, motors = frames(db, "motors", "nimm2")
        x_at = dict(zip(sensor_steps, sensors))
        y_at = dict(zip(motor_steps, motors))
        steps = [r[cols.index("step")] for r in rows]
        self.assertGreater(len(steps), 1400)
        first = steps[0]
        actions = [int(r[cols.index("action")]) for r in rows]
        changes = [s for s, a, b in zip(steps[1:], actions, actions[1:]) if a != b]
        self.assertGreater(len(changes), 20, "exploration 0.3 switches primitives")
        for s in changes:
            self.assertEqual((s - first) % INTERVAL, 0, f"a choice between the intervals, step {s}")
        near_seen = 0
        for s, r in zip(steps, rows):
            x = x_at[s]
            a = int(r[cols.index("action")])
            self.assertEqual(list(y_at[s]), list(PRIMITIVES[a]), f"motors of primitive {a} at step {s}")
            if s > first:
                self.assertAlmostEqual(r[cols.index("reward")], sensor_reward(x), places=12, msg=f"step {s}")
            if (s - first) % INTERVAL == 0:
                self.assertEqual(int(r[cols.index("state")]), state_of(x[2], x[3]), f"step {s}")
            near_seen += max(abs(x[2]), abs(x[3])) > NEAR
        self.assertGreater(near_seen, 0, "the robot never came near a wall: the test saw no penalty")
        q = [r[cols.index("Q[0,0]"):] for r in rows]
        self.assertNotEqual(q[0], q[-1], "the table learned")


class OfflineRunner(unittest.TestCase):
    RUNNER = os.path.join(BUILD_DIR, "controller_agent", "lpz_guided_runner")

    def test_runs_the_obstacle_configs_deterministically(self):
        for name in ("fourwheeled_qprimitives.yaml", "fourwheeled_qexperts.yaml"):
            with self.subTest(config=name):
                cmd = [self.RUNNER, os.path.join(SOURCE_DIR, "configs", "guided", name), "--seed", "2",
                       "--steps", "3000", "--measure-from", "1000", "--then", "exploration=0"]
                a = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
                self.assertEqual(a.returncode, 0, a.stderr)
                fields = a.stdout.split()
                self.assertEqual(len(fields), 15, a.stdout)
                collisions, contact = float(fields[13]), float(fields[14])
                self.assertGreaterEqual(collisions, 0)
                self.assertTrue(0 <= contact <= 1, contact)
                b = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
                self.assertEqual(a.stdout, b.stdout, "same seed, same run")

    def test_a_missing_primitive_file_names_its_line(self):
        bad = os.path.join(self.tmp_dir(), "bad.yaml")
        with open(os.path.join(SOURCE_DIR, "configs", "guided", "fourwheeled_qprimitives.yaml")) as f:
            text = f.read().replace("primitives/nimm4_sox_forward.ctrl", "primitives/missing.ctrl")
        with open(bad, "w") as f:
            f.write(text)
        r = subprocess.run([self.RUNNER, bad, "--steps", "10"], capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 2)
        line = next(i + 1 for i, l in enumerate(text.splitlines()) if "missing.ctrl" in l)
        self.assertIn(f"bad.yaml:{line}: agents[0].controller.primitives[0].state: file not found", r.stderr)

    def tmp_dir(self):
        import tempfile
        d = tempfile.mkdtemp(prefix="lpz_qprim_")
        self.addCleanup(lambda: __import__("shutil").rmtree(d, ignore_errors=True))
        return d


if __name__ == "__main__":
    unittest.main()
