"""Checks an install made by tools/install.sh through the ament index, as ROS tools see it.

    AMENT_PREFIX_PATH=PREFIX check_install.py PREFIX REPO VERSION

- ament_index_python (the PyPI wheel, as `ros2 launch` and `ros2 run` use it) finds
  package fluidrig in PREFIX: share folder, prefix, its launch file, its executable
  in lib/fluidrig (what `ros2 run fluidrig fluidrig` runs);
- the installed package.xml parses as format 3 (catkin_pkg, what colcon and rosdep read),
  named fluidrig, at VERSION;
- the installed launch file loads and its generate_launch_description() runs, its
  defaults (binary, scene, params, rviz view, DDS profile) inside PREFIX and existing, the
  node's working folder the caller's; a copy of the launch file elsewhere still finds
  the installed files (through the index, not from beside itself); the source tree's
  launch file still defaults to the source tree. With the `launch` library importable (a
  ROS installation) it is the real one, through
  get_launch_description_from_python_launch_file; there is no PyPI wheel of it, so
  otherwise a stand-in with the same names and keyword arguments records what the file
  builds (a misspelt action, module or keyword fails either way).

Prints `ok: ...` per check and `check_install: all checks passed`; exits 1 on the first
failure.
"""

import importlib.util
import os
import shutil
import sys
import tempfile
import types
from pathlib import Path


def check(cond, what):
    if not cond:
        print(f"FAIL: {what}", file=sys.stderr)
        sys.exit(1)
    print(f"ok: {what}")


def same(a, b):
    return Path(a).resolve() == Path(b).resolve()


def inside(path, folder):
    return Path(path).resolve().is_relative_to(Path(folder).resolve())


# --- the stand-in for the launch library ---------------------------------------------
# Keyword arguments each class takes in launch (Jazzy/Kilted), beside the positional
# ones; Action's `condition` is accepted by every action.
ACTION_KW = {"condition"}
SIGNATURES = {
    "LaunchDescription": (1, {"deprecated_reason"}),
    "actions.DeclareLaunchArgument": (1, {"default_value", "description", "choices"} | ACTION_KW),
    "actions.SetEnvironmentVariable": (2, ACTION_KW),
    "actions.ExecuteProcess": (0, {
        "cmd", "prefix", "name", "cwd", "env", "additional_env", "shell", "sigterm_timeout",
        "sigkill_timeout", "emulate_tty", "output", "output_format", "cached_output", "log_cmd",
        "on_exit", "respawn", "respawn_delay", "respawn_max_retries"} | ACTION_KW),
    "conditions.IfCondition": (1, set()),
    "conditions.UnlessCondition": (1, set()),
    "substitutions.LaunchConfiguration": (1, {"default"}),
}


class Recorded:
    """What one launch class was called with."""

    def __init__(self, kind, args, kwargs):
        self.kind, self.args, self.kwargs = kind, args, kwargs

    def __repr__(self):
        return f"{self.kind}{self.args}{self.kwargs}"


def stand_in():
    """Modules launch, launch.actions, launch.conditions, launch.substitutions whose
    classes record their arguments and refuse ones the real classes do not take."""
    mods = {"launch": types.ModuleType("launch")}
    for sub in ("actions", "conditions", "substitutions"):
        mods[f"launch.{sub}"] = types.ModuleType(f"launch.{sub}")
        setattr(mods["launch"], sub, mods[f"launch.{sub}"])
    for qual, (npos, kws) in SIGNATURES.items():
        name = qual.rsplit(".", 1)[-1]

        def make(qual=qual, npos=npos, kws=kws, name=name):
            def ctor(*args, **kwargs):
                if len(args) > npos:
                    raise TypeError(f"{name} takes at most {npos} positional arguments, got {len(args)}")
                bad = set(kwargs) - kws
                if bad:
                    raise TypeError(f"{name} got unexpected keyword arguments {sorted(bad)}")
                return Recorded(name, args, kwargs)
            return ctor

        mod = mods["launch"] if "." not in qual else mods[f"launch.{qual.split('.')[0]}"]
        setattr(mod, name, make())
    return mods


