# SPDX-License-Identifier: MIT
"""Competing experts over real DDS (sim, agent and logger as processes, Cyclone DDS, Bullet).

Learning: the agent runs Sox and the experts on the TwoWheeled; the recorded internals show one
competition per step from the learning start (the winner's win count grows by one, the winner is the
expert of the lowest penalised error). Replay: a state trained by lpz_guided_runner (the same core in a
plain loop) is loaded with {play: k} for its fastest straight expert; over DDS the internals stay as
stored (nothing learns) and the robot drives as that primitive does."""

import math
import os
import subprocess
import unittest

from lpztest import BUILD_DIR, DOMAIN, ProcessTest, SOURCE_DIR, frames, table

RUNNER = os.path.join(BUILD_DIR, "controller_agent", "lpz_guided_runner")
CONFIG = os.path.join(SOURCE_DIR, "configs", "guided", "twowheeled_experts.yaml")


def internals(db, name):
    return table(db, "internals", name)


def state_vector(path, name):
    with open(path) as f:
        lines = f.read().splitlines()
    i = next(i for i, l in enumerate(lines) if l.split()[:2] == ["vector", name])
    return [float(v) for v in lines[i + 1].split()]


class ExpertsOverDds(ProcessTest):
    def agent_config(self, steps, controller):
        cfg = self.config(steps=steps, domain=DOMAIN)
        cfg["sim"]["robots"] = [{"id": "nimm2", "kind": "TwoWheeled"}]
        cfg["sim"]["pose_interval"] = 1
        agent = cfg["agents"][0]
        agent["robot"] = "nimm2"
        agent["controller"] = controller
        return cfg, agent["id"]

    def test_one_competition_per_step_recorded(self):
        cfg, agent = self.agent_config(1500, {"kind": "experts", "params": {"experts": 4, "epsExpert": 0.01}})
        self.run_loop(cfg, "cyclone", "cyclone")
        cols, rows = internals(cfg["logger"]["database"], agent)
        for name in ("error[3]", "penalised[0]", "min_error[0]", "rate[0]", "wins[3]", "winner", "sox.C[1,1]"):
            self.assertIn(name, cols)
        wins = [cols.index(f"wins[{k}]") for k in range(4)]
        pen = [cols.index(f"penalised[{k}]") for k in range(4)]
        winner = cols.index("winner")
        self.assertGreater(len(rows), 1000)
        checked = 0
        for before, after in zip(rows, rows[1:]):
            if sum(before[i] for i in wins) == 0:
                continue
            w = int(after[winner])
            self.assertEqual([after[i] - before[i] for i in wins], [1 if k == w else 0 for k in range(4)])
            self.assertEqual(min(after[i] for i in pen), after[pen[w]])
            checked += 1
        self.assertGreater(checked, 1000)

    def test_a_stored_expert_replayed_drives_and_learns_nothing(self):
        state = os.path.join(self.tmp, "experts.state")
        subprocess.run([RUNNER, CONFIG, "--seed", "1", "--store", state], check=True, capture_output=True)
        wins = state_vector(state, "wins")
        # the kept expert that drives fastest in a straight line when replayed alone (plain loop)
        best, best_speed = None, 0.0
        for k, w in enumerate(wins):
            if w < 0.02 * sum(wins):
                continue
            out = subprocess.run([RUNNER, CONFIG, "--seed", "1", "--state", state, "--set", f"play={k}",
                                  "--steps", "2000"], check=True, capture_output=True, text=True).stdout.split()
            speed, yaw = abs(float(out[8])), abs(float(out[9]))
            if yaw < 0.5 and speed > best_speed:
                best, best_speed = k, speed
        self.assertIsNotNone(best, "no straight-driving primitive was kept")
        self.assertGreater(best_speed, 0.5)

        cfg, agent = self.agent_config(1500, {"kind": "experts", "state": state, "params": {"play": best}})
        self.run_loop(cfg, "cyclone", "cyclone")
        db = cfg["logger"]["database"]
        cols, rows = internals(db, agent)
        stored = state_vector(state, "error") + state_vector(state, "wins")
        names = [f"error[{k}]" for k in range(len(wins))] + [f"wins[{k}]" for k in range(len(wins))]
        for r in rows:
            self.assertEqual([r[cols.index(n)] for n in names], stored)
        _, times, poses = frames(db, "pose", "nimm2")
        half = len(poses) // 2
        (x0, y0), (x1, y1) = poses[half][0:2], poses[-1][0:2]
        speed = math.hypot(x1 - x0, y1 - y0) / (times[-1] - times[half])
        self.assertGreater(speed, 0.5 * best_speed, "the replayed primitive does not drive the robot")


if __name__ == "__main__":
    unittest.main()
