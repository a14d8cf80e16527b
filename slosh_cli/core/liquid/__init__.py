"""The liquid: its equivalent spherical pendulum and everything derived from it.

Contract: the linear model (paper eq. 10) and its exact discretisation, the nonlinear pendulum on
the unit sphere, tank theory for omega_n and xi, the free-oscillation cone (every bound of the
oscillation that follows a state, in its scalar, QP and SOCP forms) and the bounds verify uses.
Inputs are SI numpy arrays; angles in rad; the slosh state of one axis is (tau, tau').

The modules are imported when one of their names is first used (PEP 562): ``slosh identify``
needs only the model and tank theory, and importing the bounds and the cone (scipy.interpolate,
scipy.sparse, scipy.optimize) would cost it more CPU than reading and fitting a 10 s recording.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_MODULES = {
    "bounds": (
        "angle_between_samples_bound",
        "between_samples_bound",
        "linear_after_rest_bound",
        "linear_envelope_rss",
        "nonlinear_after_rest_bound",
        "nonlinear_energy_bound",
        "turning_angle",
    ),
    "cone": (
        "CONE_KINDS",
        "MIN_TIME_KINDS",
        "ConeKind",
        "SloshCone",
        "coefficient_map",
        "cone_kind",
        "envelope_bound",
        "free_response_coefficients",
        "sigma_bound",
        "socp_rows",
        "state_coefficients",
    ),
    "model": (
        "Discretisation",
        "G",
        "LiquidModel",
        "discretise",
        "simulate_linear",
    ),
    "nonlinear": (
        "acceleration_rhs",
        "energy",
        "simulate_nonlinear",
        "sloshing_angle",
    ),
    "tank": (
        "VISCOSITY_M2PS",
        "XI_11",
        "cylinder_damping",
        "cylinder_frequency",
    ),
}
_WHERE = {name: mod for mod, names in _MODULES.items() for name in names}

if TYPE_CHECKING:   # pragma: no cover - for type checkers and IDEs
    from slosh_cli.core.liquid.bounds import (
        angle_between_samples_bound,
        between_samples_bound,
        linear_after_rest_bound,
        linear_envelope_rss,
        nonlinear_after_rest_bound,
        nonlinear_energy_bound,
        turning_angle,
    )
    from slosh_cli.core.liquid.cone import (
        CONE_KINDS,
        MIN_TIME_KINDS,
        ConeKind,
        SloshCone,
        coefficient_map,
        cone_kind,
        envelope_bound,
        free_response_coefficients,
        sigma_bound,
        socp_rows,
        state_coefficients,
    )
    from slosh_cli.core.liquid.model import (
        Discretisation,
        G,
        LiquidModel,
        discretise,
        simulate_linear,
    )
    from slosh_cli.core.liquid.nonlinear import (
        acceleration_rhs,
        energy,
        simulate_nonlinear,
        sloshing_angle,
    )
    from slosh_cli.core.liquid.tank import (
        VISCOSITY_M2PS,
        XI_11,
        cylinder_damping,
        cylinder_frequency,
    )


def __getattr__(name: str):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{mod}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))


__all__ = [
    "linear_after_rest_bound",
    "linear_envelope_rss",
    "nonlinear_after_rest_bound",
    "nonlinear_energy_bound",
    "turning_angle",
    "between_samples_bound",
    "angle_between_samples_bound",
    "ConeKind",
    "cone_kind",
    "CONE_KINDS",
    "MIN_TIME_KINDS",
    "coefficient_map",
    "free_response_coefficients",
    "state_coefficients",
    "envelope_bound",
    "sigma_bound",
    "SloshCone",
    "socp_rows",
    "LiquidModel",
    "Discretisation",
    "discretise",
    "simulate_linear",
    "G",
    "acceleration_rhs",
    "simulate_nonlinear",
    "sloshing_angle",
    "energy",
    "cylinder_frequency",
    "cylinder_damping",
    "XI_11",
    "VISCOSITY_M2PS",
]
