# A real DEM: the Christmas Island tile of the SPSO benchmark (duongpm/SPSO, BSD-style licence),
# 1045 x 879 cells of 5 m in GDA94 / MGA zone 48 (EPSG:28348), heights 49-296 m.  The local map
# frame starts at the centre of the south-west cell (about 10.509 S, 105.610 E): x east 0..5220 m,
# y north 0..4390 m, z = height above the DEM's datum (mean sea level).
#
# The raster is not shipped with the package.  `path` is looked up relative to this file and then
# in every folder of the AGWO_DATA_DIR environment variable, e.g.
#   export AGWO_DATA_DIR=/path/to/shared/data      # the folder that holds ChrismasTerrain.tif
# (an absolute path, ${VARIABLE}/file.tif or package://<package>/<file> also work).
#
# Start and goal are given as WGS 84 lat/lon and altitude, about 90 m above the ground and 5.2 km
# apart.  A threat peak and a no-fly cylinder sit on the straight line, and a cone threat beside
# it.  The 450 m service ceiling is below both threat summits (700 m, 650 m), so the UAV cannot
# climb over them: it has to weave between or around them, trading track length against time in
# the threat band (eq. 7), which makes the threats matter in the fitness (Table 5 benchmark).
name: christmas
description: >-
  Christmas Island DEM (5 m cells): south-west lowland to the north-east ridge, 5.2 km, with a
  threat peak and a no-fly cylinder on the direct line and a cone threat beside it, all below a
  450 m ceiling that keeps the UAV from climbing over the threats.
terrain:
  type: raster
  path: ChrismasTerrain.tif
h_min: 20                # keep at least 20 m above the DEM (eq. 1)
peaks:                   # eq. 2, heights are altitudes in the DEM's datum
  - {x: 2900, y: 2300, height: 700, sigma_x: 300, sigma_y: 300}
cones:                   # base_z defaults to the DEM + h_min at the axis
  - {x: 1700, y: 1200, apex_z: 650, base_radius: 350}
no_fly:
  - {x: 3800, y: 3000, radius: 250}
start_geo: [-10.504446, 105.615152, 225.0]   # local (600, 500), DEM 134.6 m
goal_geo: [-10.475431, 105.652558, 343.0]    # local (4700, 3700), DEM 252.6 m
weights: {fuel: 1, threat: 10, fuel_per_km: 1}
d_t_min: 10
d_t_max: 150
optimizer:
  # the algorithm is the product default (route-seeded AGWO_2R)
  pop_size: 30
  max_iter: 300
  seed: 1
limits:
  max_climb_deg: 30
  ceiling_m: 450
