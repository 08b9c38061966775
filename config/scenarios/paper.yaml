# The UAV path-planning scenario of section VI of "Path Planning of UAV Based on Improved
# Adaptive Grey Wolf Optimization Algorithm" (IEEE Access 2021), rebuilt from its text: the
# paper gives S, G, the weights, d_Tmin/d_Tmax and the optimizer budget, but not its DEM or
# the mountain parameters, so the terrain below is our own (a gentle seeded synthetic DEM and
# seven Gaussian mountains of eq. 2).  Two mountains stand on the straight S-G line, so that
# line runs through the terrain; short detours around them exist, and their fitness
# (1 * length in km + 10 * threat) is about 21.5-22, the magnitude of the paper's Table 5.
#
# Coordinates in metres (the paper uses km): x east, y north, z up, map 0..21 km x 0..20 km.
# agwo_planner/data/scenarios/paper.yaml is the source of truth; config/scenarios/paper.yaml
# is an identical copy for ROS (a test keeps them identical).
name: paper
description: >-
  Paper section VI: S(0, 10, 3) km to G(21, 10, 2) km over a 21 x 20 km map with seven
  Gaussian mountains (3.2-4.5 km high), two of them blocking the straight line.
terrain:
  type: synthetic        # eq. 1 f(x, y): rolling hills between 100 and 400 m
  size: [21000, 20000]
  cell: 100
  seed: 2021
  base_m: 100
  relief_m: 300
  feature_m: 2500
h_min: 0                 # the paper folds the minimum altitude into the elevation
peaks:                   # eq. 2: centre (x, y), height h_i, slopes x_si, y_si
  - {x: 4000, y: 13500, height: 3400, sigma_x: 1200, sigma_y: 1400}
  - {x: 6500, y: 9300, height: 4200, sigma_x: 1800, sigma_y: 1600}    # on the S-G line
  - {x: 10500, y: 5000, height: 3800, sigma_x: 1500, sigma_y: 2000}
  - {x: 11500, y: 13800, height: 4500, sigma_x: 2000, sigma_y: 2500}
  - {x: 15500, y: 10600, height: 3900, sigma_x: 1400, sigma_y: 1500}   # on the S-G line
  - {x: 18500, y: 5500, height: 3200, sigma_x: 1000, sigma_y: 1500}
  - {x: 19000, y: 15500, height: 3600, sigma_x: 1300, sigma_y: 1200}
start: [0, 10000, 3000]      # S(0, 10, 3) km
goal: [21000, 10000, 2000]   # G(21, 10, 2) km
weights: {fuel: 1, threat: 10, fuel_per_km: 1}
d_t_min: 10
d_t_max: 300
optimizer:
  # the paper's budget; the algorithm is the product default (route-seeded AGWO_2R):
  # add `algorithm: agwo3` and `seeding: none` for the paper's own method
  pop_size: 30
  max_iter: 500
  seed: 1
limits:
  # A service ceiling below the tallest summits (3.8-4.5 km), so the UAV has to thread
  # between the mountains as in the paper's Figures 7-8 instead of climbing over them.
  ceiling_m: 3500
