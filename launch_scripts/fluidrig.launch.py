"""Starts fluidrig with a params file, rviz2 with the saved view, and optionally the
node's own rosbag2 (MCAP) recording of its topics (`fluidrig run --record`: every frame,
exactly the bytes it publishes, no DDS in between; `ros2 bag play` and `fluidrig replay`
read it).

Installed (tools/install.sh PREFIX, with PREFIX on AMENT_PREFIX_PATH):

    ros2 launch fluidrig fluidrig.launch.py
    ros2 launch fluidrig fluidrig.launch.py scene:=/path/to/scene.yaml record:=true bag:=runs/box

From the source tree, after `cargo build --release`:

    ros2 launch launch_scripts/fluidrig.launch.py
    ros2 launch launch_scripts/fluidrig.launch.py scene:=config/scenes/floating_box.yaml record:=true bag:=runs/box
    ros2 launch launch_scripts/fluidrig.launch.py rviz:=false binary:=/path/to/fluidrig

The defaults come from where this file lies: beside config/ in the source tree (paths
relative to the repository root, which is also the node's working folder), else from the
package's share folder found through the ament index (get_package_share_directory), the
binary from PREFIX/lib/fluidrig, and the working folder is the one ros2 launch was started
in (a relative bag:= lands there). Every process gets the Fast DDS profile for large
messages (fastdds_large_messages.xml): without it a 100k-point cloud arrives at 1-4 Hz
with losses (the OS's default UDP buffers).
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, SetEnvironmentVariable
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE = "fluidrig"


def source_tree():
    """The repository root when this file is launch_scripts/ of a source tree, else None."""
    root = os.path.dirname(HERE)
    is_tree = os.path.basename(HERE) == "launch_scripts" and os.path.isfile(os.path.join(root, "Cargo.toml"))
    return root if is_tree else None


def installed_share():
    """The package's share folder through the ament index; if the index does not know the
    package (or ament_index_python is missing), the share folder this file lies in
    (PREFIX/share/fluidrig/launch)."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:
        return os.path.dirname(HERE)
    try:
        return get_package_share_directory(PACKAGE)
    except PackageNotFoundError:
        return os.path.dirname(HERE)


def layout():
    """Where the default binary, scene, params, rviz view and DDS profile are, and the
    node's working folder (None: the launching shell's)."""
    root = source_tree()
    if root is not None:
        return {
            "binary": os.path.join(root, "target", "release", "fluidrig"),
            "scene": os.path.join(root, "config", "scenes", "dam_break_floating_body_dfsph.yaml"),
            "params": os.path.join(root, "config", "params", "fluidrig.yaml"),
            "rviz": os.path.join(HERE, "fluidrig.rviz"),
            "dds": os.path.join(HERE, "fastdds_large_messages.xml"),
            "cwd": root,
        }
    share = installed_share()
    prefix = os.path.dirname(os.path.dirname(share))
    return {
        "binary": os.path.join(prefix, "lib", PACKAGE, "fluidrig"),
        "scene": os.path.join(share, "config", "scenes", "dam_break_floating_body_dfsph.yaml"),
        "params": os.path.join(share, "config", "params", "fluidrig.yaml"),
        "rviz": os.path.join(share, "rviz", "fluidrig.rviz"),
        "dds": os.path.join(share, "config", "fastdds_large_messages.xml"),
        "cwd": None,
    }


def generate_launch_description():
    paths = layout()
    binary = LaunchConfiguration("binary")
    scene = LaunchConfiguration("scene")
    params = LaunchConfiguration("params")
    return LaunchDescription([
        DeclareLaunchArgument("binary", default_value=paths["binary"], description="the fluidrig executable"),
        DeclareLaunchArgument("scene", default_value=paths["scene"], description="scene file (YAML)"),
        DeclareLaunchArgument("params", default_value=paths["params"],
                              description="node parameters (ros__parameters)"),
        DeclareLaunchArgument("rviz", default_value="true", description="start rviz2 with the saved view (fluidrig.rviz)"),
        DeclareLaunchArgument("record", default_value="false", description="record the node's topics (rosbag2, MCAP)"),
        DeclareLaunchArgument("bag", default_value="fluidrig_bag", description="new folder for the recording"),
        SetEnvironmentVariable("FASTRTPS_DEFAULT_PROFILES_FILE", paths["dds"]),
        SetEnvironmentVariable("FASTDDS_DEFAULT_PROFILES_FILE", paths["dds"]),
        # SIGINT first: the node shuts down cleanly on it (and closes its recording).
        ExecuteProcess(
            cmd=[binary, "run", scene, "--ros-args", "--params-file", params],
            cwd=paths["cwd"], output="screen", name="fluidrig", sigterm_timeout="10",
            condition=UnlessCondition(LaunchConfiguration("record")),
        ),
        ExecuteProcess(
            cmd=[binary, "run", scene, "--record", LaunchConfiguration("bag"), "--ros-args", "--params-file", params],
            cwd=paths["cwd"], output="screen", name="fluidrig", sigterm_timeout="10",
            condition=IfCondition(LaunchConfiguration("record")),
        ),
        ExecuteProcess(
            cmd=["rviz2", "-d", paths["rviz"], "--ros-args", "-p", "use_sim_time:=true"],
            output="screen", name="rviz2", condition=IfCondition(LaunchConfiguration("rviz")),
        ),
    ])
