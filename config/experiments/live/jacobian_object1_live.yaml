# Paper 001's servo on object 1, watched live in Foxglove: jacobian_object1.yaml with the scene
# publisher (the pad robot, the pad's pressure as a coloured cloud, the object as markers) and
# the Foxglove bridge (ws://127.0.0.1:8765; /tf from the joint states).
#   tactile-servo experiment config/experiments/live/jacobian_object1_live.yaml --realtime --out runs/live_pad
experiment:
  ros__parameters:
    extends: experiments/jacobian_object1.yaml
    name: jacobian_object1_live
    nodes: [pad_sim, jacobian_servo, pad_ik, scene_publisher, tactile_foxglove_bridge,
            bag_recorder]
    # the scene publisher and the bridge read these too: more readers each, so that sim time
    # starts only once the recorder is among them (the gate counts readers)
    start_when_subscribed: ["pad/image:4", "joint_states:4", "sim/pad_contact:2",
                            "pad/layout:3", "/clock:2"]

scene_publisher:
  ros__parameters:
    urdf_file: pad_robot.urdf
    frame_topic: pad/image
    layout_topic: pad/layout
    truth_topic: ""
    object_file: objects/object1.yaml  # pad_sim.sim.world.object_file
    cloud_every: 1
    full_scale: 40.0  # kPa

tactile_foxglove_bridge:
  ros__parameters:
    address: 127.0.0.1
    port: 8765
    urdf_file: pad_robot.urdf
