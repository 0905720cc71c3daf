"""Starts fluidrig with a params file, rviz2 with the saved view, and optionally the
node's own rosbag2 (MCAP) recording of its topics (`fluidrig run --record`: every frame,
exactly the bytes it publishes, no DDS in between; `ros2 bag play` and `fluidrig replay`
read it).

    ros2 launch launch_scripts/fluidrig.launch.py
    ros2 launch launch_scripts/fluidrig.launch.py scene:=config/scenes/floating_box.yaml record:=true bag:=runs/box
    ros2 launch launch_scripts/fluidrig.launch.py rviz:=false binary:=/path/to/fluidrig

Run from the repository root (paths are relative to it), after `cargo build --release`.
Every process gets the Fast DDS profile for large messages (launch_scripts/fastdds_large_messages.xml):
without it a 100k-point cloud arrives at 1-4 Hz with losses (the OS's default UDP buffers).
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, SetEnvironmentVariable
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def generate_launch_description():
    binary = LaunchConfiguration("binary")
    scene = LaunchConfiguration("scene")
    params = LaunchConfiguration("params")
    return LaunchDescription([
        DeclareLaunchArgument("binary", default_value=os.path.join(ROOT, "target", "release", "fluidrig"),
                              description="the fluidrig executable"),
        DeclareLaunchArgument("scene", default_value=os.path.join(ROOT, "config", "scenes", "dam_break_floating_body_dfsph.yaml"),
                              description="scene file (YAML)"),
        DeclareLaunchArgument("params", default_value=os.path.join(ROOT, "config", "params", "fluidrig.yaml"),
                              description="node parameters (ros__parameters)"),
        DeclareLaunchArgument("rviz", default_value="true", description="start rviz2 with launch_scripts/fluidrig.rviz"),
        DeclareLaunchArgument("record", default_value="false", description="record the node's topics (rosbag2, MCAP)"),
        DeclareLaunchArgument("bag", default_value="fluidrig_bag", description="new folder for the recording"),
        SetEnvironmentVariable("FASTRTPS_DEFAULT_PROFILES_FILE", os.path.join(HERE, "fastdds_large_messages.xml")),
        SetEnvironmentVariable("FASTDDS_DEFAULT_PROFILES_FILE", os.path.join(HERE, "fastdds_large_messages.xml")),
        # SIGINT first: the node shuts down cleanly on it (and closes its recording).
        ExecuteProcess(
            cmd=[binary, "run", scene, "--ros-args", "--params-file", params],
            cwd=ROOT, output="screen", name="fluidrig", sigterm_timeout="10",
            condition=UnlessCondition(LaunchConfiguration("record")),
        ),
        ExecuteProcess(
            cmd=[binary, "run", scene, "--record", LaunchConfiguration("bag"), "--ros-args", "--params-file", params],
            cwd=ROOT, output="screen", name="fluidrig", sigterm_timeout="10",
            condition=IfCondition(LaunchConfiguration("record")),
        ),
        ExecuteProcess(
            cmd=["rviz2", "-d", os.path.join(HERE, "fluidrig.rviz"), "--ros-args", "-p", "use_sim_time:=true"],
            output="screen", name="rviz2", condition=IfCondition(LaunchConfiguration("rviz")),
        ),
    ])
