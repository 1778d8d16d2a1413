# Experiment bottle_ddmpc_collect_300hz: the DDMPC's data at 300 Hz (every 1 feature sample(s)):
# bottle_ddmpc_collect.yaml with the PID and the data cut at that rate, so that the DDMPC's
# control rate can be tuned (tactile-servo tune ddmpc: its rate choice links the dataset).
#   tactile-servo experiment config/experiments/bottle_ddmpc_collect_300hz.yaml --out runs/collect_300hz
# writes runs/collect_300hz/dataset.npz; config/datasets/bottle_ddmpc_300hz.npz is that file.
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc_collect.yaml
    name: bottle_ddmpc_collect_300hz
    dataset:
      sample_every: 1

pid_controller:
  ros__parameters:
    servo:
      sample_every: 1
