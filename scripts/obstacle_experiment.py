#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Obstacle avoidance with Q-learning over primitives, over several seeds, without DDS (lpz_guided_runner).

FourWheeled with six IR sensors in the walled arena with obstacles, two sets of primitives:
  manoeuvres  configs/guided/fourwheeled_qprimitives.yaml: a stored Sox (trained to drive forward,
              frozen) and four fixed manoeuvres (forward, back off, turn left, turn right)
  experts     configs/guided/fourwheeled_qexperts.yaml: the six experts of a competing-experts
              controller that ran 10 min in the arena, each replayed alone (play = k)
Variants, the same seeds, the same time measured:
  Q-learning  the file as it is: Q-learning chooses a primitive every 0.1 s; it learns for --learn
              seconds, then drives greedily (exploration 0, still learning) while measured
  random      the same primitives chosen at random (exploration 1, no learning)
  Sox         plain homeokinesis: the agent's controller replaced by a Sox from scratch, no reward

Measured for --measure seconds after the learning time: collisions per minute (contacts of the
robot's bodies with a wall or obstacle, counted by Bullet, that begin after at least 0.5 s without
one), the share of time in contact, the forward speed (m/s along the body's axis, signed) and the
travel speed (m/s per 5 s window).

  python3 scripts/obstacle_experiment.py --build build --seeds 1-8 --plot docs/figures/obstacle_qprimitives.png
  python3 scripts/obstacle_experiment.py --make-primitives     # re-trains the stored primitives
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIGS = {"manoeuvres": "configs/guided/fourwheeled_qprimitives.yaml",
           "experts": "configs/guided/fourwheeled_qexperts.yaml"}
COLUMNS = ["seed", "travel", "late_travel", "forward", "coordination", "first_moving", "reward", "asymmetry",
           "late_forward", "yaw_rate", "abs_yaw", "motor_freq", "motor_amp", "collisions", "contact"]
SHOWN = ["collisions", "contact", "forward", "travel"]

# (label, primitive set, runner options)
VARIANTS = [
    ("Q-learning, manoeuvres", "manoeuvres", ["--then", "exploration=0"]),
    ("random, manoeuvres", "manoeuvres", ["--set", "exploration=1", "--set", "eps=0"]),
    ("Q-learning, experts", "experts", ["--then", "exploration=0"]),
    ("random, experts", "experts", ["--set", "exploration=1", "--set", "eps=0"]),
    ("Sox", "manoeuvres", ["--controller", "{kind: sox}", "--without", "reward"]),
]

# The stored primitives: a Sox that learned to drive forward (rewarded for forward speed) on flat
# ground, and a competing-experts controller that ran 10 min in the arena of the configs.
TRAINING = {
    "nimm4_sox_forward.ctrl": (3, 10000, """experiment: {name: primitive_training, seed: 3, steps: 10000, domain: 0}
sim:
  step_size: 0.01
  control_interval: 1
  robots:
    - {id: nimm4, kind: FourWheeled}
agents:
  - id: p0
    robot: nimm4
    controller: {kind: sox}
    reward: {kind: forward_speed, axis: x, scale: 2}
    wiring: {kind: one_to_one, noise: colored, strength: 0.05, tau: 0.1}
"""),
    "nimm4_experts.ctrl": (3, 60000, None),  # the arena of the configs, below
}


def seeds_from(text):
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(s) for s in text.split(",")]


