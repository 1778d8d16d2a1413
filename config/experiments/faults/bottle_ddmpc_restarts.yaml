# Experiment bottle_ddmpc_restarts: bottle_ddmpc in real time while the runner kills nodes
# (SIGKILL, no clean shutdown) and starts them again at once (a fresh process takes 1-2 s):
#    6 s  ddmpc_controller killed, restarted -> the IK finds its tilt stale after 50 ms and
#                                               levels the forearm until the new controller answers
#   12 s  tactile_features killed, restarted -> the same; the controller then sees an input gap
#                                               and drops its history
#   18 s  bag_recorder killed                -> the bag up to its last flush (1 s) is analysed
#   tactile-servo experiment config/experiments/faults/bottle_ddmpc_restarts.yaml --realtime --out runs/r
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc.yaml
    name: bottle_ddmpc_restarts
    process_faults: ["ddmpc_controller@6.0+0.0", "tactile_features@12.0+0.0", "bag_recorder@18.0"]
