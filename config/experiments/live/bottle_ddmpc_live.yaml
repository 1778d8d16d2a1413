# The DDMPC balancing the bottle, watched live in Foxglove: bottle_ddmpc.yaml with the scene
# publisher (robot description, the skin's pressure as a coloured cloud, the bottle as a marker)
# and the Foxglove bridge (ws://127.0.0.1:8765; /tf from the joint states). Real time, so the
# view runs at the robot's pace; the bag records the scene topics too.
#   tactile-servo experiment config/experiments/live/bottle_ddmpc_live.yaml --realtime --out runs/live
# then in Foxglove: Open connection -> Foxglove WebSocket -> ws://localhost:8765, and
# Layout -> Import from file -> config/foxglove/tactile_servo.json
experiment:
  ros__parameters:
    extends: experiments/bottle_ddmpc.yaml
    name: bottle_ddmpc_live
    nodes: [bottle_sim, tactile_features, ddmpc_controller, forearm_ik, scene_publisher,
            tactile_foxglove_bridge, bag_recorder]
    # the scene publisher and the bridge read these too: two readers more each, so that sim
    # time starts only once the recorder is among them (the gate counts readers)
    start_when_subscribed: ["skin/frame:4", "sim/contact_truth:3", "joint_states:3",
                            "skin/layout:4", "/clock:2"]

scene_publisher:
  ros__parameters:
    urdf_file: trx_arm.urdf
    frame_topic: skin/frame
    layout_topic: skin/layout
    truth_topic: sim/contact_truth
    bottle_radius_m: 0.035  # bottle_sim.sim.world.bottle.radius_m
    full_scale: 0.3  # N per tactel

tactile_foxglove_bridge:
  ros__parameters:
    address: 127.0.0.1
    port: 8765
    urdf_file: trx_arm.urdf
