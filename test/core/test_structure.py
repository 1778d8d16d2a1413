"""The architecture's rules, checked on the source: every import counted, also those inside
functions (module level and function level alike).

* the layers: each folder imports only from the layers below it (:data:`LAYERS`), so there is
  no cycle between folders; the core imports no rclpy, no PyBullet, no simulator; ``sim_bridge``
  imports from ``tactile_servo`` only the core, the spec, the ROS plumbing and the paths;
* no import cycle between modules;
* a project module is imported inside a function only to keep ROS (rclpy and the message
  packages, the ``ros`` extra) out of a module that works without it;
* without any ROS package installed, the command line and an in-process run still work.
"""
import ast
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("tactile_servo", "sim_bridge")
# the folders (and the two flat modules), lowest first: each imports only from its own layer
# and the ones before it
LAYERS = ["tactile_servo.paths", "tactile_servo.core", "tactile_servo.ros", "tactile_servo.spec",
          "sim_bridge", "tactile_servo.analysis", "tactile_servo.nodes", "tactile_servo.run",
          "tactile_servo.studies", "tactile_servo.bench", "tactile_servo.tools",
          "tactile_servo.reproduce", "tactile_servo.cli"]
# what ROS is: rclpy and the interface packages it talks in (from the ros extra)
ROS = ("rclpy", "rcl_interfaces", "builtin_interfaces", "std_msgs", "sensor_msgs",
       "geometry_msgs", "nav_msgs", "diagnostic_msgs", "trajectory_msgs", "visualization_msgs",
       "rosgraph_msgs", "tf2_msgs", "ament_index_python")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def own(name: str) -> str | None:
    """The project module an imported name lives in (None: not the project's)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports(module: str) -> list[tuple[str, bool]]:
    """(imported dotted name, at module level?) of every import statement of ``module``."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(), str(path))
    top = {id(n) for n in tree.body} | {id(c) for n in tree.body
                                        if isinstance(n, (ast.If, ast.With, ast.Try))
                                        for c in ast.walk(n)}
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, id(node) in top) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the package up
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            # "from pkg import mod" imports pkg.mod; "from mod import name", mod (own() finds it)
            out += [(f"{base}.{a.name}", id(node) in top) for a in node.names]
    return out


def graph(module_level_only: bool = False) -> dict[str, set[str]]:
    edges = defaultdict(set)
    for m in MODULES:
        for name, at_top in imports(m):
            target = own(name)
            if target and target != m and not m.startswith(target + ".") and \
                    (at_top or not module_level_only):
                edges[m].add(target)
    return edges


def layer(module: str) -> str | None:
    """The layer a module belongs to (None: in none)."""
    return next((u for u in sorted(LAYERS, key=len, reverse=True)
                 if module == u or module.startswith(u + ".")), None)


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    sys.setrecursionlimit(10000)
    for v in sorted({*edges, *(w for ws in edges.values() for w in ws)}):
        if v not in index:
            visit(v)
    return found


def test_every_module_is_in_a_layer():
    # (the package itself holds no code: its docstring)
    assert {m for m in MODULES if layer(m) is None} == {"tactile_servo"}
    assert not ast.parse(MODULES["tactile_servo"].read_text()).body[1:]


def test_each_layer_imports_only_from_itself_and_the_layers_below():
    rank = {u: i for i, u in enumerate(LAYERS)}
    bad = [f"{m} ({layer(m)}) imports {t} ({layer(t)})" for m, ts in graph().items()
           for t in ts if rank[layer(t)] > rank[layer(m)]]
    assert not bad, "\n".join(bad)


def test_the_core_imports_no_ros_no_pybullet_no_simulator_and_no_other_layer():
    bad = []
    for m in (m for m in MODULES if layer(m) == "tactile_servo.core"):
        for name, _ in imports(m):
            root = name.split(".")[0]
            target = own(name)
            if root in (*ROS, "pybullet", "pybullet_utils", "sim_bridge") or (
                    target and layer(target) not in ("tactile_servo.core", "tactile_servo.paths")):
                bad.append(f"{m} imports {name}")
    assert not bad, "\n".join(bad)


def test_the_simulator_imports_only_the_core_the_spec_the_ros_plumbing_and_the_paths():
    allowed = ("tactile_servo.core", "tactile_servo.spec", "tactile_servo.ros",
               "tactile_servo.paths", "sim_bridge")
    bad = [f"{m} imports {t}" for m, ts in graph().items() if layer(m) == "sim_bridge"
           for t in ts if layer(t) not in allowed]
    assert not bad, "\n".join(bad)


def test_no_import_cycle_between_modules_every_import_counted():
    assert cycles(graph()) == []


