"""Minimum-time motion under the slosh limit: the SOCP over a fixed number of samples, the
search for the least feasible number, the passage shares through pass-through waypoints, the
path bound and the optimal (certified) reference.

Contract: every time returned by :func:`min_time_segment` and :func:`path_bounds` is a lower bound
for any planner within the same task limits (with the tolerance of the time grid); the optimal
reference is an achievable, verified motion.
"""

from slosh_cli.core.min_time.certified_reference import (
    CertifyOptions,
    certified_plan,
    optimal_reference,
    reference_trajectory,
)
from slosh_cli.core.min_time.optimal_legs import (
    Leg,
    LegLimits,
    LegOptions,
    OptimalPlan,
    plan_legs,
    yaw_profile,
)
from slosh_cli.core.min_time.optimal_reference import OptimalReference
from slosh_cli.core.min_time.passage import passage_fractions
from slosh_cli.core.min_time.path_bound import SegmentBound, path_bounds
from slosh_cli.core.min_time.segment import (
    LIMIT_MODES,
    SAMPLE_BOUNDS,
    TERMINAL_MODES,
    MinTimeResult,
    SegmentOptions,
    min_time_segment,
    trapezoid_time,
)
from slosh_cli.core.min_time.socp import vertical_model

__all__ = [
    "CertifyOptions",
    "certified_plan",
    "reference_trajectory",
    "optimal_reference",
    "yaw_profile",
    "Leg",
    "LegLimits",
    "LegOptions",
    "OptimalPlan",
    "plan_legs",
    "OptimalReference",
    "passage_fractions",
    "SegmentBound",
    "path_bounds",
    "trapezoid_time",
    "MinTimeResult",
    "SegmentOptions",
    "min_time_segment",
    "LIMIT_MODES",
    "TERMINAL_MODES",
    "SAMPLE_BOUNDS",
    "vertical_model",
]
