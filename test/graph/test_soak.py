"""The soak's short version (the hour is ``tactile-servo bench soak``): a real-time run sampled
from /proc while it goes, its loop statuses read per minute from the bag."""
import math

from tactile_servo.bench.soak import loop_minutes, measure
from tactile_servo.spec.experiment import load_experiment


def test_a_short_soak_samples_every_node_and_reads_the_loop_per_minute(tmp_path):
    experiment = "config/experiments/bottle_pid.yaml"
    report = measure(experiment, minutes=1.05, out=tmp_path / "soak", sample_s=2.0,
                     compare_minutes=0.3, layout="processes")  # every node its own process
    nodes = load_experiment(experiment).nodes
    assert set(nodes) <= set(report["nodes"]), report["nodes"].keys()
    for name in nodes:
        rss = report["nodes"][name]["rss_mb"]
        assert 10.0 < rss["first"] < 2000.0 and math.isfinite(rss["ratio"]), (name, rss)
    # every node sampled all along: all samples of one tick share its time; a node is in every
    # tick from its first to its last, and misses at most the first and the last of the ticks
    # that saw any node (they start and stop one after another)
    ticks = sorted({t for t, *_ in report["samples"]})
    alive = sorted({t for t, n, *_ in report["samples"] if n in nodes})
    for name in nodes:
        seen = sorted({t for t, n, *_ in report["samples"] if n == name})
        first, last = ticks.index(seen[0]), ticks.index(seen[-1])
        assert seen == ticks[first:last + 1], (name, "a tick without it", seen)
        assert len(seen) >= len(alive) - 2, (name, len(seen), len(alive))
    (minute,) = loop_minutes(tmp_path / "soak" / "bag")  # one full minute of sim time
    assert minute["minute"] == 1 and 60.0 <= minute["sim_time_s"] < 62.0
    # the simulator's frame count at that status: 250 Hz of sim time, to the frame
    assert abs(minute["frames"] - 250 * minute["sim_time_s"]) <= 1, minute
    assert 0 <= minute["missed_in_minute"] <= minute["frames"]
    assert math.isfinite(minute["answer_p99_ms"]) and minute["answer_p99_ms"] > 0.0
    # the soak's figures are those of its rows (growth and misses: test/core/test_soak_report)
    assert report["missed_per_minute"]["first"] == minute["missed_in_minute"]
    assert isinstance(report["bottle_fell"], bool)
