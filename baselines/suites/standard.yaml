# Standard benchmark suite. Public seeds may be used while developing a policy;
# the held-out seeds are reported separately and should only be used to report.
# Bump `version` whenever anything below changes; leaderboards record it.
suite: standard
version: 1
description: >-
  ISO 8608 classes A-E driven at speeds typical for each class, plus the paper's
  A-B-C road at 24.4 m/s; 200 m per class letter; active and semi-active
  actuators with sensor observations; 5 public and 5 held-out seeds.
defaults:
  segment_length: 200.0   # [m] per class letter
  observation: sensors
  control_dt: 0.01        # [s]
scenarios:
  - {name: A-30-active, road_classes: A, speed: 30.0, actuator: active}
  - {name: B-25-active, road_classes: B, speed: 25.0, actuator: active}
  - {name: C-20-active, road_classes: C, speed: 20.0, actuator: active}
  - {name: D-15-active, road_classes: D, speed: 15.0, actuator: active}
  - {name: E-10-active, road_classes: E, speed: 10.0, actuator: active}
  - {name: ABC-24-active, road_classes: ABC, speed: 24.4, segment_length: 100.0, actuator: active}
  - {name: A-30-semi, road_classes: A, speed: 30.0, actuator: semi_active}
  - {name: B-25-semi, road_classes: B, speed: 25.0, actuator: semi_active}
  - {name: C-20-semi, road_classes: C, speed: 20.0, actuator: semi_active}
  - {name: D-15-semi, road_classes: D, speed: 15.0, actuator: semi_active}
  - {name: E-10-semi, road_classes: E, speed: 10.0, actuator: semi_active}
  - {name: ABC-24-semi, road_classes: ABC, speed: 24.4, segment_length: 100.0, actuator: semi_active}
seeds:
  public: [0, 1, 2, 3, 4]
  held_out: [1000, 1001, 1002, 1003, 1004]
trace_scenario: ABC-24-active
