# What `tactile-servo reproduce` runs for each claim of the papers (tactile_servo.studies.
# reproduce_plan.ReproduceSpec): `full` for the report, `quick` (--quick) for CI, which checks that
# every claim produces a value and a figure, not that it holds. Every run uses the shipped
# experiment files unchanged; what varies is how many seeds and scenarios each claim gets. The
# sizes of `full` keep the whole report within 20 minutes on 2 cores (docs/reproduce.md).
full:
  seeds: [1, 2, 3, 4, 5]              # the evaluation seeds (the tuning used scenarios only)
  bottle_eval_count: 15               # config/scenarios/bottle_eval.yaml, the first ones
  ladder_n_s: [0.06, 0.1, 0.13, 0.17, 0.22]   # single pushes [N s], one per run
  ladder_seeds: [1, 2, 3, 4, 5]
  mass_kg: [0.35, 0.7]                # bottles the DDMPC's data (0.5 kg) never saw
  mass_seeds: [1, 2, 3]
  pad_seeds: [1, 2, 3, 4, 5]
  pad_eval_count: 6                   # config/scenarios/pad_eval.yaml, per object
  ball_eval_count: 8                  # config/scenarios/ball_eval.yaml, per controller
  map_scales: [0.25, 0.6, 1.0]        # the calibration map's read-out scales (0.6: shipped)
  map_lags_s: [0.03]
  map_seeds: [1, 2]
  map_ladder_n_s: [0.1, 0.17, 0.22]
  workers: 2
quick:
  seeds: [1]
  bottle_eval_count: 1
  ladder_n_s: [0.1]
  ladder_seeds: [1]
  mass_kg: [0.7]
  mass_seeds: [1]
  pad_seeds: [1]
  pad_eval_count: 1
  ball_eval_count: 1
  map_scales: [1.0]
  map_lags_s: [0.03]
  map_seeds: [1]
  map_ladder_n_s: [0.17]
  workers: 2
  duration_s: 6.0                     # the bottle's and the ball's runs (the pad's keep theirs)
