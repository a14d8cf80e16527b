"""The depth camera's pinhole model (pixels): what every recording format provides."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.errors import ModelError


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics (pixels)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        if self.width < 8 or self.height < 8:
            raise ModelError(f"image must be at least 8x8 pixels, got {self.width}x{self.height}")
        if not (self.fx > 0 and self.fy > 0 and np.isfinite(self.cx) and np.isfinite(self.cy)):
            raise ModelError("focal lengths must be > 0 and the principal point finite")

    def cropped(self, x0: int, y0: int, w: int, h: int) -> "Intrinsics":
        return Intrinsics(w, h, self.fx, self.fy, self.cx - x0, self.cy - y0)
