"""py-spy's collapsed stacks read into inclusive and self shares per function."""
from tactile_servo.bench.profile import stack_shares


def test_inclusive_counts_a_function_once_per_stack_and_self_only_on_top():
    collapsed = "\n".join([
        "main (a.py:1);spin (b.py:5);on_frame (c.py:9);publish (rclpy/publisher.py:70) 6",
        "main (a.py:1);spin (b.py:5);on_frame (c.py:9);extract (d.py:3) 3",
        "main (a.py:1);spin (b.py:6) 1",
        "main (a.py:1);f (e.py:1);f (e.py:2) 2",  # recursion: counted once inclusive
        "garbage line",
    ])
    total, inclusive, own = stack_shares(collapsed)
    assert total == 12
    assert inclusive["main (a.py"] == 12 and inclusive["spin (b.py"] == 10
    assert inclusive["on_frame (c.py"] == 9 and inclusive["f (e.py"] == 2
    assert own["publish (rclpy/publisher.py"] == 6 and own["spin (b.py"] == 1
    assert own["f (e.py"] == 2 and "on_frame (c.py" not in own
