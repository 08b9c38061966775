# Parameters of the MAVLink mission bridge (executable mission_bridge, node name mission_bridge).
#   ros2 run agwo_planner mission_bridge --ros-args --params-file config/mission_bridge.yaml
# Keyed on /** so that it applies whatever the node's name and namespace (-r __ns:=/uav1).
# Every parameter is declared with a description and range (ros2 param describe ...).
# Floats must be written with a decimal point (10.0, not 10): ROS parameters are typed.
# The terrain and verification parameters have the planner's names and meaning: give the
# bridge the same terrain as the planner (scenario_path / dem_path, or the map topic).
/**:
  ros__parameters:
    # --- behaviour
    autostart: true                 # configure and activate at start-up (false: a lifecycle
                                    # manager drives it)
    auto_upload: false              # true: upload every verified plan; false: on ~/upload only
    allow_unverified: false         # upload without any terrain to verify against (warns)
    planner_status_topic: /agwo_planner/status   # '' = do not check the planner status
    planner_status_timeout_s: 2.0   # a Path waits this long for its succeeded planner status
    diagnostics_period_s: 1.0

    # --- georeference: origin_source auto = origin.* if any is non-zero, else the
    # scenario's / DEM's georeference
    origin_source: auto             # auto | parameters | terrain
    origin:
      lat: 0.0
      lon: 0.0
      alt: 0.0                      # altitude (AMSL) of map z = 0: absolute = origin.alt + z
    # home before the vehicle reports its own (at upload the vehicle's HOME_POSITION is used)
    home_alt_source: auto           # auto (origin.alt + terrain at start) | origin | parameter
    home_alt_m: 0.0                 # AMSL
    max_home_offset_m: 10.0         # vehicle home farther from the Path's start: upload refused
    allow_home_offset: false        # ... unless true (takeoff there and first leg verified)

    # --- mission
    autopilot: ardupilot            # ardupilot (home at seq 0) | px4
    alt_frame: relative             # relative | absolute | terrain (ArduPilot only)
    end_action: return              # return (planned, verified return path, then land; default)
                                    # | rtl (only when the RTL climb, leg home and descent
                                    # verify) | land (at the goal) | none (hold at the goal)
    rtl_alt_m: 15.0                 # RTL altitude before the vehicle reports RTL_ALT
    speed_m_s: 0.0                  # DO_CHANGE_SPEED; 0 = none
    takeoff_alt_m: 0.0              # 0 = the first waypoint's height above home
    max_items: 200                  # mission items in all (a return segment doubles them)
    max_deviation_h_m: 10.0         # thinning: Path within 10 m horizontally of the legs
    max_deviation_v_m: 5.0          # ... and 5 m vertically
    envelope_h_m: 5.0               # track envelope verified around every leg (SITL: 3.1 m)
    envelope_v_m: 1.0               # (SITL: 0.2 m)
    cost_tolerance: 0.01            # mission eq. 4 cost at most 1 % above the Path's

    # --- link (pymavlink)
    connection_url: udpout:127.0.0.1:14550
    target_system: 0                # 0 = the first autopilot heard
    target_component: 1             # 0 = any
    clear_first: false              # MISSION_CLEAR_ALL before each upload
    set_current_and_start: false    # MAV_CMD_MISSION_START after the upload: the vehicle flies!
    verify_download: true           # read the mission back and compare item by item
    timeout_s: 1.5
    item_timeout_s: 1.5
    download_item_timeout_s: 0.25
    retries: 5
    attempts: 3
    heartbeat_timeout_s: 10.0

    # --- terrain to verify against (read-only files, loaded at start-up) ...
    frame_id: map
    scenario_path: ''
    dem_path: ''
    dem_resolution_m: 0.0
    h_min_m: 0.0
    # ... or the planner's map / elevation topics, read as the planner reads them
    map_mode: auto                  # auto (occupancy if every known cell is 0 or >= threshold;
                                    # then d_t_min, d_t_max from the map size, as the planner)
                                    # | elevation | occupancy
    elevation_scale_m: 10.0
    elevation_offset_m: 0.0
    occupied_threshold: 65
    allow_unknown: false
    elevation:
      resolution: 0.0
      origin_x: 0.0
      origin_y: 0.0
      flip_rows: false
    # threats and no-fly cylinders given to the planner as parameters
    threats:
      x: []
      y: []
      height: []
      sigma: []
    no_fly:
      x: []
      y: []
      radius: []
      z_min: []
      z_max: []

    # --- verification (a scenario file sets those still at their defaults)
    d_t_min: 10.0                   # required terrain clearance
    d_t_max: 300.0                  # eq. 7 threat distance
    fuel_weight: 1.0                # eq. 4 weights (mission cost vs the Path's)
    threat_weight: 10.0
    fuel_per_km: 1.0
    algorithm: agwo2r               # planner settings of the return path (end_action return)
    pop_size: 30
    max_iter: 500
    seed: -1                        # -1 = drawn per return plan (a scenario sets its own)
    max_climb_deg: 0.0              # 0 = no limit
    max_turn_deg: 0.0
    max_agl_m: 0.0
    ceiling_m: 0.0
