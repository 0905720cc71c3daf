# What the ROS test scripts share; each sources it from the repository root
# (`source tests/ros/lib.sh`).

# wait_for FILE TEXT SECONDS: until FILE holds TEXT; after SECONDS, says so with the
# file's content and fails.
wait_for() {
    for _ in $(seq 1 $(( $3 * 10 ))); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
    echo "$(basename "$0"): no '$2' in $1 after $3 s:"; cat "$1"; return 1
}
