"""The certificate: an upper bound of the sloshing angle, linear and nonlinear model, for all
time, of a sampled container motion.

Contract: :func:`certify` never reports below the model's true maximum for the interpolated input
(the interpolation is stated in the docstring of :mod:`.pivot`); the margins it adds are reported.
"""

from slosh_cli.core.certify.pivot import (
    REST_ACC,
    REST_SPEED,
    PivotMotion,
    evaluation_grid,
    interval_inputs,
    pivot_motion,
    rest_extended,
)
from slosh_cli.core.certify.resolution import column_resolution
from slosh_cli.core.certify.verify import (
    END_JOINT_SPEED_TOL,
    END_SPEED_TOL,
    MAX_FREE_PERIODS,
    Certificate,
    ModelCertificate,
    certify,
)

__all__ = [
    "END_JOINT_SPEED_TOL",
    "END_SPEED_TOL",
    "MAX_FREE_PERIODS",
    "REST_ACC",
    "REST_SPEED",
    "Certificate",
    "ModelCertificate",
    "PivotMotion",
    "certify",
    "column_resolution",
    "evaluation_grid",
    "interval_inputs",
    "pivot_motion",
    "rest_extended",
]
