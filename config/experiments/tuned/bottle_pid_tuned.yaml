# bottle_pid_tuned: experiments/bottle_pid.yaml with the values `tactile-servo tune pid` found
# on 6 training scenarios of scenarios/bottle_train.yaml, budget 240 runs (optuna TPE (ask-and-tell), seed 0);
# objective: falls (and failed runs) first, then the mean RMS position error [m]; command total variation reported.
# Best point: 0 falls, mean RMS 0.0014451477647802104, mean TV 1.6157533761416236. Record: bottle_pid_tuned.json
experiment:
  ros__parameters:
    extends: experiments/bottle_pid.yaml
    name: bottle_pid_tuned
    controller: pid_tuned
pid_controller:
  ros__parameters:
    pid:
      kp: 3.945194
      ki: 3.409718
      kd: 0.585256
tactile_features:
  ros__parameters:
    velocity:
      fir_cutoff_hz: 10.69456