def run(runner, config, seed, extra, steps, measure_from, trace=None):
    cmd = [runner, os.path.join(ROOT, config), "--seed", str(seed), "--steps", str(steps),
           "--measure-from", str(measure_from)] + extra
    if trace:
        cmd += ["--trace", trace, "--trace-every", "10"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.split()
    return dict(zip(COLUMNS, [float(v) for v in out]))


def summary(values):
    if len(values) < 2:
        return f"{values[0]:.3f}"
    return f"{statistics.mean(values):.3f} ± {statistics.stdev(values):.3f}"


def arena_training(controller):
    """The arena of the configs with one agent of the given controller section (YAML flow)."""
    import yaml
    with open(os.path.join(ROOT, CONFIGS["manoeuvres"])) as f:
        cfg = yaml.safe_load(f)
    cfg["experiment"].update({"name": "primitive_training", "domain": 0})
    cfg.pop("logger", None)
    cfg["agents"] = [{"id": "p0", "robot": "nimm4", "controller": yaml.safe_load(controller),
                      "wiring": {"kind": "one_to_one", "noise": "colored", "strength": 0.05, "tau": 0.1}}]
    return yaml.safe_dump(cfg)


def make_primitives(runner):
    for name, (seed, steps, text) in TRAINING.items():
        out = os.path.join(ROOT, "configs/guided/primitives", name)
        if text is None:
            text = arena_training("{kind: experts, params: {experts: 6}}")
        with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
            f.write(text)
        try:
            subprocess.run([runner, f.name, "--seed", str(seed), "--steps", str(steps), "--store", out],
                           check=True, capture_output=True)
        finally:
            os.unlink(f.name)
        print(f"stored: {out}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"), help="build directory")
    ap.add_argument("--seeds", default="1-8", help="e.g. 1-8 or 1,2,5")
    ap.add_argument("--learn", type=float, default=300, help="seconds of learning before the measure")
    ap.add_argument("--measure", type=float, default=300, help="seconds measured")
    ap.add_argument("--plot", default="", help="write a PNG: collisions per minute and time in contact")
    ap.add_argument("--trace-seed", type=int, default=0, help="with --plot: also draw the paths of this seed")
    ap.add_argument("--make-primitives", action="store_true", help="re-train the stored Sox primitive and stop")
    args = ap.parse_args()
    runner = os.path.join(args.build, "controller_agent", "lpz_guided_runner")
    if not os.path.exists(runner):
        sys.exit(f"{runner} not found: build it with the target lpz_guided_runner")
    if args.make_primitives:
        make_primitives(runner)
        return
    steps_per_s = 100  # the config's step size 0.01 s, one physics step per control step
    measure_from = int(args.learn * steps_per_s)
    steps = measure_from + int(args.measure * steps_per_s)
    seeds = seeds_from(args.seeds)
    print(f"\n## obstacle avoidance: seeds {seeds[0]}..{seeds[-1]} ({len(seeds)}), "
          f"{args.learn:g} s learning, {args.measure:g} s measured\n")
    print("| variant | " + " | ".join(SHOWN) + " | " + " ".join(f"s{s}" for s in seeds) + " (collisions) |")
    print("|---" * (len(SHOWN) + 2) + "|")
    results = {}
    for label, primitives, extra in VARIANTS:
        rows = [run(runner, CONFIGS[primitives], s, extra, steps, measure_from) for s in seeds]
        results[label] = rows
        cells = [summary([r[c] for r in rows]) for c in SHOWN]
        per_seed = " ".join(f"{r['collisions']:.1f}" for r in rows)
        print(f"| {label} | " + " | ".join(cells) + f" | {per_seed} |", flush=True)
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        panels = 3 if args.trace_seed else 2
        fig, axes = plt.subplots(1, panels, figsize=(6 * panels, 4.6))
        labels = [v[0] for v in VARIANTS]
        for ax, col, title in ((axes[0], "collisions", "collisions per minute"),
                               (axes[1], "contact", "share of time in contact")):
            data = [[r[col] for r in results[l]] for l in labels]
            ax.boxplot(data)
            ax.set_xticks(range(1, len(labels) + 1), [l.replace(", ", "\n") for l in labels], fontsize=8)
            for i, d in enumerate(data):
                ax.plot([i + 1] * len(d), d, "o", alpha=0.6)
            ax.set_title(f"{title}, {len(seeds)} seeds")
        if args.trace_seed:
            ax = axes[2]
            with tempfile.TemporaryDirectory() as tmp:
                for label, primitives, extra in VARIANTS:
                    if label.startswith("random, experts"):
                        continue
                    path = os.path.join(tmp, "trace.csv")
                    run(runner, CONFIGS[primitives], args.trace_seed, extra, steps, measure_from, trace=path)
                    xs, ys = [], []
                    with open(path) as f:
                        next(f)
                        for line in f:
                            v = line.split(",")
                            if args.learn <= float(v[0]) < args.learn + 60:
                                xs.append(float(v[1]))
                                ys.append(float(v[2]))
                    ax.plot(xs, ys, lw=0.8, label=label)
            ax.add_patch(plt.Rectangle((-2.5, -2.5), 5, 5, fill=False, lw=2))
            ax.add_patch(plt.Rectangle((1.0, 0.9), 0.6, 0.6, color="grey"))
            ax.add_patch(plt.Circle((-1.2, 1.0), 0.25, color="grey"))
            ax.set_aspect("equal")
            ax.set_xlim(-2.7, 2.7)
            ax.set_ylim(-2.7, 2.7)
            ax.legend(loc="lower left", fontsize=7)
            ax.set_title(f"paths of seed {args.trace_seed}, first measured minute")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=100)
        print(f"\nplot: {args.plot}")


if __name__ == "__main__":
    main()
