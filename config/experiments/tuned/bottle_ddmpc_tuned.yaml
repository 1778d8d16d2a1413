# bottle_ddmpc_tuned: experiments/bottle_ddmpc.yaml with the values `tactile-servo tune ddmpc` found
# on 6 training scenarios of scenarios/bottle_train.yaml, budget 240 runs (optuna TPE (ask-and-tell), seed 0);
# objective: falls (and failed runs) first, then the mean RMS position error [m]; command total variation reported.
# Best point: 0 falls, mean RMS 0.0012208312358042955, mean TV 1.270490250578646. Record: bottle_ddmpc_tuned.json
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc.yaml
    name: bottle_ddmpc_tuned
    controller: ddmpc_tuned
ddmpc_controller:
  ros__parameters:
    controller:
      ddmpc:
        q_velocity: 0.099747
        r_input: 23.95089
        lambda_h: 741.439002
        lambda_sigma: 62924.360056
        horizon: 52
        data_length: 182
        du_max_rad: 0.0133
      order: 2
      sample_every: 2
    dataset_file: datasets/bottle_ddmpc.npz
