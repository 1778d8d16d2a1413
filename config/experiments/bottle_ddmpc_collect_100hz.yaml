# Experiment bottle_ddmpc_collect_100hz: the DDMPC's data at 100 Hz (every 3 feature sample(s)):
# bottle_ddmpc_collect.yaml with the PID and the data cut at that rate, so that the DDMPC's
# control rate can be tuned (tactile-servo tune ddmpc: its rate choice links the dataset).
#   tactile-servo experiment config/experiments/bottle_ddmpc_collect_100hz.yaml --out runs/collect_100hz
# writes runs/collect_100hz/dataset.npz; config/datasets/bottle_ddmpc_100hz.npz is that file.
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc_collect.yaml
    name: bottle_ddmpc_collect_100hz
    dataset:
      sample_every: 3
      # at 100 Hz the PID loses contact after the second push (10.6 s): the data end before it
      end_s: 10.0

pid_controller:
  ros__parameters:
    servo:
      sample_every: 3
