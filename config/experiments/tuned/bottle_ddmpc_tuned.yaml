# bottle_ddmpc_tuned: experiments/bottle_ddmpc.yaml with the values `tactile-servo tune ddmpc` found
# on 6 training scenarios of scenarios/bottle_train.yaml, budget 240 runs (optuna TPE (ask-and-tell), seed 0);
# objective: falls (and failed runs) first, then how soon the fallen runs fell, then the mean RMS position error of the kept runs (tactile_servo.studies.objective); command total variation reported.
# Best point: 0 falls, mean time on the skin 20.0 s, mean RMS 0.003748219075656457, mean TV 2.6726319779679444. Record: bottle_ddmpc_tuned.json
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc.yaml
    name: bottle_ddmpc_tuned
    controller: ddmpc_tuned
ddmpc_controller:
  ros__parameters:
    controller:
      ddmpc:
        q_velocity: 0.013877
        r_input: 58.016716
        lambda_h: 3383.581845
        lambda_sigma: 86305.860191
        horizon: 53
        data_length: 132
        du_max_rad: 0.016
      sample_every: 2
    dataset_file: datasets/bottle_ddmpc_125hz.npz
