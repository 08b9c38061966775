# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Elevation rasters (GeoTIFF or anything GDAL reads) as a :class:`Grid` in a local metric frame.

:func:`load_raster` reads one band through rasterio and returns a :class:`RasterDEM`:
the grid plus a :class:`GeoReference` that converts between the local frame and
latitude/longitude.

The local frame is a shifted copy of a projected CRS in metres: node ``(0, 0)`` is
the centre of the south-west cell, ``x = (E - E0) * unit_m`` grows east,
``y = (N - N0) * unit_m`` grows north, and rows are flipped so that row 0 is the
south edge (the :class:`Grid` convention).  ``z`` is the raster value times
``height_scale``: an altitude in the DEM's own vertical datum (for most DEMs
metres above mean sea level), so the geodetic origin is ``(lat, lon, 0)``.

* Projected CRS in metres: the cells are used as they are (no resampling).
* Projected CRS in other linear units (feet, US survey feet): coordinates are
  converted to metres with the CRS's unit factor; heights are assumed to be in
  metres unless ``height_scale`` says otherwise (0.3048 for feet).
* Geographic CRS (EPSG:4326, EPSG:4283 ...): reprojected with ``rasterio.warp``
  to the WGS 84 UTM zone of the raster centre (an azimuthal equidistant CRS
  centred on the raster beyond 84 degrees of latitude) at about the source
  resolution; the slivers without data along the reprojected edges are trimmed.
* Rotated or sheared geotransforms: warped to a north-up grid in the same CRS.
* ``target_resolution``: resampled to that cell size in metres.  When that
  coarsens the grid, the default resampling is ``max``: every coarse cell keeps the
  highest source cell it covers, so clearance measured on the coarse grid is never
  optimistic (bilinear or average resampling would shave ridges and peaks).

