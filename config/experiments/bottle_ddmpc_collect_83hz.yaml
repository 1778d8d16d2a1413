# Experiment bottle_ddmpc_collect_83hz: the DDMPC's data at 83 Hz (every 3 frames of 250 Hz):
# bottle_ddmpc_collect.yaml with the PID and the data cut at that rate, so that the DDMPC's
# control rate can be tuned (tactile-servo tune ddmpc: its rate choice links the dataset).
#   tactile-servo experiment config/experiments/bottle_ddmpc_collect_83hz.yaml --out runs/collect_83hz
# writes runs/collect_83hz/dataset.npz; config/datasets/bottle_ddmpc_83hz.npz is that file.
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc_collect.yaml
    name: bottle_ddmpc_collect_83hz
    dataset:
      sample_every: 3

pid_controller:
  ros__parameters:
    servo:
      sample_every: 3
