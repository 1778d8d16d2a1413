# Base of the bottle experiments (issue 12): the paper's rate. Paper 000's experiments read the
# skin and control at 250 Hz (section IV); every bottle experiment extends this file
# (experiment.extends), so the rate is set here once. The nodes' own defaults stay 300 Hz.
# Physics runs at 1000 Hz (4 steps per frame, as 1200 Hz at 300 Hz frames); the features'
# filters, the IK's command period and the dead-tactel check (every 5th frame: 50 Hz) follow the
# frame rate. The controllers' rates are in their experiments (the PID at every frame by
# default; the DDMPC's sample_every and per-step limit). Not an experiment to run by itself.
# The tactile velocity is the paper's (eq. 2 through a 31st-order FIR, Fig. 4), the same for
# every bottle experiment: both controllers, and the DDMPC's data, see one feature pipeline
# and one skin.
experiment:
  ros__parameters:
    name: bottle_250hz

bottle_sim:
  ros__parameters:
    sim:
      world:
        physics:
          rate_hz: 1000.0
      skin:
        scan:
          frame_rate_hz: 250.0
        # paper 000's calibration point (docs/calibration.md): the read-out effects that pass
        # the features' FIR at 0.6 of the skin's defaults (sim_bridge.bottle.skin.ReadoutConfig,
        # docs/skin_noise.md), where the four claims hold best; every bottle experiment, the
        # DDMPC's data and `bench skin-noise` read the skin here
        readout:
          creep_fraction: 0.225
          row_gain_noise: 0.1875

tactile_features:
  ros__parameters:
    features:
      dead_detect_every: 5
    velocity:
      kind: fir
      fir_order: 31
      fir_cutoff_hz: 10.0
      nominal_rate_hz: 250.0

forearm_ik:
  ros__parameters:
    command_period_s: 0.004
