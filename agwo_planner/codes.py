# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The failure codes and job states of agwo_planner, in one place (no ROS).

:class:`Code` holds every result code that planning (verify, planner, route), the ROS
nodes and the CLI report.  It is a ``str`` enum: ``Code.NO_ROUTE == 'NO_ROUTE'``, so
string comparisons, dict keys and ``json.dumps`` keep working.  Each member carries
``nav2``, the ``error_code`` of nav2's ``ComputePathToPose`` action (Jazzy:
NONE = 0, UNKNOWN = 200, TF_ERROR = 202, START_OUTSIDE_MAP = 203 ... NO_VALID_PATH = 208)
a nav2 planner server would report for the same failure, or None where nav2 has no
such code (a cancelled nav2 goal is an action status, not an error code).

:class:`JobState` is the state of a planning job (``idle``, ``planning``,
``succeeded``, ``failed``, ``cancelled``): ``Code.CANCELLED`` is why a plan ended,
``JobState.CANCELLED`` the state it ended in.
"""

import enum

#: nav2 ComputePathToPose error codes (nav2_msgs/action/ComputePathToPose.action, Jazzy).
NAV2_NONE = 0
NAV2_UNKNOWN = 200
NAV2_TF_ERROR = 202
NAV2_START_OUTSIDE_MAP = 203
NAV2_GOAL_OUTSIDE_MAP = 204
NAV2_START_OCCUPIED = 205
NAV2_GOAL_OCCUPIED = 206
NAV2_TIMEOUT = 207
NAV2_NO_VALID_PATH = 208


class _StrEnum(str, enum.Enum):
    """A str-valued enum that prints and formats as its value."""

    def __str__(self):
        return str.__str__(self)

    def __format__(self, spec):
        return str.__format__(str.__str__(self), spec)


class Code(_StrEnum):
    """
    A result code: ``OK`` or why a plan, path or input was refused.

    Attributes
    ----------
    nav2 : int or None
        The nav2 ``ComputePathToPose`` error code of the same failure, or None.

    """

    def __new__(cls, value, nav2=None):
        member = str.__new__(cls, value)
        member._value_ = value
        member.nav2 = nav2
        return member

    OK = ('OK', NAV2_NONE)
    # --- inputs of one plan (planning/verify.py, the nodes)
    START_OUTSIDE_MAP = ('START_OUTSIDE_MAP', NAV2_START_OUTSIDE_MAP)
    GOAL_OUTSIDE_MAP = ('GOAL_OUTSIDE_MAP', NAV2_GOAL_OUTSIDE_MAP)
    START_OCCUPIED = ('START_OCCUPIED', NAV2_START_OCCUPIED)
    GOAL_OCCUPIED = ('GOAL_OCCUPIED', NAV2_GOAL_OCCUPIED)
    # --- a path that fails the final verification (planning/verify.py)
    OUTSIDE_MAP = ('OUTSIDE_MAP', NAV2_NO_VALID_PATH)
    TERRAIN_CLEARANCE = ('TERRAIN_CLEARANCE', NAV2_NO_VALID_PATH)
    NO_FLY_ZONE = ('NO_FLY_ZONE', NAV2_NO_VALID_PATH)
    ALTITUDE_BAND = ('ALTITUDE_BAND', NAV2_NO_VALID_PATH)
    CEILING = ('CEILING', NAV2_NO_VALID_PATH)
    CLIMB_ANGLE = ('CLIMB_ANGLE', NAV2_NO_VALID_PATH)
    TURN_ANGLE = ('TURN_ANGLE', NAV2_NO_VALID_PATH)
    INVALID_PATH = ('INVALID_PATH', NAV2_NO_VALID_PATH)
    # --- the planner (planning/planner.py, planning/route.py)
    CANCELLED = ('CANCELLED', None)
    TIMEOUT = ('TIMEOUT', NAV2_TIMEOUT)
    NO_VALID_PATH = ('NO_VALID_PATH', NAV2_NO_VALID_PATH)
    NO_ROUTE = ('NO_ROUTE', NAV2_NO_VALID_PATH)
    # --- the ROS nodes
    NO_MAP = ('NO_MAP', None)
    INVALID_MAP = ('INVALID_MAP', None)
    INVALID_GOAL = ('INVALID_GOAL', None)
    INVALID_START = ('INVALID_START', None)
    NO_START = ('NO_START', None)
    TF_ERROR = ('TF_ERROR', NAV2_TF_ERROR)
    #: Settings that contradict each other once map-derived defaults apply.
    INVALID_PARAMETERS = ('INVALID_PARAMETERS', None)
    #: The verified path could not be decimated to ``max_path_poses`` poses that verify.
    PATH_TOO_LONG = ('PATH_TOO_LONG', NAV2_NO_VALID_PATH)
    VERIFICATION_FAILED = ('VERIFICATION_FAILED', NAV2_NO_VALID_PATH)
    INTERNAL_ERROR = ('INTERNAL_ERROR', NAV2_UNKNOWN)

    @classmethod
    def endpoint(cls, role, failure):
        """
        Return the code of a start or goal failure.

        Parameters
        ----------
        role : str
            ``'start'`` or ``'goal'``.
        failure : str
            ``'OUTSIDE_MAP'`` or ``'OCCUPIED'``.

        Returns
        -------
        Code
            E.g. ``GOAL_OCCUPIED`` (nav2 206).

        Raises
        ------
        ValueError
            On another role or failure.

        """
        if role not in ('start', 'goal') or failure not in ('OUTSIDE_MAP', 'OCCUPIED'):
            raise ValueError(f"role must be 'start' or 'goal' and failure 'OUTSIDE_MAP' or "
                             f"'OCCUPIED', got {role!r}, {failure!r}")
        return cls[f'{role.upper()}_{failure}']


class JobState(_StrEnum):
    """The state of a planning job as the status reports it."""

    IDLE = 'idle'
    PLANNING = 'planning'
    SUCCEEDED = 'succeeded'
    FAILED = 'failed'
    CANCELLED = 'cancelled'


def nav2_code(code):
    """
    Return the nav2 ComputePathToPose error code of a result code.

    Parameters
    ----------
    code : str or Code
        A result code (an unknown string counts as nav2's UNKNOWN).

    Returns
    -------
    int or None
        The nav2 number, or None where nav2 has none (e.g. ``CANCELLED``).

    """
    try:
        return Code(code).nav2
    except ValueError:
        return NAV2_UNKNOWN
