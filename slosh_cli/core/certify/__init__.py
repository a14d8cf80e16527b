"""The certificate: an upper bound of the sloshing angle, linear and nonlinear model, for all
time, of a sampled container motion.

Contract: :func:`certify` never reports below the model's true maximum for the interpolated input
(the interpolation is stated in the docstring of :mod:`.pivot`); the margins it adds are reported.
"""

from slosh_cli.core.certify.pivot import (
    REST_ACC,
    REST_SPEED,
    PivotMotion,
    acc_on_grid,
    evaluation_grid,
    pivot_motion,
)
from slosh_cli.core.certify.verify import (
    END_SPEED_TOL,
    MAX_FREE_PERIODS,
    TILT_WARN,
    Certificate,
    ModelCertificate,
    certify,
)

__all__ = [
    "PivotMotion",
    "pivot_motion",
    "evaluation_grid",
    "acc_on_grid",
    "REST_SPEED",
    "REST_ACC",
    "ModelCertificate",
    "Certificate",
    "certify",
    "END_SPEED_TOL",
    "TILT_WARN",
    "MAX_FREE_PERIODS",
]
