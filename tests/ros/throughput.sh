#!/usr/bin/env bash
# ROS throughput benchmark (not a test): the node publishes a paused N-particle tank's
# cloud again and again at HZ per wall second; an rclpy subscriber (the documented Fast
# DDS buffer setting from env.sh) counts what arrives. Runs in a private netns.
#   tests/ros/throughput.sh POINTS HZ SECONDS [MAX_POINTS]
# e.g. tests/ros/throughput.sh 100000 20 20; tests/ros/throughput.sh 1000000 2 30 100000
set -euo pipefail
N=$1 HZ=$2 SECS=$3 MAXP=${4:-$1}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
cd "$ROOT"
VENV=${VENV:-$ROOT/target/ros-venv}
bash tests/ros/setup_venv.sh "$VENV" >/dev/null
OUT=$(mktemp -d)
# A still tank of N particles: 1 m x 1 m, spacing 1 cm, N / 10^4 layers deep.
H=$(python3 -c "print(round($N / 1e4 * 0.01, 4))")
cat >"$OUT/tank.yaml" <<YAML
name: throughput_tank
container: { size_m: [1.0, 1.0, $(python3 -c "print($H + 0.1)")], open_top: true }
fluid_blocks: [ { min_m: [0.0, 0.0, 0.0], max_m: [1.0, 1.0, $H] } ]
solver: { particle_radius_m: 0.005, support_radius_factor: 4.0, speed_of_sound_m_s: auto, viscosity_alpha: 0.02 }
time_stepping: { mode: global_cfl, dt_min_s: 1.0e-7, dt_max_s: 1.0e-3 }
duration_s: 1.0
YAML
cat >"$OUT/run.sh" <<RUN
set -euo pipefail
source "$VENV/env.sh"
"${FLUIDRIG:-$ROOT/target/release/fluidrig}" run "$OUT/tank.yaml" --republish-hz $HZ --ros-args -p start_paused:=true -p max_points:=$MAXP -p point_fields:=speed >"$OUT/node.log" 2>&1 &
NODE=\$!
"$VENV/bin/python" "$ROOT/tests/ros/throughput.py" $SECS $HZ
kill -INT \$NODE; wait \$NODE || true
tail -2 "$OUT/node.log"
RUN
bash tests/ros/in_netns.sh bash "$OUT/run.sh"
