# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Map-frame metres to WGS84 and MAVLink's integer degrees.

The planner's ``map`` frame is ENU (x east, y north) around a geodetic origin, with
``z`` an absolute altitude in the origin's vertical datum.  Horizontal positions go
through :func:`pymap3d.enu2geodetic` on the WGS84 ellipsoid (exact, unlike the
spherical ``pymavlink.mavextra.gps_offset``); altitudes are never converted by the
ellipsoid, because MAVLink altitudes are above home or above mean sea level while
pymap3d works in ellipsoidal heights (``ros_mavlink.md`` section 3.6).  Latitudes and
longitudes go on the wire as ``round(deg * 1e7)`` (rounded, never truncated).
"""

from dataclasses import dataclass
import math

import numpy as np

# pymap3d (~25 ms to import) is imported by the functions that use it: ``agwo --help``
# reaches this module through the mission item model and needs none of them.

#: Scale of MAVLink's integer latitude/longitude fields (degrees * 1e7).
E7 = 10_000_000
_INT32_MAX = 2 ** 31 - 1


@dataclass(frozen=True)
class GeoPoint:
    """
    A geodetic position.

    Attributes
    ----------
    lat : float
        Latitude in degrees, in [-90, 90].
    lon : float
        Longitude in degrees, in [-180, 180].
    alt : float
        Altitude in metres (the datum is the caller's: the map origin's datum).

    """

    lat: float
    lon: float
    alt: float = 0.0

    def __post_init__(self):
        for name, value, bound in (('lat', self.lat, 90.0), ('lon', self.lon, 180.0),
                                   ('alt', self.alt, None)):
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise ValueError(f'{name} must be a number, got {value!r}') from None
            if not math.isfinite(number):
                raise ValueError(f'{name} must be finite, got {value!r}')
            if bound is not None and abs(number) > bound:
                raise ValueError(f'{name} must be within [-{bound:g}, {bound:g}] degrees, '
                                 f'got {number}')
            object.__setattr__(self, name, number)

    @classmethod
    def parse(cls, text):
        """
        Parse ``'lat,lon,alt'`` (or ``'lat,lon'``, altitude 0).

        Parameters
        ----------
        text : str
            Comma-separated degrees and metres.

        Returns
        -------
        GeoPoint
            The point.

        Raises
        ------
        ValueError
            If the text is not two or three numbers or a value is out of range.

        """
        parts = [p.strip() for p in str(text).split(',')]
        if len(parts) not in (2, 3):
            raise ValueError(f'a geodetic point must be "lat,lon,alt", got {text!r}')
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise ValueError(f'a geodetic point must be "lat,lon,alt" numbers, '
                             f'got {text!r}') from None
        return cls(*values)

    @classmethod
    def from_mapping(cls, mapping, name='origin'):
        """
        Build a point from a mapping with keys ``lat``, ``lon`` and ``alt``.

        Parameters
        ----------
        mapping : dict
            The mapping (for example the ``origin`` of a plan file).
        name : str
            Name used in error messages.

        Returns
        -------
        GeoPoint
            The point.

        Raises
        ------
        ValueError
            If a key is missing or a value is invalid.

        """
        if not isinstance(mapping, dict):
            raise ValueError(f'{name} must be an object with lat, lon and alt, got {mapping!r}')
        missing = [k for k in ('lat', 'lon', 'alt') if k not in mapping]
        if missing:
            raise ValueError(f'{name} is missing {", ".join(missing)}')
        try:
            return cls(mapping['lat'], mapping['lon'], mapping['alt'])
        except ValueError as exc:
            raise ValueError(f'{name}: {exc}') from None

    def as_tuple(self):
        """Return ``(lat, lon, alt)``."""
        return (self.lat, self.lon, self.alt)


def _as_origin(origin):
    if isinstance(origin, GeoPoint):
        return origin
    if isinstance(origin, dict):
        return GeoPoint.from_mapping(origin)
    try:
        return GeoPoint(*origin)
    except TypeError:
        raise ValueError(f'origin must be a GeoPoint or (lat, lon, alt), got {origin!r}') from None


def _points(name, points, ncols):
    arr = np.asarray(points, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != ncols:
        raise ValueError(f'{name} must have shape (n, {ncols}), got {np.shape(points)}')
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be finite')
    return arr


def enu_to_geodetic(enu, origin):
    """
    Convert ENU offsets (true local tangent plane) to WGS84 latitude, longitude, height.

    Parameters
    ----------
    enu : array_like
        East, north, up offsets in metres, shape ``(n, 3)`` or ``(3,)``.
    origin : GeoPoint or tuple
        Tangent point ``(lat, lon, h)``; ``h`` is treated as ellipsoidal height.

    Returns
    -------
    numpy.ndarray
        ``(n, 3)`` array of latitude (deg), longitude (deg) and ellipsoidal height (m).

    """
    import pymap3d

    o = _as_origin(origin)
    arr = _points('enu', enu, 3)
    lat, lon, h = pymap3d.enu2geodetic(arr[:, 0], arr[:, 1], arr[:, 2], o.lat, o.lon, o.alt)
    return np.column_stack([lat, lon, h])


def geodetic_to_enu(lla, origin):
    """
    Convert WGS84 latitude, longitude, height to ENU offsets around ``origin``.

    Parameters
    ----------
    lla : array_like
        Latitude (deg), longitude (deg), ellipsoidal height (m), shape ``(n, 3)`` or ``(3,)``.
    origin : GeoPoint or tuple
        Tangent point ``(lat, lon, h)``.

    Returns
    -------
    numpy.ndarray
        ``(n, 3)`` east, north, up offsets in metres.

    """
    import pymap3d

    o = _as_origin(origin)
    arr = _points('lla', lla, 3)
    e, n, u = pymap3d.geodetic2enu(arr[:, 0], arr[:, 1], arr[:, 2], o.lat, o.lon, o.alt)
    return np.column_stack([e, n, u])


def map_to_global(points, origin):
    """
    Convert map-frame points to latitude, longitude and (unchanged) altitude.

    The horizontal position is the WGS84 point under the ENU offset ``(x, y, 0)``; the
    altitude is ``z`` as given (the map frame's z is already an altitude, so a vertical
    segment in the map stays vertical on the ground).

    Parameters
    ----------
    points : array_like
        Map-frame points ``(x, y, z)`` in metres, shape ``(n, 3)`` or ``(3,)``.
    origin : GeoPoint or tuple
        Geodetic origin of the map frame.

    Returns
    -------
    numpy.ndarray
        ``(n, 3)`` latitude (deg), longitude (deg), altitude (m, the map's datum).

    """
    import pymap3d

    o = _as_origin(origin)
    arr = _points('points', points, 3)
    zero = np.zeros(len(arr))
    lat, lon, _ = pymap3d.enu2geodetic(arr[:, 0], arr[:, 1], zero, o.lat, o.lon, o.alt)
    return np.column_stack([lat, lon, arr[:, 2]])


def global_to_map(lla, origin):
    """
    Invert :func:`map_to_global`.

    Parameters
    ----------
    lla : array_like
        Latitude (deg), longitude (deg), altitude (m), shape ``(n, 3)`` or ``(3,)``.
    origin : GeoPoint or tuple
        Geodetic origin of the map frame.

    Returns
    -------
    numpy.ndarray
        ``(n, 3)`` map-frame points ``(x, y, z)``.

    """
    import pymap3d

    o = _as_origin(origin)
    arr = _points('lla', lla, 3)
    # The tangent-plane point (x, y, 0) lies above the ellipsoid away from the origin:
    # walk along the ellipsoid normal at (lat, lon) until the up offset vanishes.  The
    # normal's up component is cos(angle to the origin), so each step shrinks the error
    # by ~1e-4 at 50 km; three steps reach the float limit.
    h = np.full(len(arr), o.alt)
    for _ in range(3):
        e, n, u = pymap3d.geodetic2enu(arr[:, 0], arr[:, 1], h, o.lat, o.lon, o.alt)
        h = h - u
    e, n, _ = pymap3d.geodetic2enu(arr[:, 0], arr[:, 1], h, o.lat, o.lon, o.alt)
    return np.column_stack([e, n, arr[:, 2]])


def geodetic_to_map_xy(lat, lon, origin, to_geodetic=None):
    """
    Return the map ``(x, y)`` of a WGS84 position (the inverse of the map's conversion).

    Without ``to_geodetic`` the map is the ENU tangent plane at ``origin``
    (:func:`global_to_map`).  With it (a raster's exact map -> WGS84 conversion), the
    tangent-plane guess is refined by Newton steps on that conversion, the error
    measured in the tangent plane (a few steps reach millimetres).

    Parameters
    ----------
    lat, lon : float
        Position in degrees.
    origin : GeoPoint or tuple
        Geodetic origin of the map frame.
    to_geodetic : callable, optional
        Exact ``(x, y) -> (lat, lon)`` of the map.

    Returns
    -------
    tuple of float
        ``(x, y)`` in map metres.

    """
    o = _as_origin(origin)
    guess = global_to_map([float(lat), float(lon), o.alt], o)[0, :2]
    if to_geodetic is None:
        return float(guess[0]), float(guess[1])
    target = guess.copy()
    xy = guess.copy()
    for _ in range(6):
        la, lo = to_geodetic(np.array([xy[0]]), np.array([xy[1]]))
        got = global_to_map([float(np.ravel(la)[0]), float(np.ravel(lo)[0]), o.alt], o)[0, :2]
        step = target - got
        xy = xy + step
        if float(np.hypot(*step)) < 1e-4:
            break
    return float(xy[0]), float(xy[1])


def deg_to_e7(deg, name='deg'):
    """
    Return MAVLink's integer degrees ``round(deg * 1e7)`` (never truncated).

    Parameters
    ----------
    deg : float or array_like
        Angle(s) in degrees.
    name : str
        Name used in error messages.

    Returns
    -------
    int or numpy.ndarray
        A Python int for a scalar, an int64 array otherwise.

    Raises
    ------
    ValueError
        If a value is not finite or does not fit in an int32 field.

    """
    arr = np.asarray(deg, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be finite, got {deg!r}')
    scaled = np.rint(arr * E7)
    if np.any(np.abs(scaled) > _INT32_MAX):
        raise ValueError(f'{name} * 1e7 does not fit in int32: {deg!r}')
    if arr.ndim == 0:
        return int(scaled)
    return scaled.astype(np.int64)


def e7_to_deg(value):
    """
    Return degrees from MAVLink's integer degrees.

    Parameters
    ----------
    value : int or array_like
        Degrees * 1e7.

    Returns
    -------
    float or numpy.ndarray
        Degrees.

    """
    arr = np.asarray(value, dtype=float) / E7
    return float(arr) if arr.ndim == 0 else arr
