# Experiment bottle_pid_trajectory: the robustness test of paper 000, Fig. 9. As bottle_pid, and
# the forearm follows a reference trajectory while balancing: its elbow point moves 4.2 cm
# forward and up (3 cm each: along the arc about the shoulder, the one direction the arm can
# carry a level forearm in) and back every 2.5 s from t = 2 s (forearm_ik.trajectory), forearm
# level, the controller's tilt on top; the three pushes as in bottle_pid.
#   tactile-servo compare config/experiments/bottle_pid_trajectory.yaml \
#       config/experiments/bottle_ddmpc_trajectory.yaml --seeds 1,2,3 --out runs/fig9
experiment:
  ros__parameters:
    extends: experiments/bottle_pid.yaml
    name: bottle_pid_trajectory

forearm_ik:
  ros__parameters:
    trajectory:
      amplitude_m: [0.03, 0.0, 0.03]
      period_s: 2.5
      start_s: 2.0