def load_with_stand_in(path):
    saved = {k: sys.modules.get(k) for k in ("launch", "launch.actions", "launch.conditions", "launch.substitutions")}
    sys.modules.update(stand_in())
    try:
        spec = importlib.util.spec_from_file_location(f"launch_file_{abs(hash(str(path)))}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        ld = module.generate_launch_description()
    finally:
        for k, v in saved.items():
            if v is None:
                sys.modules.pop(k, None)
            else:
                sys.modules[k] = v
    check(isinstance(ld, Recorded) and ld.kind == "LaunchDescription", f"{path}: generate_launch_description() builds a LaunchDescription")
    entities = ld.args[0]
    defaults = {e.args[0]: e.kwargs.get("default_value") for e in entities if e.kind == "DeclareLaunchArgument"}
    env = {e.args[0]: e.args[1] for e in entities if e.kind == "SetEnvironmentVariable"}
    procs = [e for e in entities if e.kind == "ExecuteProcess"]
    rviz = [p for p in procs if p.kwargs.get("name") == "rviz2"]
    node = [p for p in procs if p.kwargs.get("name") == "fluidrig"]
    check(len(rviz) == 1 and len(node) == 2, "one rviz2 process and the node with and without --record")
    cmd = rviz[0].kwargs["cmd"]
    return {
        "defaults": defaults,
        "env": env,
        "rviz_config": cmd[cmd.index("-d") + 1],
        "node_cwd": [p.kwargs.get("cwd") for p in node],
    }


def load_with_launch(path):
    from launch.actions import DeclareLaunchArgument, ExecuteProcess, SetEnvironmentVariable
    from launch.launch_context import LaunchContext
    from launch.launch_description_sources import get_launch_description_from_python_launch_file
    from launch.utilities import perform_substitutions

    ld = get_launch_description_from_python_launch_file(str(path))
    check(True, f"{path}: loaded by launch's get_launch_description_from_python_launch_file")
    ctx = LaunchContext()
    text = lambda subs: perform_substitutions(ctx, subs) if subs is not None else None
    entities = ld.entities
    defaults = {e.name: text(e.default_value) for e in entities if isinstance(e, DeclareLaunchArgument)}
    env = {text(e.name): text(e.value) for e in entities if isinstance(e, SetEnvironmentVariable)}
    procs = [e for e in entities if isinstance(e, ExecuteProcess)]
    rviz = [p for p in procs if text(p.name) == "rviz2"]
    node = [p for p in procs if text(p.name) == "fluidrig"]
    check(len(rviz) == 1 and len(node) == 2, "one rviz2 process and the node with and without --record")
    cmd = [text(c) for c in rviz[0].cmd]
    return {
        "defaults": defaults,
        "env": env,
        "rviz_config": cmd[cmd.index("-d") + 1],
        "node_cwd": [text(p.cwd) if p.cwd is not None else None for p in node],
    }


def main():
    prefix, repo, version = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
    check(str(prefix) in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep), f"AMENT_PREFIX_PATH holds {prefix}")

    from ament_index_python.packages import (get_package_prefix, get_package_share_directory,
                                             get_packages_with_prefixes)
    from ament_index_python.resources import get_resource
    share = Path(get_package_share_directory("fluidrig"))
    check(same(share, prefix / "share" / "fluidrig"), f"get_package_share_directory('fluidrig') = {share}")
    check(same(get_package_prefix("fluidrig"), prefix), f"get_package_prefix('fluidrig') = {prefix}")
    check(same(get_packages_with_prefixes()["fluidrig"], prefix), "fluidrig is among get_packages_with_prefixes()")
    content, res_prefix = get_resource("packages", "fluidrig")
    check(content == "" and same(res_prefix, prefix), "its marker in resource_index/packages is empty")
    launch_file = share / "launch" / "fluidrig.launch.py"
    check(launch_file.is_file(), f"the launch file is at {launch_file} (what `ros2 launch fluidrig fluidrig.launch.py` opens)")
    exe = prefix / "lib" / "fluidrig" / "fluidrig"
    check(exe.is_file() and os.access(exe, os.X_OK), f"the executable is at {exe} (what `ros2 run fluidrig fluidrig` runs)")

    from catkin_pkg.package import parse_package
    pkg = parse_package(str(share / "package.xml"))
    check(pkg.name == "fluidrig" and pkg.package_format == 3, "the installed package.xml parses as format 3, name fluidrig")
    check(pkg.version == version, f"its version {pkg.version} is the crate's {version}")
    check(pkg.get_build_type() == "cargo", "its build type is cargo")

    try:
        import launch  # noqa: F401  (only in a ROS installation; no PyPI wheel)
        load = load_with_launch
        print("check_install: using the launch library from", os.path.dirname(launch.__file__))
    except ImportError:
        load = load_with_stand_in
        print("check_install: no launch library (no wheel on PyPI): using the stand-in")

    got = load(launch_file)
    d = got["defaults"]
    check(same(d["binary"], exe), f"installed: default binary {d['binary']}")
    for name in ("scene", "params"):
        check(inside(d[name], share) and Path(d[name]).is_file(), f"installed: default {name} {d[name]} is in the share folder")
    check(inside(got["rviz_config"], share) and Path(got["rviz_config"]).is_file(), f"installed: rviz view {got['rviz_config']}")
    for var in ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE"):
        check(inside(got["env"][var], share) and Path(got["env"][var]).is_file(), f"installed: {var} {got['env'][var]}")
    check(got["node_cwd"] == [None, None], "installed: the node runs in the caller's folder")
    check(d["rviz"] == "true" and d["record"] == "false", "rviz on, recording off by default")

    # A copy outside the prefix still defaults to the prefix: the files come through the
    # index, not from beside the launch file.
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "share" / "fluidrig" / "launch" / "fluidrig.launch.py"
        copy.parent.mkdir(parents=True)
        shutil.copy(launch_file, copy)
        d = load(copy)["defaults"]
        check(same(d["binary"], exe) and inside(d["scene"], share) and inside(d["params"], share),
              "a copy of the launch file elsewhere finds the installed files through the ament index")

    src = load(repo / "launch_scripts" / "fluidrig.launch.py")
    d = src["defaults"]
    check(same(d["binary"], repo / "target" / "release" / "fluidrig"), "source tree: default binary target/release/fluidrig")
    check(same(d["scene"], repo / "config" / "scenes" / "dam_break_floating_body_dfsph.yaml")
          and same(d["params"], repo / "config" / "params" / "fluidrig.yaml"), "source tree: default scene and params")
    check(same(src["rviz_config"], repo / "launch_scripts" / "fluidrig.rviz"), "source tree: rviz view in launch_scripts/")
    check(all(c is not None and same(c, repo) for c in src["node_cwd"]), "source tree: the node runs in the repository root")
    print("check_install: all checks passed")


if __name__ == "__main__":
    main()
