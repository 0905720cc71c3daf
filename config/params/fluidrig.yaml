# fluidrig's node parameters (all of them, at their defaults). Use with
#   fluidrig run --ros-args --params-file config/params/fluidrig.yaml
# `/**` matches the node under any name or namespace.
/**:
  ros__parameters:
    scene: config/scenes/dam_break_floating_body_dfsph.yaml  # read at start; set it to load another scene
    publish_rate: 30.0          # frames per simulated second
    clock_rate: 100.0           # /clock messages per simulated second (every step when steps are longer)
    point_fields: [speed]       # extra float32 fields after x, y, z: speed, pressure, density
    reliability: reliable       # or best_effort (start only)
    max_points: 100000          # points per PointCloud2 message
    oversize: split             # split a larger cloud into several messages, or decimate it
    real_time_factor: 1.0       # 1 paces to the wall clock, 0 runs as fast as it can
    start_paused: false         # start only
    world_frame: world
    max_memory_gib: 0.0         # memory budget of the scene and spawned bodies; 0: half the memory available
    spawn_roots: []             # folders spawned URDFs may read, besides the scene's package paths and AMENT_PREFIX_PATH (start only)
