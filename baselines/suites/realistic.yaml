# Realistic benchmark suite (issue 12): the nonlinear car (tire lift-off, bump stops,
# asymmetric damper, progressive spring) on ISO 8608 roads with bumps, potholes and a
# kerb, a speed profile, payload and tire randomisation and noisy sensors. Public seeds
# may be used while developing a policy; the held-out seeds are only for reporting.
# Bump `version` whenever anything below changes; leaderboards record it.
suite: realistic
version: 1
description: >-
  The nonlinear car on ISO 8608 roads B-D with 1-cos bumps, potholes and a kerb;
  one scenario brakes and accelerates along a speed profile; sprung mass, pitch
  inertia, seat mass and tire stiffness drawn at each reset; sensor noise 2 % and
  bias 1 % of each sensor's scale; active and semi-active actuators; 5 public and 5
  held-out seeds.
defaults:
  segment_length: 300.0   # [m] per class letter
  observation: sensors
  control_dt: 0.01        # [s]
  sensor_noise: 0.02      # [-] std, relative to each sensor's scale
  sensor_bias: 0.01       # [-] std of a per-episode bias, relative to each sensor's scale
  randomize:              # multiplicative ranges, drawn from the reset seed
    m_s: [0.9, 1.25]      # payload: 1836-2550 kg
    I_s: [0.9, 1.25]
    m_c: [0.8, 1.5]       # seat and driver: 106-198 kg
    k_tf: [0.9, 1.1]      # tire pressure
    k_tr: [0.9, 1.1]
  params:                 # the nonlinear elements (all off in the paper's car)
    tire_liftoff: true
    bump_stop_travel: 0.07        # [m] below the env's 0.08 m travel limit
    bump_stop_stiffness: 300000.0 # [N/m]
    damper_rebound_ratio: 2.0     # [-] rebound twice as hard as compression
    spring_progressive: 2000000.0 # [N/m^3] +25 % stiffness at 5 cm of travel (design centre)
scenarios:
  - name: B-bumps-active
    road_classes: B
    speed: 20.0
    actuator: active
    road_events:
      - {kind: bump, height: 0.05, length: 2.0, position: 80.0}
      - {kind: pothole, depth: 0.04, length: 0.8, position: 200.0}
  - name: C-profile-active
    road_classes: C
    speed_profile: [[0.0, 8.0], [10.0, 20.0], [14.0, 20.0], [20.0, 10.0]]  # [s, m/s]: 310 m
    actuator: active
    road_events:
      - {kind: bump, height: 0.08, length: 3.5, position: 40.0}   # a speed bump, met at ~12 m/s
      - {kind: pothole, depth: 0.05, length: 1.0, position: 250.0}  # while braking
  - name: D-kerb-active
    road_classes: D
    speed: 12.0
    actuator: active
    road_events:
      - {kind: step, height: 0.04, position: 120.0}
      - {kind: step, height: -0.04, position: 180.0}
  - name: B-bumps-semi
    road_classes: B
    speed: 20.0
    actuator: semi_active
    road_events:
      - {kind: bump, height: 0.05, length: 2.0, position: 80.0}
      - {kind: pothole, depth: 0.04, length: 0.8, position: 200.0}
  - name: C-profile-semi
    road_classes: C
    speed_profile: [[0.0, 8.0], [10.0, 20.0], [14.0, 20.0], [20.0, 10.0]]  # [s, m/s]: 310 m
    actuator: semi_active
    road_events:
      - {kind: bump, height: 0.08, length: 3.5, position: 40.0}
      - {kind: pothole, depth: 0.05, length: 1.0, position: 250.0}
  - name: D-kerb-semi
    road_classes: D
    speed: 12.0
    actuator: semi_active
    road_events:
      - {kind: step, height: 0.04, position: 120.0}
      - {kind: step, height: -0.04, position: 180.0}
seeds:
  public: [0, 1, 2, 3, 4]
  held_out: [2000, 2001, 2002, 2003, 2004]
trace_scenario: B-bumps-active
