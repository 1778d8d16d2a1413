# bottle_pid_tuned: experiments/bottle_pid.yaml with the values `tactile-servo tune pid` found
# on 6 training scenarios of scenarios/bottle_train.yaml, budget 240 runs (optuna TPE (ask-and-tell), seed 0);
# objective: falls (and failed runs) first, then how soon the fallen runs fell, then the mean RMS position error of the kept runs (tactile_servo.studies.objective); command total variation reported.
# Best point: 2 falls, mean time on the skin 14.956666666666669 s, mean RMS 0.06366174712643265, mean TV 28.80862396260464. Record: bottle_pid_tuned.json
experiment:
  ros__parameters:
    extends: experiments/bottle_pid.yaml
    name: bottle_pid_tuned
    controller: pid_tuned
pid_controller:
  ros__parameters:
    pid:
      kp: 4.247595
      ki: 0.221001
      kd: 1.042707
tactile_features:
  ros__parameters:
    velocity:
      fir_cutoff_hz: 17.337136