def ros_at_import() -> set[str]:
    """The project modules that import ROS when imported (directly or through a project module
    they import at module level)."""
    direct = {m for m in MODULES for name, at_top in imports(m)
              if at_top and name.split(".")[0] in ROS}
    edges = graph(module_level_only=True)
    needs, changed = set(direct), True
    while changed:
        more = {m for m, ts in edges.items() if ts & needs} - needs
        needs |= more
        changed = bool(more)
    return needs


def test_a_project_module_is_imported_in_a_function_only_to_keep_ros_out():
    ros = ros_at_import()
    bad = [f"{m} imports {own(name)} in a function, which needs no ROS: import it at the top"
           for m in MODULES for name, at_top in imports(m)
           if not at_top and own(name) and own(name) not in ros]
    assert not bad, "\n".join(bad)


def test_the_checks_see_imports_inside_functions_and_cycles():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    report = MODULES["tactile_servo.analysis.report"]
    assert ("tactile_servo.spec.experiment.load_experiment", True) in imports(
        module_name(report))
    # a function-level import is seen as one: the bag readers' codecs
    assert any(not top and name.startswith("tactile_servo.ros.codecs")
               for name, top in imports("tactile_servo.analysis.bottle"))


BLOCK_ROS = f"""
import sys
class NoRos:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {ROS!r}:
            raise ImportError("no ROS here: " + name)
sys.meta_path.insert(0, NoRos())
"""


def test_without_ros_the_command_line_and_an_in_process_run_still_work(tmp_path):
    code = BLOCK_ROS + f"""
from tactile_servo.cli import build_parser
from tactile_servo.run import run
build_parser()
m = run("config/experiments/bottle_pid.yaml", {str(tmp_path)!r}, driver="in-process",
        duration_s=0.5)
print("rms", m["rms_position_error_m"])
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=ROOT, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "rms " in result.stdout and (tmp_path / "metrics.json").is_file()


def test_the_ros_check_refuses_a_ros_import():
    code = BLOCK_ROS + "import rclpy\n"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode != 0 and "no ROS here: rclpy" in result.stderr


# pip distribution (setup.py) -> its rosdep key in package.xml (ros/rosdistro, jazzy), or None:
# no key exists there, which package.xml must then say in its comment
ROSDEP_KEYS = {"numpy": "python3-numpy", "scipy": "python3-scipy", "pyyaml": "python3-yaml",
               "pybullet": "python3-pybullet-pip", "pin": "pinocchio", "proxsuite": "proxsuite",
               "daqp": None, "mcap": None, "matplotlib": "python3-matplotlib",
               "tqdm": "python3-tqdm", "dask[distributed]": None, "optuna": None,
               "foxglove-sdk": None, "rosbags": "python3-rosbags-pip",
               "pytest": "python3-pytest", "mcap-ros2-support": None,
               "hypothesis": "python3-hypothesis", "websockets": "python3-websockets",
               "colcon-common-extensions": "python3-colcon-common-extensions", "osqp": None,
               "cvxpy": "python3-cvxpy-pip", "threadpoolctl": None}


def test_every_python_dependency_has_its_rosdep_key_in_package_xml_or_says_it_has_none():
    """setup.py and package.xml name the same dependencies: each pip requirement either has
    its rosdep key as a depend (exec for install_requires, test for the test extra) or is
    named in package.xml's comment of requirements without a key."""
    import ast
    import re
    import xml.etree.ElementTree as ET

    tree = ast.parse((ROOT / "setup.py").read_text())
    call = next(n for n in ast.walk(tree) if isinstance(n, ast.Call)
                and getattr(n.func, "id", "") == "setup")
    kw = {k.arg: k.value for k in call.keywords}
    runtime = [ast.literal_eval(e) for e in kw["install_requires"].elts]
    extras = {ast.literal_eval(k): [ast.literal_eval(e) for e in v.elts]
              for k, v in zip(kw["extras_require"].keys, kw["extras_require"].values)}
    package = (ROOT / "package.xml").read_text()
    root = ET.fromstring(package)
    depends = {tag: {e.text for e in root.iter(tag)} for tag in ("exec_depend", "test_depend")}
    comments = " ".join(re.findall(r"<!--(.*?)-->", package, re.S))
    for requirements, tag in ((runtime, "exec_depend"), (extras["test"], "test_depend")):
        for req in requirements:
            name = re.match(r"[A-Za-z0-9_.\-\[\]]+", req).group(0)
            assert name in ROSDEP_KEYS, f"{name}: add its rosdep key (or None) here"
            key = ROSDEP_KEYS[name]
            if key is None:
                bare = name.split("[")[0]
                assert bare in comments, f"package.xml does not say {bare} has no rosdep key"
            else:
                assert key in depends[tag], f"package.xml lacks <{tag}>{key}</{tag}> ({name})"
