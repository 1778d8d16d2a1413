"""The architecture's rules, checked: the core imports no ROS, no simulator."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = ("rclpy", "pybullet", "sim_bridge")


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), str(path))
    out = set()
    for node in ast.walk(tree):  # module level and inside functions alike
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
    return out


CORE = sorted((ROOT / "tactile_servo" / "core").glob("*.py"))


@pytest.mark.parametrize("path", CORE, ids=[p.name for p in CORE])
def test_no_core_module_imports_ros_or_the_simulator(path):
    bad = {m for m in imported_modules(path) if m.split(".")[0] in FORBIDDEN}
    assert not bad, f"{path.name} imports {sorted(bad)}"


def test_the_check_sees_an_import_inside_a_function(tmp_path):
    sample = tmp_path / "x.py"
    sample.write_text("def f():\n    from rclpy.node import Node\n")
    assert "rclpy.node" in imported_modules(sample)


def test_the_pipeline_and_the_analysis_import_no_rclpy_at_module_level():
    """The in-process loop (sweeps, tuning) must run without ROS: what it builds on keeps rclpy
    out of module level (the bag reader imports it only when reading a bag)."""
    for rel in ("tactile_servo/pipeline.py", "tactile_servo/experiment_file.py",
                "tactile_servo/analysis/__init__.py", "tactile_servo/analysis/report.py",
                "tactile_servo/run_description.py", "tactile_servo/objects.py"):
        tree = ast.parse((ROOT / rel).read_text())
        top = {a.name for n in tree.body if isinstance(n, ast.Import) for a in n.names}
        top |= {n.module for n in tree.body if isinstance(n, ast.ImportFrom) and n.module}
        assert not {m for m in top if m.split(".")[0] == "rclpy"}, rel
