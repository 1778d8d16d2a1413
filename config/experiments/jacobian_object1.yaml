# Paper 001 on object 1: the tactile servo with the dynamic Jacobian estimator follows the taught
# sequence of pressure images from 2 mm beside the taught start. The initial Jacobian comes from
# probe motions of all three DoF in the starting region (config/jacobians/start_region_all.npz,
# `tactile-servo probe-jacobian`), the same for objects 2 and 3. A missing demonstration is taught
# first. The step switching is the paper's (NCC >= 0.9) with a travel gate, and the servo's y
# is pulled along the taught path; the pad scans for the taught start, retreats and scans again
# when a step stalls, backs off above 12 N and is lifted by a watchdog at 20 N (the image's
# force), and the IK's target never leads the stages by more than 2 mm, 1 mm, 50 mrad (all
# beyond the paper: docs/jacobian_servo.md).
#   tactile-servo experiment config/experiments/jacobian_object1.yaml --out runs/jacobian1
experiment:
  ros__parameters:
    name: jacobian_object1
    controller: jacobian_updated
    duration_s: 40.0
    seed: 1
    nodes: [pad_sim, jacobian_servo, pad_ik, bag_recorder]
    simulator: pad_sim
    wait_for_edges: ["pad/cmd_twist"]
    start_when_subscribed: ["pad/image:2", "joint_states:2", "sim/pad_contact", "pad/layout",
                            "/clock"]
    seed_param: sim.seed
    sim_time_nodes: [bag_recorder]
    collect: experiments/jacobian_teach_object1.yaml
    collect_param: jacobian_servo.demonstration_file
    analysis:
      module: pad

pad_sim:
  ros__parameters:
    sim:
      world:
        object_file: objects/object1.yaml
        initial_pose: [0.002, -0.008, 0.0]  # 2 mm along y from the taught start, at depth

jacobian_servo:
  ros__parameters:
    demonstration_file: demonstrations/object1.npz
    jacobian_file: jacobians/start_region_all.npz
    servo:
      update_jacobian: true
      contact_min: 5.0
      pi:
        gain: [100.0, 100.0, 10.0]
        integral_time_s: 0.2
        max_velocity: [0.05, 0.01, 0.05]
        # beyond the paper: the taught path's pull on y (docs/jacobian_servo.md, chosen on the
        # training scenarios: 10 /s 6 of 10 on object 2, 30 /s 8 of 10, 100 /s 5 of 10)
        travel_gain: 30.0
        # beyond the paper: the taught velocity at the desired step added to the command, the
        # image correcting around it (training, with the retreats and two steps per image:
        # 30 of 30 runs on object 2 and 20 of 20 on object 1, against 28 and 19 without;
        # 29 and 20 once the scan's force back-off was added)
        feed_forward: true
      sequencer:
        ncc_threshold: 0.9
        step_timeout_s: 2.0
        # beyond the paper: no match more than 2 mm from where the servo's own travel puts the
        # pad along the taught path, and the first step matched only once the pad has arrived
        travel_window_m: 0.002
        first_step_ncc: 0.99
        # beyond the paper: one image may match up to 2 steps (each at NCC >= 0.9, within the
        # gate), so that a pad delayed at one place catches up; a step not matched within 2 s
        # sends the desired step 30 back (3 mm) and the pad scans for it, 3 times per place
        max_steps_per_image: 2
        recovery_steps: 30
        recovery_attempts: 3
      search:
        # beyond the paper: unless the first image already matches the first step, scan +-5 mm
        # along y for it (+-2.5 mm after a retreat) at 10 mm/s, then follow from the best place
        range_m: 0.005
        retreat_range_m: 0.0025
        ncc: 0.99
        speed_m_s: 0.01
      force:
        # the pad's image integral: its z backs off above 60 % of 20 N (the image misses what
        # lies beyond the pad's edge), the watchdog lifts it at 20 N
        limit_n: 20.0
        soft_fraction: 0.6
        back_off_gain_m_s_n: 0.005
      estimator:
        rho: 0.9
        initial_weight: 1.0e+8

pad_ik:
  ros__parameters:
    # the target pose never leads the measured stages by more than this (y, z [m], roll [rad]):
    # a stage blocked by the object does not wind its motor up to full force
    max_lead: [0.002, 0.001, 0.05]
