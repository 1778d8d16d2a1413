"""Paper 001's world: the pad robot over an abacus-like object in PyBullet, objects from
parameter files, the barometric pad (no ROS)."""
import numpy as np
import pytest

from sim_bridge.pad.sensor import PadConfig, PadSensor
from sim_bridge.pad.world import PadWorld, PadWorldConfig
from tactile_servo.core.config import ConfigError
from tactile_servo.spec.objects import ObjectConfig, load_object


def settle(world, pose, steps=400):
    world.set_joint_command(pose)
    for _ in range(steps):
        world.step()
    return world.contact_points()


@pytest.fixture(scope="module")
def world():
    w = PadWorld(PadWorldConfig())
    yield w
    w.close()


def test_pressing_deeper_gives_more_force_and_no_contact_above_the_beads(world):
    _, f_above = settle(world, [0.0, -0.006, 0.0])  # face 4 mm above the object, 1 mm above beads
    forces = [settle(world, [0.0, z, 0.0])[1].sum() for z in (-0.0075, -0.008, -0.0085)]
    assert f_above.size == 0
    assert 0.5 < forces[0] < forces[1] < forces[2] < 50.0, forces


def test_the_contacts_move_with_the_pad_and_the_image_carries_their_force(world):
    """Moving the pad by dy along the object moves each bead's contact by -dy in the pad's face
    frame (contacts come from the simulator, in the pad's frame), and the pressure image holds
    their force (what spreads beyond the pad's edge is lost)."""
    pad = PadSensor(PadConfig().noise_free(), seed=1)
    contacts = []
    for y in (0.0, 0.002):
        xy, f = settle(world, [y, -0.008, 0.0])
        contacts.append(xy[np.argsort(xy[:, 1])])
        total = pad.read(xy, f).sum() * 1e3 * pad.config.layout.pitch_m ** 2  # back to newtons
        assert 0.6 * f.sum() < total < 1.05 * f.sum()
    middle = lambda c: c[np.abs(c[:, 1]) < 0.015]  # beads that stay under the pad
    a, b = middle(contacts[0]), middle(contacts[1])
    assert len(a) == len(b) >= 2
    assert b[:, 1] - a[:, 1] == pytest.approx(np.full(len(a), -0.002), abs=2e-4)


def test_the_read_out_is_seeded_and_noisy_only_when_asked():
    xy, f = np.array([[0.0, 0.001]]), np.array([2.0])
    a, b = PadSensor(PadConfig(), 3).read(xy, f), PadSensor(PadConfig(), 3).read(xy, f)
    assert np.array_equal(a, b)
    clean = PadSensor(PadConfig().noise_free(), 3)
    assert np.array_equal(clean.read(xy, f), clean.read(xy, f))
    assert not np.array_equal(PadSensor(PadConfig(), 4).read(xy, f), a)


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
