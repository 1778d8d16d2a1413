# Base of the ball experiments (two-dimensional servoing beyond paper 000): the bottle's rate and
# feature pipeline (experiments/base/bottle_250hz.yaml: 250 Hz frames and control, physics at
# 1000 Hz, the paper's 31st-order FIR velocity) on the ball's world, with the features in two
# coordinates (tactile_features.dimensions: 2). Not an experiment to run by itself.
experiment:
  ros__parameters:
    name: ball_250hz

ball_sim:
  ros__parameters:
    sim:
      world:
        physics:
          rate_hz: 1000.0
      skin:
        scan:
          frame_rate_hz: 250.0

tactile_features:
  ros__parameters:
    dimensions: 2
    features:
      dead_detect_every: 5
      # a ball of 0.06-0.15 kg presses 0.6-1.5 N on a few tactels (the bottle's 0.3 N lost the
      # contact for single frames while the ball was on the skin, lightly loaded by a forearm
      # moving down; frames with as little as 0.18 N on 2 tactels were seen)
      min_force_n: 0.05
      min_region_tactels: 2
    velocity:
      kind: fir
      fir_order: 31
      fir_cutoff_hz: 10.0
      nominal_rate_hz: 250.0

forearm_ik:
  ros__parameters:
    command_period_s: 0.004
