# The real-time profile `tactile-servo experiment --realtime` applies (tactile_servo.run.
# realtime_profile; `--realtime-profile none`: every node at normal priority). Each role is a
# node's `realtime.*` parameters (tactile_servo.ros.realtime.RealtimeConfig); docs/realtime.md
# has the permissions they need and the measurements behind these choices.

# the graph layout a real-time run uses unless --layout says otherwise (an experiment whose
# process_faults kill node processes keeps a process per node): the controller chain in one
# process, its messages handed over directly (docs/realtime.md: it missed the fewest frames)
layout: chain
intra_process: true

# round robin, not fifo: threads of one priority on one CPU take turns (100 ms slices), so a
# middleware thread that spins cannot starve the executor beside it or a peer process on its
# CPU (seen with fifo: a run that never connected, a simulator that never exited; no
# difference in a healthy run: docs/realtime.md)

# the controller chain (features, controller, IK, the teacher): first on the machine, on a CPU
# of its own (beside the simulator's, it missed 3 to 10 times fewer frames: docs/realtime.md)
control:
  policy: rr
  priority: 80
  lock_memory: true
  cpu_affinity: [1]

# the simulator (on a real robot, the skin driver): next, on the other CPU
simulator:
  policy: rr
  priority: 70
  lock_memory: true
  cpu_affinity: [0]

# at normal priority, besides the recorder: what only watches the loop
observers: [tactile_foxglove_bridge, scene_publisher]
