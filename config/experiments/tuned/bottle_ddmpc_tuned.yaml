# bottle_ddmpc_tuned: experiments/bottle_ddmpc.yaml with the values `tactile-servo tune ddmpc` found
# on 6 training scenarios of scenarios/bottle_train.yaml, budget 60 runs (optuna TPE (ask-and-tell), seed 0);
# objective: falls (and failed runs) first, then the mean RMS position error [m]; command total variation reported.
# Best point: 0 falls, mean RMS 0.0012778305837040386, mean TV 1.0467330347528077. Record: bottle_ddmpc_tuned.json
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc.yaml
    name: bottle_ddmpc_tuned
    controller: ddmpc_tuned
ddmpc_controller:
  ros__parameters:
    controller:
      ddmpc:
        q_velocity: 0.01724
        r_input: 19.047678
        lambda_h: 193.511409
        lambda_sigma: 68234.930124
        horizon: 41
        data_length: 153
