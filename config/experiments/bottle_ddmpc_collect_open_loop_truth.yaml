# Experiment bottle_ddmpc_collect_open_loop_truth: a simulation's diagnostic, not a collection a
# robot can make: bottle_ddmpc_collect_open_loop.yaml's run, its data's outputs taken from the
# contact's ground truth instead of the skin (experiment.dataset.outputs_from: truth; eps_bar
# and the order as with the skin's). What the DDMPC learns from open-loop data when the skin's
# read-out does not stand between it and the plant (docs/ddmpc_data.md): the collector's share
# 23 %, the predicted 5 mrad step off the true one by 1.3x (position) and 0.6x (velocity) its RMS
# (the skin's data: 10x and 8x), at the skin of s = 1.
#   tactile-servo experiment config/experiments/bottle_ddmpc_collect_open_loop_truth.yaml --driver in-process --out runs/collect_truth
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc_collect_open_loop.yaml
    name: bottle_ddmpc_collect_open_loop_truth
    dataset:
      outputs_from: truth
      order: 4
