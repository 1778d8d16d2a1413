# Teach run of paper 001 on object 1 (section IV): the pad goes down 8 mm onto the starting region
# (1 mm into the elastomer on the first bead), settles, and moves 157 mm along the object at
# 10 mm/s; every pressure image of the traverse becomes a step of the demonstration (1570 steps
# at 100 Hz; the paper's object 1 had 1567). Writes DIR/demonstration.npz; the shipped one is
# config/demonstrations/object1.npz:
#   tactile-servo experiment config/experiments/jacobian_teach_object1.yaml --out runs/teach1
experiment:
  ros__parameters:
    name: jacobian_teach_object1
    controller: teach
    duration_s: 17.2
    seed: 1
    nodes: [pad_sim, pad_teacher, pad_ik, bag_recorder]
    simulator: pad_sim
    wait_for_edges: ["pad/cmd_twist"]
    start_when_subscribed: ["pad/image:2", "joint_states:2", "sim/pad_contact", "pad/layout",
                            "/clock"]
    seed_param: sim.seed
    sim_time_nodes: [bag_recorder]
    analysis:
      module: pad
    demonstration:
      enabled: true
      teacher: pad_teacher

pad_sim:
  ros__parameters:
    sim:
      world:
        object_file: objects/object1.yaml
        initial_pose: [0.0, 0.0, 0.0]  # joints y, z, roll: above the first bead

pad_teacher:
  ros__parameters:
    motion:
      descend_m: 0.008
      approach_speed_m_s: 0.01
      settle_s: 0.5
      length_m: 0.157
      speed_m_s: 0.01
