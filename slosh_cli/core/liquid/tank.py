"""Tank theory for an upright cylinder: first antisymmetric sloshing mode and a damping estimate.

Sources: Faltinsen & Timokha, *Sloshing*, Cambridge 2009; Abramson (ed.),
NASA SP-106 (Mikishev-Dorozhkin damping, quoted scatter about +-30 %).
"""

from __future__ import annotations

import math

from slosh_cli.core.liquid.model import G
from slosh_cli.errors import ModelError

XI_11 = 1.841184
"""First root of J1' (Bessel), the first antisymmetric mode of a cylinder."""

VISCOSITY_M2PS = {"water": 1.00e-6, "milk": 1.7e-6}
"""Kinematic viscosity at about 20 C, m^2/s (milk: middle of 1.4-2.0 mm^2/s, Bakshi & Smith 1984)."""


def _check(radius_m: float, fill_m: float) -> None:
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise ModelError(f"radius must be > 0 m, got {radius_m}")
    if not (math.isfinite(fill_m) and fill_m > 0):
        raise ModelError(f"fill depth must be > 0 m, got {fill_m}")


def cylinder_frequency(radius_m: float, fill_m: float, g: float = G) -> float:
    """Natural frequency of the first antisymmetric mode, rad/s.

    omega^2 = (g xi11 / R) tanh(xi11 h / R).
    """
    _check(radius_m, fill_m)
    return math.sqrt(g * XI_11 / radius_m * math.tanh(XI_11 * fill_m / radius_m))


def cylinder_damping(radius_m: float, fill_m: float, nu_m2ps: float, g: float = G) -> float:
    """Damping ratio estimate (Mikishev-Dorozhkin, clean wall, laminar). An estimate: +-30 %.

    zeta = (4.98 / 2 pi) sqrt(nu) R^(-3/4) g^(-1/4)
           [1 + 0.318 / sinh(1.84 h/R) (1 + (1 - h/R) / cosh(1.84 h/R))]
    """
    _check(radius_m, fill_m)
    if not (math.isfinite(nu_m2ps) and nu_m2ps > 0):
        raise ModelError(f"kinematic viscosity must be > 0 m^2/s, got {nu_m2ps}")
    hr = fill_m / radius_m
    # 1/sinh and 1/cosh from exp(-x), which cannot overflow for a deep fill (h/R of 1e9)
    e1, e2 = math.exp(-1.84 * hr), -math.expm1(-3.68 * hr)
    csch, sech = 2.0 * e1 / e2, 2.0 * e1 / (2.0 - e2)
    # (1 - h/R) sech(1.84 h/R) -> 0 for a deep fill; written so, not inf * 0 (h/R overflowing)
    tail = 0.0 if sech == 0.0 else (1.0 - hr) * sech
    corr = 1.0 + 0.318 * csch * (1.0 + tail)
    return 4.98 / (2.0 * math.pi) * math.sqrt(nu_m2ps) * radius_m ** -0.75 * g ** -0.25 * corr


