# Obstacle avoidance by Q-learning over primitives: FourWheeled (Nimm4) with its six IR sensors in
# the demo's walled arena with obstacles. Every 0.1 s the agent puts the IR readings into bins,
# chooses one of its primitives by Q-learning and drives with it; the reward is the forward speed
# (from the pose) and -5 while an IR sensor reads closer than 0.6. The primitives: a stored Sox
# (trained to drive forward on flat ground, frozen) and four fixed manoeuvres.
# docs/controllers.md, "Q-learning over primitives"; scripts/obstacle_experiment.py measures it.
experiment:
  name: fourwheeled_qprimitives
  seed: 1
  steps: 60000           # 10 min of sim time at 100 Hz
  domain: 88

dds:
  vendor: cyclone
  network: local

sim:
  id: sim0
  mode: lockstep
  step_size: 0.01
  control_interval: 1
  realtime_factor: 0
  pose_interval: 1       # the reward's forward speed comes with every step
  worlds:
    - name: arena
      arena: {shape: rectangle, size: [5, 5], wall_height: 0.4, material: plastic}
      obstacles:
        - {shape: box, size: [0.6, 0.6, 0.4], position: [1.3, 1.2, 0.2], material: metal}
        - {shape: cylinder, radius: 0.25, length: 0.5, position: [-1.2, 1.0, 0.25]}
        - {shape: sphere, radius: 0.25, position: [1.0, -1.3, 0.25], mass: 0.5, material: rubber}
      robots:
        - {id: nimm4, kind: FourWheeled, position: [0, 0]}

agents:
  - id: q0
    robot: nimm4
    controller:
      kind: qprimitives
      params: {interval: 10, eps: 0.1, discount: 0.9, exploration: 0.1, eligibility: 4, near: 0.6, penalty: 5}
      # sensors: 0-3 the wheels (front left, front right, rear left, rear right),
      # 4-5 ir_front_left/right (range 2 m), 6-7 ir_left/right, 8-9 ir_back_left/right (1 m)
      primitives:
        - {state: primitives/nimm4_sox_forward.ctrl, params: {epsC: 0, epsA: 0}}   # stored Sox, frozen
        - {kind: constant, params: {value: 0.5}}                                   # forward
        - {kind: constant, params: {value: -0.5}}                                  # back off
        - {kind: constant, params: {per_motor: 1, "value[0]": -0.5, "value[1]": 0.5, "value[2]": -0.5, "value[3]": 0.5}}  # turn left
        - {kind: constant, params: {per_motor: 1, "value[0]": 0.5, "value[1]": -0.5, "value[2]": 0.5, "value[3]": -0.5}}  # turn right
      q_state:
        - {sensors: [4, 5], thresholds: [0.2, 0.5]}        # front: far, nearer, near
        - {sensors: [6, 7, 8, 9], thresholds: [0.3]}       # sides and back: clear or not
      q_reward: {proximity: [4, 5, 6, 7, 8, 9]}
    reward: {kind: forward_speed, axis: x, scale: 0.5}
    wiring:
      kind: one_to_one
      noise: colored
      strength: 0.05
      tau: 0.1
    internals_interval: 10 # the table has 144 x K entries: record it every 0.1 s

logger:
  id: log0
  database: runs/fourwheeled_qprimitives.sqlite
