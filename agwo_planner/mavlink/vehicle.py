# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
What the vehicle reports about itself before a mission is uploaded (no pymavlink).

:func:`agwo_planner.mavlink.uploader.read_vehicle_state` fills a
:class:`VehicleState` from ``HOME_POSITION``, ``GLOBAL_POSITION_INT`` and the
return-altitude parameter; the whole-flight check uses it to verify the takeoff
where the vehicle really stands and the return leg at the altitude it will really
fly.  Altitudes here are AMSL metres (MAVLink's ``altitude`` fields, mm / 1000).
"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple

from agwo_planner.mavlink.geodesy import GeoPoint

#: Return-altitude parameter per autopilot flavour and its unit in metres.
RTL_ALTITUDE_PARAMS = {'ardupilot': ('RTL_ALT', 0.01), 'px4': ('RTL_RETURN_ALT', 1.0)}


@dataclass(frozen=True)
class VehicleState:
    """
    The vehicle's home, position and return altitude, as read over MAVLink.

    Attributes
    ----------
    home : GeoPoint, optional
        Home position (lat, lon, AMSL altitude in metres); None when the vehicle has
        none yet (no position fix) or did not answer.
    position : GeoPoint, optional
        Current position (AMSL altitude), if reported.
    rtl_alt_m : float, optional
        Return altitude above home in metres (ArduPilot ``RTL_ALT`` / 100, PX4
        ``RTL_RETURN_ALT``); None when it could not be read.
    rtl_param : str
        Name of the parameter ``rtl_alt_m`` came from ('' when none was read).
    notes : tuple of str
        What was missing or special (no home yet, a parameter not answered ...).

    """

    home: Optional[GeoPoint] = None
    position: Optional[GeoPoint] = None
    rtl_alt_m: Optional[float] = None
    rtl_param: str = ''
    notes: Tuple[str, ...] = ()

    def __post_init__(self):
        for name in ('home', 'position'):
            value = getattr(self, name)
            if value is not None and not isinstance(value, GeoPoint):
                raise ValueError(f'VehicleState.{name} must be a GeoPoint or None, '
                                 f'got {value!r}')
        if self.rtl_alt_m is not None:
            value = float(self.rtl_alt_m)
            if not math.isfinite(value) or value < 0:
                raise ValueError(f'VehicleState.rtl_alt_m must be finite and >= 0, '
                                 f'got {self.rtl_alt_m!r}')
            object.__setattr__(self, 'rtl_alt_m', value)
        object.__setattr__(self, 'notes', tuple(str(note) for note in self.notes))

    @property
    def has_home(self):
        """Return True when the vehicle reported a home position."""
        return self.home is not None

    @property
    def returns_at_current_alt(self):
        """
        Return True when the return leg is flown at the vehicle's current altitude.

        ArduPilot's ``RTL_ALT`` 0 means exactly that; in general the vehicle climbs to
        ``rtl_alt_m`` above home or stays higher if it already is, which for 0 is the
        same rule.
        """
        return self.rtl_alt_m == 0.0
