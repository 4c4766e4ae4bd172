# Quick benchmark suite: a smoke-sized comparison that runs in seconds.
# Bump `version` whenever anything below changes; leaderboards record it.
suite: quick
version: 1
description: >-
  Three single-class ISO 8608 roads of 100 m, active actuator, sensor
  observations, three seeds each (9 episodes per policy).
defaults:
  segment_length: 100.0   # [m] per class letter
  actuator: active
  observation: sensors
  control_dt: 0.01        # [s]
scenarios:
  - {name: B-20, road_classes: B, speed: 20.0}
  - {name: C-24, road_classes: C, speed: 24.4}   # the paper's speed
  - {name: D-15, road_classes: D, speed: 15.0}
seeds:
  public: [0, 1, 2]
trace_scenario: C-24
