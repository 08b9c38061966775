# Parameters of the agwo_planner planner node (executable planner_node, node name agwo_planner).
#   ros2 run agwo_planner planner_node --ros-args --params-file config/planner.yaml
#   ros2 run agwo_planner planner_node --ros-args -r __ns:=/uav1 --params-file config/planner.yaml
# Keyed '/**' (any node name, any namespace), so a namespace or a renamed node still reads
# it; pass it to the planner node only (e.g. the launch file's params_file).
# Every parameter is declared with a description and range (ros2 param describe ...).
# Floats must be written with a decimal point (10.0, not 10): ROS parameters are typed.
# Optional planner settings use sentinels: seed -1 = new seed per plan; 0 = off for
# time_budget_s, max_nfev, max_climb_deg, max_turn_deg, max_agl_m and ceiling_m.
/**:
  ros__parameters:
    # --- node (read-only: autostart, frame_id, diagnostics_period_s)
    autostart: true                 # configure + activate without a lifecycle manager
    frame_id: map                   # ENU frame of map, goals, starts and the plan
    diagnostics_period_s: 1.0
    replan_on_map_update: true      # warm-started replan when a new map makes the path unsafe
    # Published Path: poses are vertices of the verified dense path about path_spacing_m
    # apart (0 = one terrain cell; range 0..1e6 m), at most max_path_poses (2..100000) of
    # them; the decimated polyline is verified again before it is published.
    path_spacing_m: 0.0
    max_path_poses: 5000

    # --- map topic interpretation
    # auto: a grid of only -1, 0 and values >= occupied_threshold (map_server) is occupancy,
    # anything else elevation; occupancy derives default_altitude_agl_m, d_t_min, d_t_max,
    # z_margin_m and search_margin_m from the map size unless set here or with -p.
    map_mode: auto                  # auto | elevation (0..100 -> metres) | occupancy
    elevation_scale_m: 10.0         # metres per OccupancyGrid value step
    elevation_offset_m: 0.0         # height of value 0 (or the flat ground in occupancy mode)
    occupied_threshold: 65          # occupancy mode: values >= this are not flyable
    allow_unknown: false            # occupancy mode: unknown (-1) cells flyable?
    elevation:                      # sensor_msgs/Image 32FC1 on topic elevation
      resolution: 0.0               # 0 = same geometry as the map
      origin_x: 0.0
      origin_y: 0.0
      flip_rows: false              # true if image row 0 is the northern row

    # --- files instead of topics (read-only; loaded at configure)
    dem_path: ''                    # GeoTIFF or any raster GDAL reads
    dem_resolution_m: 0.0           # resample the DEM (0 = native)
    scenario_path: ''               # scenario YAML, e.g. .../share/agwo_planner/config/scenarios/paper.yaml
    h_min_m: 0.0                    # eq. 1 minimum altitude added to map heights
    default_altitude_agl_m: 100.0   # z = 0 goals/starts fly this high above the terrain

    # --- start: auto = latest start_pose/odom, else scenario start, else start_x/y/z
    start_source: auto              # auto | topic | parameters | scenario
    start_x: 0.0
    start_y: 0.0
    start_z: 0.0                    # 0 = default_altitude_agl_m above the terrain

    # --- threats (eq. 2 Gaussian peaks, each also a cone threat) and no-fly cylinders;
    # flattened lists of equal length, e.g. x: [4000.0, 6500.0]
    threats:
      x: []
      y: []
      height: []
      sigma: []
    no_fly:
      x: []
      y: []
      radius: []
      z_min: []                     # empty = unbounded
      z_max: []

    # --- planner (PlannerConfig)
    algorithm: agwo2r               # product default; agwo3 is the paper's AGWO
    preset: corrected
    pop_size: 30
    max_iter: 500
    seed: -1
    time_budget_s: 10.0
    max_nfev: 0
    n_waypoints: 0                  # 0 = from the route's shape (8 with seeding: none)
    encoding: auto                  # auto | stations | free3d
    fuel_weight: 1.0
    threat_weight: 10.0
    fuel_per_km: 1.0
    d_t_min: 10.0
    d_t_max: 300.0
    max_climb_deg: 0.0
    max_turn_deg: 0.0
    max_agl_m: 0.0
    ceiling_m: 0.0
    search_samples: 64
    search_margin_m: 15.0
    candidates_to_verify: 8
    repair_rounds: 1
    z_margin_m: 200.0
    seeding: route                  # route (corridors, NO_ROUTE at once) | none (paper)
    n_routes: 3
    route_cells: 40000
    seed_share: 0.5
    polish: auto                    # auto (cmaes when seeded) | cmaes | powell | off
    polish_nfev: 2000
    stall_iter: 75                  # seeded searches: stop after 75 iterations without progress
    stall_tol: 1.0e-05
    seeded_iter_share: 0.2          # seeded searches run 0.2 x max_iter, then the polish
