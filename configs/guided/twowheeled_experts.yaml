# TwoWheeled on flat ground driven by Sox while 8 competing experts learn to reproduce what it does
# (behaviour primitives). Replay one expert alone: lpz_guided_runner ... --state run.state --set play=k.
# docs/controllers.md, "Competing experts".
experiment:
  name: twowheeled_experts
  seed: 1
  steps: 18000           # 3 min of sim time at 100 Hz
  domain: 91

dds:
  vendor: cyclone
  network: local

sim:
  id: sim0
  mode: lockstep
  step_size: 0.01
  control_interval: 1
  realtime_factor: 0
  pose_interval: 1
  robots:
    - id: nimm2
      kind: TwoWheeled

agents:
  - id: experts0
    robot: nimm2
    controller:
      kind: experts
      params: {experts: 8, epsExpert: 0.01}
    wiring:
      kind: one_to_one
      noise: colored
      strength: 0.05
      tau: 0.1