No-data cells (the band's nodata value, its mask, NaN) are filled with the nearest
valid cell (or the minimum/maximum valid height) and counted in
``RasterDEM.nodata_filled``.  Latitude/longitude are WGS 84 (EPSG:4326), as GNSS
receivers and MAVLink report them.
"""

from dataclasses import dataclass, field
import math
import os
from typing import Optional, Tuple, TYPE_CHECKING

from agwo_planner.env.model import Environment, Grid
from agwo_planner.limits import check_grid_cells, MAX_ABS_M, MIN_CELL_M
import numpy as np

if TYPE_CHECKING:
    from rasterio.crs import CRS

# rasterio (~0.1 s) and scipy.ndimage are imported where a raster is read or a CRS is
# parsed, so that importing the package (and planning on a synthetic scenario) skips them.

#: CRS of the latitudes and longitudes taken and returned by :class:`GeoReference`.
GEODETIC_CRS = 'EPSG:4326'

#: Values accepted for ``nodata_fill``.
NODATA_FILLS = ('nearest', 'min', 'max')


@dataclass(frozen=True)
class GeoReference:
    """
    How the local map frame relates to a projected CRS and to latitude/longitude.

    ``x = (E - easting0) * unit_m`` and ``y = (N - northing0) * unit_m``, where
    ``(E, N)`` are coordinates in ``crs``; ``z`` is the altitude in the DEM's
    vertical datum, unchanged.

    Attributes
    ----------
    crs : str
        WKT of the projected CRS the local frame is a shift of (after any reprojection).
    easting0, northing0 : float
        Coordinates in ``crs`` (its own units) of the local origin ``(0, 0)``.
    unit_m : float
        Metres per linear unit of ``crs`` (1 for metre CRSs).
    epsg : int, optional
        EPSG code of ``crs`` when it has one.
    source_crs : str, optional
        WKT of the raster's own CRS (differs from ``crs`` when it was reprojected).
    origin : tuple of float
        Geodetic ``(lat, lon, alt)`` of the local origin ``(0, 0, 0)`` in WGS 84
        degrees; ``alt`` is 0 in the DEM's vertical datum.  Computed, not passed.

    """

    crs: str
    easting0: float
    northing0: float
    unit_m: float = 1.0
    epsg: Optional[int] = None
    source_crs: Optional[str] = None
    origin: Tuple[float, float, float] = field(init=False)
    _crs_obj: 'CRS' = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        from rasterio.crs import CRS
        from rasterio.errors import CRSError

        try:
            crs_obj = CRS.from_user_input(self.crs)
        except CRSError as exc:
            raise ValueError(f'crs is not a valid coordinate reference system: {exc}') from None
        for name in ('easting0', 'northing0', 'unit_m'):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ValueError(f'{name} must be finite, got {value}')
            object.__setattr__(self, name, value)
        if self.unit_m <= 0:
            raise ValueError(f'unit_m must be > 0, got {self.unit_m}')
        object.__setattr__(self, '_crs_obj', crs_obj)
        lat, lon = self.local_to_geo(0.0, 0.0)
        object.__setattr__(self, 'origin', (float(lat), float(lon), 0.0))

    @property
    def crs_string(self):
        """Return ``'EPSG:<code>'`` when the CRS has an EPSG code, else its WKT."""
        return f'EPSG:{self.epsg}' if self.epsg else self.crs

    def local_to_projected(self, x, y):
        """Return the coordinates ``(E, N)`` in ``crs`` of local points ``(x, y)``."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return self.easting0 + x / self.unit_m, self.northing0 + y / self.unit_m

    def projected_to_local(self, easting, northing):
        """Return local ``(x, y)`` in metres of coordinates ``(E, N)`` in ``crs``."""
        e, n = np.broadcast_arrays(np.asarray(easting, dtype=float),
                                   np.asarray(northing, dtype=float))
        return (e - self.easting0) * self.unit_m, (n - self.northing0) * self.unit_m

    def geo_to_local(self, lat, lon):
        """
        Return local ``(x, y)`` in metres of WGS 84 latitudes and longitudes.

        Parameters
        ----------
        lat, lon : array_like
            Degrees, broadcastable shapes; latitude in [-90, 90].

        Returns
        -------
        tuple of numpy.ndarray
            ``(x, y)`` of the broadcast shape (0-d arrays for scalars).

        Raises
        ------
        ValueError
            If a latitude or longitude is not finite or out of range.

        """
        lat, lon = np.broadcast_arrays(np.asarray(lat, dtype=float), np.asarray(lon, dtype=float))
        if not (np.all(np.isfinite(lat)) and np.all(np.isfinite(lon))):
            raise ValueError('lat and lon must be finite')
        if np.any(np.abs(lat) > 90.0):
            raise ValueError(f'lat must be within [-90, 90], got {lat[np.abs(lat) > 90][0]}')
        e, n = _transform_points(GEODETIC_CRS, self._crs_obj, lon, lat)
        return self.projected_to_local(e, n)

    def local_to_geo(self, x, y):
        """
        Return WGS 84 ``(lat, lon)`` in degrees of local points ``(x, y)``.

        Parameters
        ----------
        x, y : array_like
            Local coordinates in metres, broadcastable shapes.

        Returns
        -------
        tuple of numpy.ndarray
            ``(lat, lon)`` of the broadcast shape (0-d arrays for scalars).

        """
        e, n = self.local_to_projected(x, y)
        lon, lat = _transform_points(self._crs_obj, GEODETIC_CRS, e, n)
        return lat, lon


@dataclass(frozen=True)
class RasterDEM:
    """
    A raster loaded by :func:`load_raster`.

    Attributes
    ----------
    grid : Grid
        Elevation in the local metric frame, node ``(0, 0)`` at ``(0, 0)``.
    georef : GeoReference
        Local frame <-> projected CRS <-> latitude/longitude.
    path : str
        The file that was read.
    band : int
        The band that was read (1-based).
    nodata_filled : int
        Number of grid nodes that had no data and were filled.
    source_shape : tuple of int
        ``(rows, cols)`` of the raster file.
    resampling : str, optional
        Resampling used when the grid was warped; None when the cells were read as they are.

    """

    grid: Grid
    georef: GeoReference
    path: str
    band: int = 1
    nodata_filled: int = 0
    source_shape: Tuple[int, int] = (0, 0)
    resampling: Optional[str] = None

    def environment(self, **kwargs):
        """
        Return ``Environment.from_dem`` of this grid with its CRS and geodetic origin.

        Parameters
        ----------
        **kwargs
            ``h_min``, ``peaks``, ``cones``, ``no_fly`` and ``name`` of
            :meth:`Environment.from_dem`.

        Returns
        -------
        Environment
            The fused environment.

        """
        return Environment.from_dem(self.grid, crs=self.georef.crs_string,
                                    geodetic=self.georef.local_to_geo,
                                    origin=self.georef.origin, **kwargs)


def load_raster(path, *, band=1, target_resolution=None, bounds=None, assume_crs=None,
                resampling=None, nodata_fill='nearest', height_scale=1.0):
    """
    Read an elevation raster into a :class:`Grid` in a local metric frame.

    Parameters
    ----------
    path : str or os.PathLike
        Raster file (GeoTIFF or any format GDAL reads).
    band : int
        1-based band holding the elevation.
    target_resolution : float, optional
        Cell size of the returned grid in metres; default the source's own (for
        geographic rasters: about the source cell size, in metres).
    bounds : tuple of float, optional
        ``(left, bottom, right, top)`` in the raster's CRS units (degrees for
        geographic rasters): read only this part (expanded to whole cells).
    assume_crs : str or int, optional
        CRS to use when the file has none (``'EPSG:32648'``, ``32648``, WKT or PROJ
        string); ignored when the file has one.
    resampling : str, optional
        A ``rasterio.enums.Resampling`` name used when warping; default ``max`` when
        ``target_resolution`` coarsens the grid (safe for clearance), else ``bilinear``.
    nodata_fill : str
        How no-data cells are filled: ``'nearest'`` valid cell, or the ``'min'`` or
        ``'max'`` valid height.
    height_scale : float
        Factor from raster values to metres (0.3048 for a DEM in feet).

    Returns
    -------
    RasterDEM
        The grid, its georeference and what was done to the data.

    Raises
    ------
    ValueError
        If the file cannot be read, has no CRS (and no ``assume_crs``) or no
        geotransform, uses an unsupported CRS or unit, has no valid cell, or an
        argument is out of range.  The message names the file.

    """
    path = os.fspath(path)
    band = _int_arg('band', band, 1)
    if target_resolution is not None:
        target_resolution = _float_arg('target_resolution', target_resolution, positive=True)
    if bounds is not None:
        try:
            bounds = tuple(float(b) for b in bounds)
        except (TypeError, ValueError):
            bounds = ()
        if (len(bounds) != 4 or not all(map(math.isfinite, bounds))
                or bounds[0] >= bounds[2] or bounds[1] >= bounds[3]):
            raise ValueError('bounds must be 4 finite numbers (left, bottom, right, top) with '
                             'left < right and bottom < top')
    if resampling is not None:
        resampling = _resampling(resampling)
    if nodata_fill not in NODATA_FILLS:
        raise ValueError(f'nodata_fill must be one of {NODATA_FILLS}, got {nodata_fill!r}')
    height_scale = _float_arg('height_scale', height_scale, positive=True)
    import rasterio
    from rasterio.errors import RasterioError

    try:
        with rasterio.open(path) as ds:
            return _load(ds, path, band, target_resolution, bounds, assume_crs, resampling,
                         nodata_fill, height_scale)
    except RasterioError as exc:
        detail = str(exc)
        if exc.__cause__ is not None:
            detail = f'{detail} ({exc.__cause__})'
        raise ValueError(f'cannot read raster {path!r}: {detail}') from None


def _load(ds, path, band, target_resolution, bounds, assume_crs, resampling, nodata_fill,
          height_scale):
    from rasterio.enums import Resampling
    from rasterio.errors import CRSError, RasterioError
    from rasterio.windows import from_bounds, Window

    if band > ds.count:
        raise ValueError(f'band must be in 1..{ds.count} for raster {path!r}, got {band}')
    src_t = ds.transform
    if src_t.is_identity:
        raise ValueError(f'raster {path!r} has no geotransform (cell size and position unknown)')
    crs = ds.crs
    if crs is None or not crs.to_wkt():
        if assume_crs is None:
            raise ValueError(f'raster {path!r} has no coordinate reference system; pass '
                             'assume_crs (e.g. "EPSG:32648") if you know it')
        crs = parse_crs(assume_crs, 'assume_crs')
    if crs.is_geographic:
        unit = 1.0
    elif crs.is_projected:
        try:
            unit_name, unit = crs.linear_units_factor
        except CRSError:
            raise ValueError(f'raster {path!r}: the linear unit of its CRS is unknown') from None
        if not (math.isfinite(unit) and unit > 0):
            raise ValueError(f'raster {path!r}: unsupported linear unit {unit_name!r}')
    else:
        raise ValueError(f'raster {path!r}: CRS {crs.to_string()!r} is neither projected nor '
                         'geographic')
    rectilinear = src_t.b == 0 and src_t.d == 0 and src_t.a > 0
    window = Window(0, 0, ds.width, ds.height)
    if bounds is not None:
        if not rectilinear:
            raise ValueError(f'raster {path!r}: bounds are not supported for rotated rasters')
        wanted = from_bounds(*bounds, transform=src_t)
        wanted = wanted.round_offsets(op='floor').round_lengths(op='ceil')
        try:
            window = wanted.intersection(window)
        except RasterioError:
            window = None
        if window is None or window.width < 2 or window.height < 2:
            raise ValueError(f'bounds {bounds} do not cover at least 2 x 2 cells of raster '
                             f'{path!r} (its bounds are {tuple(ds.bounds)})')
    # every size check uses the metadata only: nothing is read before the grid is known to fit
    _check_extent(src_t, window, crs, unit, path)
    check_grid_cells(int(window.height), int(window.width), f'raster {path!r}',
                     '; crop it with bounds, or make a coarser copy first (gdalwarp -tr '
                     '<cell> -r max)')
    data = ds.read(band, window=window, masked=True).astype(np.float64)
    win_t = ds.window_transform(window)
    heights = np.ma.filled(data, np.nan)
    heights[~np.isfinite(heights)] = np.nan
    heights *= height_scale
    if not np.any(np.isfinite(heights)):
        raise ValueError(f'raster {path!r} band {band} has no valid cells (all no-data)')
    rows, cols = heights.shape
    dst_crs = local_metric_crs(crs, win_t, rows, cols) if crs.is_geographic else crs
    native = _native_resolution_m(win_t, crs, dst_crs, unit, rows, cols)
    coarser = target_resolution is not None and target_resolution > native * (1 + 1e-9)
    warp = crs.is_geographic or not rectilinear or (
        target_resolution is not None and abs(target_resolution - native) > 1e-9 * native)
    used = None
    dst_t = win_t
    if warp:
        used = resampling or (Resampling.max if coarser else Resampling.bilinear)
        if crs.is_geographic:
            unit = 1.0
        heights, dst_t = _warp(heights, win_t, crs, dst_crs, unit, target_resolution or native,
                               used, path)
    if dst_t.e < 0:                      # north-up: row 0 is the north edge, flip it
        heights = heights[::-1]
        e0, n0 = dst_t @ (0.5, heights.shape[0] - 0.5)
    else:
        e0, n0 = dst_t @ (0.5, 0.5)
    heights, filled = _fill_nodata(np.ascontiguousarray(heights), nodata_fill)
    grid = Grid(heights, 0.0, 0.0, abs(dst_t.a) * unit, abs(dst_t.e) * unit)
    georef = GeoReference(dst_crs.to_wkt(), e0, n0, unit, dst_crs.to_epsg(), crs.to_wkt())
    return RasterDEM(grid, georef, path, band, filled, (ds.height, ds.width),
                     used.name if used is not None else None)


def _warp(heights, src_t, src_crs, dst_crs, unit, resolution_m, resampling, path):
    """Warp ``heights`` (rows as in the file) to a north-up grid in ``dst_crs``."""
    from rasterio.enums import Resampling
    from rasterio.transform import Affine, array_bounds
    from rasterio.warp import reproject, transform_bounds

    rows, cols = heights.shape
    rotated = not (src_crs == dst_crs and src_t.b == 0 and src_t.d == 0)
    if src_crs == dst_crs:
        corners = np.array([src_t @ (c, r) for c in (0, cols) for r in (0, rows)])
        left, bottom = corners.min(axis=0)
        right, top = corners.max(axis=0)
    else:
        left, bottom, right, top = transform_bounds(
            src_crs, dst_crs, *array_bounds(rows, cols, src_t), densify_pts=51)
    res = resolution_m / unit                            # in CRS units
    check_grid_cells((top - bottom) / res, (right - left) / res,
                     f'raster {path!r} at {resolution_m:g} m cells', '; use a larger resolution')
    width = int(math.floor((right - left) / res + 1e-9))
    height = int(math.floor((top - bottom) / res + 1e-9))
    if width < 2 or height < 2:
        raise ValueError(f'raster {path!r}: target_resolution {resolution_m} m leaves '
                         f'fewer than 2 x 2 cells')
    dst_t = Affine(res, 0.0, left, 0.0, -res, top)
    out = np.full((height, width), np.nan, dtype=np.float64)
    common = {'src_transform': src_t, 'src_crs': src_crs, 'dst_transform': dst_t,
              'dst_crs': dst_crs}
    reproject(heights, out, src_nodata=np.nan, dst_nodata=np.nan, resampling=resampling,
              **common)
    # Coverage: dst cells whose centre falls on a source cell.  When the grid is rotated
    # against the source, the outer ring of source cells does not count, so no node needs
    # values from beyond the outermost source cell centres (that would be extrapolation).
    ones = np.ones((rows, cols), dtype=np.uint8)
    if rotated and rows > 2 and cols > 2:
        ones[0] = ones[-1] = 0
        ones[:, 0] = ones[:, -1] = 0
    covered = np.zeros((height, width), dtype=np.uint8)
    reproject(ones, covered, src_nodata=None, dst_nodata=0, resampling=Resampling.nearest,
              **common)
    r0, r1, c0, c1 = _trim_uncovered(covered.astype(bool))
    if r1 - r0 < 2 or c1 - c0 < 2:
        raise ValueError(f'raster {path!r}: the reprojected raster has fewer than 2 x 2 cells')
    out = out[r0:r1, c0:c1]
    dst_t = dst_t @ Affine.translation(c0, r0)
    if not np.any(np.isfinite(out)):
        raise ValueError(f'raster {path!r} has no valid cells after reprojection')
    return out, dst_t


def _check_extent(src_t, window, crs, unit, path):
    """Raise ValueError when the cells or the extent of the window are out of the limits."""
    sizes = (math.hypot(src_t.a, src_t.d), math.hypot(src_t.b, src_t.e))
    if not all(math.isfinite(v) and v > 0 for v in sizes):
        raise ValueError(f'raster {path!r} has a degenerate geotransform (cell size {sizes})')
    if crs.is_geographic:
        if max(sizes) * max(window.width, window.height) > 360.0:
            raise ValueError(f'raster {path!r} spans more than 360 degrees')
        if min(sizes) * 111_320.0 < MIN_CELL_M:
            raise ValueError(f'raster {path!r}: cells of {min(sizes):.3g} degrees are smaller '
                             f'than the limit of {MIN_CELL_M} m')
        return
    cell_m = [v * unit for v in sizes]
    extent_m = max(cell_m) * max(window.width, window.height)
    if min(cell_m) < MIN_CELL_M or extent_m > MAX_ABS_M:
        raise ValueError(f'raster {path!r}: cells of {min(cell_m):.3g} x {max(cell_m):.3g} m '
                         f'over {extent_m:.3g} m; allowed are cells of at least {MIN_CELL_M} m '
                         f'and an extent of at most {MAX_ABS_M:g} m')


def _native_resolution_m(src_t, crs, dst_crs, unit, rows, cols):
    """Return the source cell size in metres (the shorter side; measured at the centre)."""
    if not crs.is_geographic:
        return min(math.hypot(src_t.a, src_t.d), math.hypot(src_t.b, src_t.e)) * unit
    cx, cy = src_t @ (cols / 2.0, rows / 2.0)
    xs = np.array([cx, cx + src_t.a, cx + src_t.b])
    ys = np.array([cy, cy + src_t.d, cy + src_t.e])
    ex, ey = _transform_points(crs, dst_crs, xs, ys)
    return min(math.hypot(ex[1] - ex[0], ey[1] - ey[0]), math.hypot(ex[2] - ex[0], ey[2] - ey[0]))


def _trim_uncovered(covered):
    """Return ``(r0, r1, c0, c1)``: shave edge rows/columns until every cell is covered."""
    r0, r1, c0, c1 = 0, covered.shape[0], 0, covered.shape[1]
    while r1 - r0 >= 2 and c1 - c0 >= 2:
        sub = covered[r0:r1, c0:c1]
        if sub.all():
            break
        bad = [(~sub[0]).mean(), (~sub[-1]).mean(), (~sub[:, 0]).mean(), (~sub[:, -1]).mean()]
        edge = int(np.argmax(bad))
        if edge == 0:
            r0 += 1
        elif edge == 1:
            r1 -= 1
        elif edge == 2:
            c0 += 1
        else:
            c1 -= 1
    return r0, r1, c0, c1


def _fill_nodata(heights, how):
    """Return ``(filled heights, number of cells filled)``."""
    from scipy import ndimage

    invalid = ~np.isfinite(heights)
    count = int(invalid.sum())
    if count == 0:
        return heights, 0
    if how == 'nearest':
        idx = ndimage.distance_transform_edt(invalid, return_distances=False,
                                             return_indices=True)
        heights = heights[tuple(idx)]
    else:
        value = np.nanmin(heights) if how == 'min' else np.nanmax(heights)
        heights = np.where(invalid, value, heights)
    return heights, count


def local_metric_crs(crs, transform, rows, cols):
    """
    Return the metric CRS a geographic raster is reprojected to.

    Parameters
    ----------
    crs : rasterio.crs.CRS
        The raster's geographic CRS.
    transform : affine.Affine
        Its geotransform.
    rows, cols : int
        Its size.

    Returns
    -------
    rasterio.crs.CRS
        The WGS 84 UTM zone of the raster centre, or an azimuthal equidistant CRS
        centred on it beyond 84 degrees of latitude.

    """
    from rasterio.crs import CRS

    lon, lat = transform @ (cols / 2.0, rows / 2.0)
    if crs != CRS.from_user_input(GEODETIC_CRS):
        lon_a, lat_a = _transform_points(crs, GEODETIC_CRS, np.array([lon]), np.array([lat]))
        lon, lat = float(lon_a[0]), float(lat_a[0])
    lon = (lon + 180.0) % 360.0 - 180.0
    if abs(lat) <= 84.0:
        zone = min(int((lon + 180.0) // 6.0) + 1, 60)
        return CRS.from_epsg((32600 if lat >= 0 else 32700) + zone)
    return CRS.from_proj4(f'+proj=aeqd +lat_0={lat:.8f} +lon_0={lon:.8f} +datum=WGS84 '
                          '+units=m +no_defs')


def parse_crs(value, name='crs'):
    """
    Return a ``rasterio.crs.CRS`` from an EPSG code, ``'EPSG:n'``, WKT or PROJ string.

    Parameters
    ----------
    value : str or int
        The CRS description.
    name : str
        Argument name for the error message.

    Returns
    -------
    rasterio.crs.CRS
        The CRS.

    Raises
    ------
    ValueError
        If ``value`` is not a known CRS.

    """
    from rasterio.crs import CRS
    from rasterio.errors import CRSError

    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise ValueError(f'{name} must be an EPSG code or a CRS string, got {value!r}')
    try:
        crs = CRS.from_user_input(value)
    except CRSError as exc:
        raise ValueError(f'{name} {value!r} is not a known coordinate reference system '
                         f'({exc})') from None
    if not (crs.is_projected or crs.is_geographic):
        raise ValueError(f'{name} {value!r} is neither a projected nor a geographic CRS')
    return crs


def _transform_points(src, dst, xs, ys):
    from rasterio.warp import transform as warp_transform

    xs = np.asarray(xs, dtype=float)
    ys = np.asarray(ys, dtype=float)
    shape = xs.shape
    out_x, out_y = warp_transform(src, dst, xs.ravel(), ys.ravel())
    out_x = np.asarray(out_x, dtype=float).reshape(shape)
    out_y = np.asarray(out_y, dtype=float).reshape(shape)
    if not (np.all(np.isfinite(out_x)) and np.all(np.isfinite(out_y))):
        raise ValueError('coordinates cannot be transformed (outside the CRS area of use)')
    return out_x, out_y


def _resampling(value):
    from rasterio.enums import Resampling

    if isinstance(value, Resampling):
        return value
    if isinstance(value, str) and value in Resampling.__members__:
        return Resampling[value]
    raise ValueError(f'resampling must be one of {sorted(Resampling.__members__)}, '
                     f'got {value!r}')


def _int_arg(name, value, minimum):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f'{name} must be an integer, got {value!r}')
    if value < minimum:
        raise ValueError(f'{name} must be >= {minimum}, got {value}')
    return int(value)


def _float_arg(name, value, positive=False):
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(value) or (positive and value <= 0):
        raise ValueError(f'{name} must be a finite number{" > 0" if positive else ""}, '
                         f'got {value}')
    return value
