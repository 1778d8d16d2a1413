"""Paper 001's world: the pad robot over an abacus-like object in PyBullet, objects from
parameter files, the barometric pad (no ROS)."""
import numpy as np
import pytest

from sim_bridge.pad.sensor import PadConfig, PadContacts, PadSensor
from sim_bridge.pad.world import PadWorld, PadWorldConfig
from tactile_servo.core.config import ConfigError
from tactile_servo.spec.objects import ObjectConfig, load_object


def settle(world, pose, steps=400):
    world.set_joint_command(pose)
    for _ in range(steps):
        world.step()
    return world.contacts()


@pytest.fixture(scope="module")
def world():
    w = PadWorld(PadWorldConfig())
    yield w
    w.close()


def test_pressing_deeper_gives_more_force_and_no_contact_above_the_beads(world):
    f_above = settle(world, [0.0, -0.006, 0.0]).forces_n  # 4 mm above the object, 1 above beads
    forces = [settle(world, [0.0, z, 0.0]).forces_n.sum() for z in (-0.0075, -0.008, -0.0085)]
    assert f_above.size == 0
    assert 0.5 < forces[0] < forces[1] < forces[2] < 50.0, forces


def test_the_contacts_move_with_the_pad_and_the_image_carries_their_force(world):
    """Moving the pad by dy along the object moves each bead's contact by -dy in the pad's face
    frame (contacts come from the simulator, in the pad's frame), and the pressure image holds
    their force (what spreads beyond the pad's edge is lost)."""
    pad = PadSensor(PadConfig().noise_free(), seed=1)
    contacts = []
    for y in (0.0, 0.002):
        c = settle(world, [y, -0.008, 0.0])
        xy, f = c.xy_m, c.forces_n
        contacts.append(xy[np.argsort(xy[:, 1])])
        total = pad.read(c).sum() * 1e3 * pad.config.layout.pitch_m ** 2  # back to newtons
        assert 0.6 * f.sum() < total < 1.05 * f.sum()
    middle = lambda c: c[np.abs(c[:, 1]) < 0.015]  # beads that stay under the pad
    a, b = middle(contacts[0]), middle(contacts[1])
    assert len(a) == len(b) >= 2
    assert b[:, 1] - a[:, 1] == pytest.approx(np.full(len(a), -0.002), abs=2e-4)


def test_the_read_out_is_seeded_and_noisy_only_when_asked():
    c = PadContacts.points([[0.0, 0.001]], [2.0])
    a, b = PadSensor(PadConfig(), 3).read(c), PadSensor(PadConfig(), 3).read(c)
    assert np.array_equal(a, b)
    clean = PadSensor(PadConfig().noise_free(), 3)
    assert np.array_equal(clean.read(c), clean.read(c))
    assert not np.array_equal(PadSensor(PadConfig(), 4).read(c), a)


def bead_image(radius_m: float, contact_patch: bool):
    """The noise-free image of one bead 3 mm high pressed 1.5 mm into the pad."""
    obj = ObjectConfig(name="one bead", body_width_m=0.03, kinds=["sphere"],
                       positions_y_m=[0.0012], sizes_m=[radius_m], heights_m=[0.003])
    w = PadWorld(PadWorldConfig(initial_pose=[0.0, -0.0085, 0.0]), obj)
    try:
        c = settle(w, [0.0, -0.0085, 0.0], steps=600)
    finally:
        w.close()
    cfg = PadConfig().noise_free()
    cfg.layout.contact_patch = contact_patch
    return PadSensor(cfg, 1).read(c), c


def test_beads_of_equal_height_and_different_radius_press_different_images():
    """The elastomer feels shape: at the same indentation and force, a bead of 8 mm radius
    spreads its force over a wider patch than one of 2 mm (a lower, wider peak). With every
    contact a point (the earlier model) the two images are the same."""
    small, c_small = bead_image(0.002, contact_patch=True)
    large, c_large = bead_image(0.008, contact_patch=True)
    assert c_small.radii_m.tolist() == [[0.002, 0.002]] and c_large.radii_m.tolist() == \
        [[0.008, 0.008]]
    assert c_small.forces_n == pytest.approx(c_large.forces_n, rel=1e-3)  # same force
    assert c_small.depth_m[0] == pytest.approx(0.0015, abs=2e-4)
    assert large.max() < 0.85 * small.max()
    assert np.linalg.norm(large - small) > 0.1 * np.linalg.norm(small)
    points_small, _ = bead_image(0.002, contact_patch=False)
    points_large, _ = bead_image(0.008, contact_patch=False)
    assert np.allclose(points_small, points_large, atol=0.02)


