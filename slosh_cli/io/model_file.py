"""The liquid model file (``model.yaml``).

Schema (YAML mapping)::

    omega_n: 22.7          # natural frequency of the first sloshing mode, rad/s   (required, > 0)
    xi: 0.008              # damping ratio, dimensionless                           (required, 0 <= xi < 1)
    omega_n_std: 0.02      # standard error of omega_n, rad/s                       (optional, >= 0)
    xi_std: 0.001          # standard error of xi                                   (optional, >= 0)
    source: "identify ..." # how the numbers were obtained                          (optional, text)
    xi_is_estimate: true   # xi comes from a formula, not a measurement             (optional)
    frequency_hz: 3.61     # omega_n / 2 pi, for people                             (written, ignored on load)
    container: {radius: 0.035, fill: 0.08}   # m, if known                         (optional)
    liquid: milk                             # or a viscosity nu_m2ps               (optional)

Unknown keys are kept in ``extra`` and written back, so other tools can add their own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.errors import InputError, ModelError, shown
from slosh_cli.io.atomic import atomic_write_text
from slosh_cli.io.yaml_doc import dump_yaml, finite_number, read_yaml_doc

_KNOWN = ("omega_n", "xi", "omega_n_std", "xi_std", "source", "xi_is_estimate", "frequency_hz")

OMEGA_N_RANGE = (0.1, 1000.0)
"""omega_n accepted from a user, rad/s. Tank theory gives about 130 rad/s for an upright
cylinder of 1 mm radius and 1.3 rad/s for one of 10 m; far outside lies a slip (Hz for rad/s, a
typo), with which a certificate means nothing (a pendulum of 1e19 m never swings) or the work
has no bound (1e6 rad/s needs steps of 0.1 us)."""


def liquid_problem(omega_n: float, xi: float) -> tuple[str, str] | None:
    """What is wrong with (omega_n, xi) from a user: (parameter, message), or None."""
    lo, hi = OMEGA_N_RANGE
    if not (math.isfinite(omega_n) and lo <= omega_n <= hi):
        return "omega_n", (f"omega_n must be within {lo:g}-{hi:g} rad/s (liquid sloshing "
                           f"modes), got {shown(omega_n)}")
    if not (math.isfinite(xi) and 0 <= xi < 1):
        return "xi", f"xi must satisfy 0 <= xi < 1 (a damping ratio), got {shown(xi)}"
    return None


@dataclass(frozen=True)
class ModelFile:
    """A liquid model with its provenance."""

    model: LiquidModel
    omega_n_std: float | None = None
    xi_std: float | None = None
    source: str | None = None
    xi_is_estimate: bool = False
    extra: dict[str, Any] = field(default_factory=dict)


def _number(doc: dict, key: str, path: str, required: bool) -> float | None:
    if key not in doc or doc[key] is None:
        if required:
            raise InputError(f"missing required key '{key}' (a number)", path=path, field=key)
        return None
    val = doc[key]
    num = finite_number(val)
    if num is None:
        raise InputError(f"'{key}' must be a finite number, got {shown(val)!r}", path=path,
                         field=key)
    return num


def model_from_mapping(doc: Any, path: str) -> ModelFile:
    """Validate a parsed model mapping (also used for an inline ``liquid:`` block)."""
    if not isinstance(doc, dict):
        raise InputError("a model must be a YAML mapping with keys omega_n and xi", path=path)
    omega_n = _number(doc, "omega_n", path, True)
    xi = _number(doc, "xi", path, True)
    problem = liquid_problem(omega_n, xi)
    if problem is not None:
        raise InputError(problem[1], path=path, field=problem[0])
    stds = {}
    for key in ("omega_n_std", "xi_std"):
        stds[key] = _number(doc, key, path, False)
        if stds[key] is not None and stds[key] < 0:
            raise InputError(f"{key} must be >= 0, got {stds[key]}", path=path, field=key)
    source = doc.get("source")
    if source is not None and not isinstance(source, str):
        source = str(source)
    try:
        model = LiquidModel(omega_n=omega_n, xi=xi)
    except ModelError as exc:  # pragma: no cover - checked above
        raise InputError(str(exc), path=path) from exc
    extra = {k: v for k, v in doc.items() if k not in _KNOWN}
    return ModelFile(model=model, omega_n_std=stds["omega_n_std"], xi_std=stds["xi_std"],
                     source=source, xi_is_estimate=bool(doc.get("xi_is_estimate", False)), extra=extra)


def read_model(path: str | Path) -> ModelFile:
    """Read and validate a model file. Raises InputError naming the file, line and key."""
    path = str(path)
    ydoc = read_yaml_doc(path, "model file")
    if ydoc.data is None:
        raise InputError("model file is empty; it needs keys omega_n (rad/s) and xi", path=path)
    try:
        return model_from_mapping(ydoc.data, path)
    except InputError as exc:
        if exc.line is not None or exc.field is None:
            raise
        raise InputError(exc.message, path=path, line=ydoc.line(exc.field),
                         field=exc.field) from None


def model_to_yaml(mf: ModelFile) -> str:
    """The YAML text of a model file (with a comment header stating units)."""
    doc: dict[str, Any] = {"omega_n": float(mf.model.omega_n), "xi": float(mf.model.xi)}
    if mf.omega_n_std is not None:
        doc["omega_n_std"] = float(mf.omega_n_std)
    if mf.xi_std is not None:
        doc["xi_std"] = float(mf.xi_std)
    doc["frequency_hz"] = round(mf.model.omega_n / (2 * math.pi), 6)
    if mf.xi_is_estimate:
        doc["xi_is_estimate"] = True
    if mf.source:
        doc["source"] = mf.source
    doc.update(mf.extra)
    header = ("# slosh liquid model: equivalent spherical pendulum of the first sloshing mode\n"
              "# omega_n: natural frequency (rad/s); xi: damping ratio (-); *_std: standard errors\n")
    return header + dump_yaml(doc)


def write_model(path: str | Path, mf: ModelFile) -> None:
    """Write a model file atomically."""
    atomic_write_text(path, model_to_yaml(mf))
