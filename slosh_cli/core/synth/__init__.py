"""Synthetic depth recordings: a tilting liquid surface in a glass seen by a noisy depth camera.

Contract: deterministic for a seed; the surface follows the linear model for the given
omega_n and xi, so identify can be checked against a known truth.
"""

from slosh_cli.core.synth.render import (
    KINECT_V2,
    Scene,
    SynthConfig,
    prepare,
    render_clean,
    render_frame,
)

__all__ = [
    "SynthConfig",
    "Scene",
    "prepare",
    "render_clean",
    "render_frame",
    "KINECT_V2",
]