def test_a_patch_shares_the_contact_force_and_grows_with_radius_and_depth():
    pad = PadSensor(PadConfig().noise_free(), 1)

    def spread(radius, depth):
        c = PadContacts(np.array([[0.0, 0.0]]), np.array([3.0]), np.array([depth]),
                        np.array([[radius, radius]]))
        xy, f = pad.patch_elements(c)
        assert f.sum() == pytest.approx(3.0) and np.all(f >= 0)
        return float(np.sqrt(np.average(np.sum(xy**2, axis=1), weights=f)))

    assert spread(0.002, 0.001) < spread(0.006, 0.001)
    assert spread(0.004, 0.0005) < spread(0.004, 0.002)
    disc = PadContacts(np.array([[0.0, 0.0]]), np.array([3.0]), np.array([0.001]),
                       np.array([[np.inf, 0.004]]))
    xy, _ = pad.patch_elements(disc)
    assert np.all(xy[:, 0] == 0.0) and np.ptp(xy[:, 1]) > 0.005  # a strip across the pad
    flat = PadContacts(np.array([[0.001, 0.002]]), np.array([1.0]), np.array([0.001]),
                       np.array([[np.inf, np.inf]]))
    xy, f = pad.patch_elements(flat)
    assert xy.tolist() == [[0.001, 0.002]] and f.tolist() == [1.0]  # a flat face: its point


def test_the_shipped_objects_share_their_starting_region_and_differ_after_it():
    one, two = load_object("objects/object1.yaml"), load_object("objects/object2.yaml")
    start = lambda o: [(k, y, s, h) for k, y, s, h in zip(o.kinds, o.positions_y_m, o.sizes_m,
                                                          o.heights_m) if y < 0.025]
    assert start(one) == start(two) and len(start(one)) == 3
    assert one.kinds[3:] != two.kinds[3:]


@pytest.mark.parametrize("change,field", [
    (dict(kinds=["sphere"], positions_y_m=[0.0, 0.01], sizes_m=[0.004], heights_m=[0.003]),
     "positions_y_m"),
    (dict(kinds=["pyramid"], positions_y_m=[0.0], sizes_m=[0.004], heights_m=[0.003]), "kinds"),
    (dict(kinds=["sphere"], positions_y_m=[0.0], sizes_m=[0.004], heights_m=[0.009]),
     "heights_m[0]")])
def test_a_bad_object_is_refused_naming_the_field(change, field):
    from tactile_servo.core.config import from_flat

    with pytest.raises(ConfigError) as err:
        from_flat(ObjectConfig, change)
    assert err.value.name == field


def test_a_reset_puts_the_stages_back_at_their_initial_pose(world):
    q0 = np.asarray(world.config.initial_pose, dtype=float)
    settle(world, q0 + [0.01, -0.002, 0.05])
    moved, _ = world.joint_state()
    t = world.time_s
    world.reset_to_start()
    q, qd = world.joint_state()
    assert np.abs(moved - q0).max() > 1e-3
    assert q == pytest.approx(q0, abs=1e-12) and not qd.any()
    assert np.array_equal(world.q_cmd, q0) and world.time_s == t


def test_the_object_shift_fault_slides_the_object_and_its_contacts_along_y():
    """A slide of 2 mm along y at 20 mm/s from 0.1 s: the object is where the fault puts it at
    every instant, each start and end is reported once, and the contacts under the pad move by
    the slide in the pad's frame (the bumps' description moves with the object)."""
    from sim_bridge.pad.simulation import PadSimulation, PadSimulationConfig
    cfg = PadSimulationConfig()
    cfg.world.initial_pose = [0.0, -0.008, 0.0]
    cfg.faults.object_shift_at_s = [0.1]
    assert cfg.faults.offset_m(0.05) == 0.0 and cfg.faults.offset_m(0.15) == pytest.approx(0.001)
    assert cfg.faults.offset_m(5.0) == pytest.approx(0.002)
    sim = PadSimulation(cfg)
    try:
        sim.world.set_joint_command(np.array([0.0, -0.008, 0.0]))
        frames = [sim.step_frame() for _ in range(40)]  # 0.4 s
        events = [(e.kind, e.edge) for f in frames for e in f.events]
        assert events == [("object_shift", "start"), ("object_shift", "end")]
        assert sim.world.object_offset_y == pytest.approx(0.002)
    finally:
        sim.close()
    moved = PadWorld(PadWorldConfig())
    still = PadWorld(PadWorldConfig())
    try:
        moved.move_object(0.002)
        a = settle(still, [0.0, -0.008, 0.0])
        b = settle(moved, [0.0, -0.008, 0.0])
        middle = lambda c: np.sort(c.xy_m[np.abs(c.xy_m[:, 1]) < 0.015][:, 1])
        assert len(middle(a)) == len(middle(b)) >= 2
        assert middle(b) - middle(a) == pytest.approx(np.full(len(middle(a)), 0.002), abs=2e-4)
        # each contact is still found on its bead (the description moved with the object)
        assert np.all(np.isfinite(b.radii_m)) and np.all(np.isfinite(a.radii_m))
    finally:
        moved.close()
        still.close()
