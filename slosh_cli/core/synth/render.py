"""Synthetic depth recordings of a sloshing glass (the maths; writing files is in ``io.recording``).

Scene (world frame z up, metres): a table ``z = 0``; an upright glass (inner radius ``radius``,
wall ``wall``, height ``height``) standing on it with its axis at ``(gx, gy)``; the liquid's free
surface a plane through ``(gx, gy, fill)`` whose unit normal is ``n = (tau_x, tau_y, sqrt(1-|tau|^2))``
(the slosh convention of :mod:`slosh_cli.core.liquid.model`). The surface is rendered as a plane: the
real first mode is a Bessel shape, which changes the plane-fit gain (see the physics notes) but not
omega_n or xi.

Timeline: ``still_s`` at rest, then the glass is shaken along ``excite_dir_deg`` with
``a(t) = A sin(omega_n t)`` for ``excite_cycles`` periods (A chosen so the tilt amplitude at the
end of the shake is ``amplitude_deg``), then the glass stands still and the liquid decays freely
(linear model, exact discretisation). The glass moves during the shake (a few mm).

A hand shake (``shake_move`` > 0, metres): the glass is moved to and fro along
``excite_dir_deg``, ``x(s) = M sin(omega_n s) sin^2(pi s / T)`` over the shake's duration ``T``
(it starts and ends at rest where it stood), scaled so that its largest excursion is
``shake_move``; the liquid is driven by ``x''`` (the tilt at the end of the shake again scaled to
``amplitude_deg``). The glass then crosses the image: a fixed region of interest sees its rim,
wall or the table for a while. ``shake_end_xy`` (m) puts the glass down elsewhere: it drifts
there over the shake (smoothstep), so before the shake a region of interest chosen where it
finally stands holds rim or table; the drift's acceleration, some thousandths of the shake's,
is left out of the liquid's input.

Camera: pinhole, Kinect-v2-like by default (512x424, fx = fy = 365), at ``distance`` from the
centre of the surface, looking at it, tilted by ``camera_tilt_deg`` from the vertical (about the
world x axis). Sensor effects: axial noise ``sigma_z[mm] = 1.5 - 0.5 z + 0.3 z^2`` plus an
incidence term (Fankhauser 2015) times ``noise_scale``; flying pixels at depth edges; random
dropouts and no return at grazing incidence; 1 mm quantisation (depth scale 1000 units/m);
capture-time jitter (the recorded timestamp is the capture time); dropped frames.
Every random draw comes from ``seed`` (frame k uses the generator seeded with ``[seed, k]``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.core.liquid.model import LiquidModel, simulate_linear
from slosh_cli.errors import ModelError

KINECT_V2 = Intrinsics(512, 424, 365.0, 365.0, 255.5, 205.5)


MAX_SHAKE_PAST_S = 60.0
"""How long after the recording's end its shake may go on, s (simulated, never seen)."""


@dataclass(frozen=True)
class SynthConfig:
    """Everything that defines a synthetic recording (SI units, angles in degrees)."""

    omega_n: float
    xi: float
    duration: float = 10.0
    fps: float = 30.0
    distance: float = 0.8
    camera_tilt_deg: float = 15.0
    radius: float = 0.04
    fill: float = 0.08
    height: float = 0.11
    wall: float = 0.003
    amplitude_deg: float = 4.0
    still_s: float = 0.5
    excite_cycles: int = 2
    excite_dir_deg: float = 30.0
    noise_scale: float = 1.0
    dropout: float = 0.005
    flying: float = 0.5
    jitter_s: float = 0.002
    drop_frames: float = 0.02
    shake_move: float = 0.0
    shake_end_xy: tuple[float, float] = (0.0, 0.0)
    seed: int = 0
    intrinsics: Intrinsics = KINECT_V2

    def __post_init__(self) -> None:
        LiquidModel(self.omega_n, self.xi)  # validates omega_n, xi
        checks = [  # (parameter, valid?, what is valid); lazily, each may need the ones before
            ("duration", lambda: self.duration > 0, "duration must be > 0 s"),
            ("fps", lambda: 0 < self.fps <= 1000, "fps must be in (0, 1000]"),
            ("distance", lambda: 0.3 <= self.distance <= 5.0, "distance must be 0.3-5 m"),
            ("camera_tilt_deg", lambda: 0 <= self.camera_tilt_deg <= 60,
             "camera tilt must be 0-60 deg"),
            ("radius", lambda: self.radius > 0, "radius must be > 0 m"),
            ("fill", lambda: self.fill > 0, "fill must be > 0 m"),
            ("wall", lambda: self.wall > 0, "wall must be > 0 m"),
            ("height", lambda: self.height > self.fill, "glass height must exceed the fill depth"),
            ("amplitude_deg", lambda: 0 < self.amplitude_deg <= 20,
             "amplitude must be in (0, 20] deg"),
            ("still_s", lambda: self.still_s >= 0, "still must be >= 0 s"),
            ("excite_cycles", lambda: self.excite_cycles >= 1, "shake (excitation) cycles must be >= 1"),
            # the amplitude is set at the shake's end, so the render simulates up to it
            ("excite_cycles", lambda: self.still_s + self.excite_cycles * 2 * np.pi / self.omega_n
             <= self.duration + MAX_SHAKE_PAST_S, f"the shake (cycles x periods of omega_n) "
             f"must end within {MAX_SHAKE_PAST_S:g} s after the recording"),
            ("noise_scale", lambda: self.noise_scale >= 0, "noise scale must be >= 0"),
            ("dropout", lambda: 0 <= self.dropout < 0.5, "dropout must be in [0, 0.5)"),
            ("flying", lambda: 0 <= self.flying <= 1, "flying must be in [0, 1]"),
            ("jitter_s", lambda: 0 <= self.jitter_s < 0.25 / self.fps,
             "jitter must be >= 0 and < a quarter frame"),
            ("drop_frames", lambda: 0 <= self.drop_frames < 0.5,
             "drop-frame probability must be in [0, 0.5)"),
            ("shake_move", lambda: 0 <= self.shake_move <= 0.5, "shake move must be 0-0.5 m"),
            ("shake_end", lambda: float(np.hypot(*self.shake_end_xy)) <= 0.5,
             "the glass must end within 0.5 m"),
        ]
        for param, ok, msg in checks:
            if not ok():
                raise ModelError(msg, param=param)


@dataclass(frozen=True)
class Scene:
    """A prepared recording: camera pose, frame times, glass positions and surface tilts."""

    config: SynthConfig
    cam_pos: np.ndarray        # (3,) world
    cam_rot: np.ndarray        # (3, 3) camera-to-world, columns = camera x, y, z axes
    t: np.ndarray              # (N,) capture times of the frames kept, s
    glass_xy: np.ndarray       # (N, 2) glass axis position, m
    tau: np.ndarray            # (N, 2) surface tilt vector (rad)
    excite_end: float          # time the shake ends, s
    table_depth: np.ndarray | None = None   # (H, W) depth of the bare table, m
    table_cos: np.ndarray | None = None     # (H, W) cosine of its incidence angle

    @property
    def rest_normal_camera(self) -> np.ndarray:
        """The rest normal (world +z) in camera coordinates."""
        return self.cam_rot.T @ np.array([0.0, 0.0, 1.0])

    def roi_truth(self, fraction: float = 0.75) -> tuple[float, float, float]:
        """A disc (cx, cy, r pixels) on the visible surface at rest: centre of the surface,
        radius ``fraction`` of the inner radius (projected at the centre's depth), shrunk where
        the rim hides the surface under a tilted camera."""
        c = self.config
        # the near rim hides a band of the surface (width (height - fill) tan(tilt)) on the
        # camera side (-y): the visible part is centred hidden/2 further along +y
        hidden = (c.height - c.fill) * np.tan(np.radians(c.camera_tilt_deg))
        centre = np.array([self.glass_xy[-1, 0], self.glass_xy[-1, 1] + hidden / 2.0, c.fill])
        pc = self.cam_rot.T @ (centre - self.cam_pos)
        k = c.intrinsics
        u, v = k.fx * pc[0] / pc[2] + k.cx, k.fy * pc[1] / pc[2] + k.cy
        r_m = max(min(fraction * c.radius, 0.9 * (c.radius - hidden / 2.0)), 0.2 * c.radius)
        # foreshortening: the disc's short axis in the image shrinks by cos(tilt)
        r_px = k.fx * r_m / pc[2] * np.cos(np.radians(c.camera_tilt_deg))
        return float(u), float(v), float(r_px)


def _camera(c: SynthConfig) -> tuple[np.ndarray, np.ndarray]:
    b = np.radians(c.camera_tilt_deg)
    target = np.array([0.0, 0.0, c.fill])
    pos = target + c.distance * np.array([0.0, -np.sin(b), np.cos(b)])
    zc = (target - pos) / np.linalg.norm(target - pos)
    xc = np.array([1.0, 0.0, 0.0])
    yc = np.cross(zc, xc)
    return pos, np.stack([xc, yc, zc], axis=1)


def prepare(c: SynthConfig) -> Scene:
    """Frame times, glass motion and surface tilt of the whole recording."""
    rng = np.random.default_rng([c.seed, 10**6])
    w = c.omega_n
    t_exc0 = c.still_s
    t_exc1 = t_exc0 + c.excite_cycles * 2 * np.pi / w
    total = max(c.duration, t_exc1 + 1.0 / c.fps)
    dt = min(1e-3, 0.05 / w)
    grid = np.arange(0.0, total + 2.0 / c.fps, dt)
    on = (grid >= t_exc0) & (grid <= t_exc1)
    if c.shake_move > 0:
        x_unit, a_unit = _hand_shake(grid - t_exc0, w, t_exc1 - t_exc0)
    else:
        a_unit = np.where(on, np.sin(w * (grid - t_exc0)), 0.0)
    model = LiquidModel(c.omega_n, c.xi)
    states = simulate_linear(model, grid, a_unit[:, None])
    k1 = np.searchsorted(grid, t_exc1)
    x, v = states[k1, 0, 0], states[k1, 1, 0]
    env = np.hypot(x, (v + c.xi * w * x) / model.omega_d)
    gain = np.radians(c.amplitude_deg) / env
    u = np.array([np.cos(np.radians(c.excite_dir_deg)), np.sin(np.radians(c.excite_dir_deg))])
    tau_grid = states[:, 0, 0][:, None] * gain * u[None, :]
    if c.shake_move > 0:
        pos = c.shake_move * x_unit / np.abs(x_unit).max()
    else:
        # glass position: integrate the acceleration twice (trapezoid), acceleration gain * a_unit
        acc = gain * a_unit
        vel = np.concatenate([[0.0], np.cumsum((acc[1:] + acc[:-1]) / 2 * dt)])
        pos = np.concatenate([[0.0], np.cumsum((vel[1:] + vel[:-1]) / 2 * dt)])
        pos = np.where(grid > t_exc1, pos[k1], pos)  # the glass stands still after the shake
    n_nom = int(np.floor(c.duration * c.fps)) + 1
    t_nom = np.arange(n_nom) / c.fps
    t_cap = t_nom + (rng.normal(0.0, c.jitter_s, n_nom) if c.jitter_s > 0 else 0.0)
    t_cap = np.clip(t_cap, 0.0, None)
    keep = rng.random(n_nom) >= c.drop_frames
    keep[0] = keep[-1] = True
    t_cap = t_cap[keep]
    tau = np.stack([np.interp(t_cap, grid, tau_grid[:, j]) for j in range(2)], axis=1)
    gpos = np.interp(t_cap, grid, pos)
    glass_xy = gpos[:, None] * u[None, :]
    if any(c.shake_end_xy):
        r = np.clip((t_cap - t_exc0) / (t_exc1 - t_exc0), 0.0, 1.0)
        glass_xy = glass_xy + (r * r * (3 - 2 * r))[:, None] * np.asarray(c.shake_end_xy)[None, :]
    cam_pos, cam_rot = _camera(c)
    scene = Scene(c, cam_pos, cam_rot, t_cap, glass_xy, tau, float(t_exc1))
    table_depth, table_cos = _table(scene)
    return replace(scene, table_depth=table_depth, table_cos=table_cos)


def _hand_shake(s: np.ndarray, w: float, dur: float) -> tuple[np.ndarray, np.ndarray]:
    """Displacement ``sin(w s) sin^2(pi s / dur)`` on ``0 <= s <= dur`` (0 elsewhere) and its
    second derivative (product rule, exact)."""
    k = np.pi / dur
    on = (s >= 0) & (s <= dur)
    a, da, dda = np.sin(w * s), w * np.cos(w * s), -w * w * np.sin(w * s)
    b, db, ddb = np.sin(k * s) ** 2, k * np.sin(2 * k * s), 2 * k * k * np.cos(2 * k * s)
    return np.where(on, a * b, 0.0), np.where(on, dda * b + 2 * da * db + a * ddb, 0.0)


def _sigma_mm(z: np.ndarray, cos_inc: np.ndarray) -> np.ndarray:
    theta = np.arccos(np.clip(cos_inc, 0.05, 1.0))
    return (1.5 - 0.5 * z + 0.3 * z**2
            + 0.1 * z**1.5 * theta**2 / (np.pi / 2 - theta) ** 2)


def _first_valid(cands: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    s = np.stack(cands)
    idx = np.argmin(s, axis=0)
    return np.take_along_axis(s, idx[None], 0)[0], idx


def _glass_window(scene: Scene, k: int, margin: int = 4) -> tuple[int, int, int, int]:
    """Pixel window (y0, y1, x0, x1) that contains the glass in frame ``k``."""
    c, K = scene.config, scene.config.intrinsics
    gx, gy = scene.glass_xy[k]
    ro = c.radius + c.wall
    corners = np.array([[gx + sx * ro, gy + sy * ro, z] for sx in (-1, 1) for sy in (-1, 1)
                        for z in (0.0, c.height)])
    pc = (corners - scene.cam_pos) @ scene.cam_rot
    us = K.fx * pc[:, 0] / pc[:, 2] + K.cx
    vs = K.fy * pc[:, 1] / pc[:, 2] + K.cy
    x0 = int(np.clip(np.floor(us.min()) - margin, 0, K.width))
    x1 = int(np.clip(np.ceil(us.max()) + margin + 1, 0, K.width))
    y0 = int(np.clip(np.floor(vs.min()) - margin, 0, K.height))
    y1 = int(np.clip(np.ceil(vs.max()) + margin + 1, 0, K.height))
    return y0, y1, x0, x1


def _directions(scene: Scene, y0: int, y1: int, x0: int, x1: int) -> np.ndarray:
    K = scene.config.intrinsics
    v, u = np.mgrid[y0:y1, x0:x1].astype(float)
    d_cam = np.stack([(u - K.cx) / K.fx, (v - K.cy) / K.fy, np.ones_like(u)], axis=-1)
    return d_cam @ scene.cam_rot.T              # world direction with camera-z component 1


def render_clean(scene: Scene, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Noise-free depth (m, 0 = no return) and the cosine of the incidence angle, frame ``k``.

    The table is computed over the whole image, the glass only in the window that contains it.
    """
    K = scene.config.intrinsics
    if scene.table_depth is None:
        depth, cos_inc = _table(scene)
    else:
        depth, cos_inc = scene.table_depth.copy(), scene.table_cos.copy()
    y0, y1, x0, x1 = _glass_window(scene, k)
    if y1 > y0 and x1 > x0:
        dw, cw = _render_window(scene, k, _directions(scene, y0, y1, x0, x1))
        depth[y0:y1, x0:x1] = dw
        cos_inc[y0:y1, x0:x1] = cw
    assert depth.shape == (K.height, K.width)
    return depth, cos_inc


def _table(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    K = scene.config.intrinsics
    D = _directions(scene, 0, K.height, 0, K.width)
    Dz = D[..., 2]
    s = np.where(Dz < 0, -scene.cam_pos[2] / np.where(Dz < 0, Dz, -1), 0.0)
    cos_inc = np.abs(Dz) / np.linalg.norm(D, axis=-1)
    return s, cos_inc


def _render_window(scene: Scene, k: int, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = scene.config
    C = scene.cam_pos
    gx, gy = scene.glass_xy[k]
    inf = np.full(D.shape[:2], np.inf)
    Dz = D[..., 2]
    ro, ri, H = c.radius + c.wall, c.radius, c.height
    # table
    s_tab = np.where(Dz < 0, -C[2] / np.where(Dz < 0, Dz, -1), inf)
    # rim (z = H, ri <= r <= ro)
    s_rim = (H - C[2]) / np.where(Dz < 0, Dz, -1)
    xr, yr = C[0] + s_rim * D[..., 0] - gx, C[1] + s_rim * D[..., 1] - gy
    r2 = xr**2 + yr**2
    s_rim = np.where((Dz < 0) & (r2 >= ri**2) & (r2 <= ro**2) & (s_rim > 0), s_rim, inf)
    # cylinders
    ox, oy = C[0] - gx, C[1] - gy
    a = D[..., 0] ** 2 + D[..., 1] ** 2
    b = 2 * (ox * D[..., 0] + oy * D[..., 1])
    tau = scene.tau[k]
    n = np.array([tau[0], tau[1], np.sqrt(max(1.0 - tau @ tau, 0.0))])
    p0 = np.array([gx, gy, c.fill])

    def cyl(radius: float, zlo_fn) -> np.ndarray:
        cc = ox**2 + oy**2 - radius**2
        disc = b * b - 4 * a * cc
        sq = np.sqrt(np.clip(disc, 0, None))
        best = inf
        for s in ((-b - sq) / (2 * a), (-b + sq) / (2 * a)):
            z = C[2] + s * Dz
            ok = (disc > 0) & (s > 0) & (z <= H) & (z >= zlo_fn(s))
            best = np.minimum(best, np.where(ok, s, inf))
        return best

    s_out = cyl(ro, lambda s: 0.0)

    def surf_z(s: np.ndarray) -> np.ndarray:
        x = C[0] + s * D[..., 0] - gx
        y = C[1] + s * D[..., 1] - gy
        return c.fill - (n[0] * x + n[1] * y) / n[2]

    s_in = cyl(ri, surf_z)
    nd = D @ n
    s_liq = (n @ (p0 - C)) / np.where(np.abs(nd) > 1e-9, nd, 1e-9)
    xl, yl = C[0] + s_liq * D[..., 0] - gx, C[1] + s_liq * D[..., 1] - gy
    s_liq = np.where((s_liq > 0) & (xl**2 + yl**2 < ri**2), s_liq, inf)
    depth, which = _first_valid([s_tab, s_rim, s_out, s_in, s_liq])
    # incidence: ray direction vs surface normal
    dn = D / np.linalg.norm(D, axis=-1, keepdims=True)
    p = C + depth[..., None] * D
    radial = np.stack([p[..., 0] - gx, p[..., 1] - gy, np.zeros_like(depth)], -1)
    radial /= np.maximum(np.linalg.norm(radial, axis=-1, keepdims=True), 1e-12)
    up = np.array([0.0, 0.0, 1.0])
    nrm = np.where(((which == 2) | (which == 3))[..., None], radial, up)
    nrm = np.where((which == 4)[..., None], n, nrm)
    cos_inc = np.abs(np.sum(dn * nrm, axis=-1))
    depth = np.where(np.isfinite(depth), depth, 0.0)
    return depth, cos_inc


def render_frame(scene: Scene, k: int) -> np.ndarray:
    """Frame ``k`` as the sensor gives it: uint16 depth in mm (0 = no data)."""
    c = scene.config
    rng = np.random.default_rng([c.seed, k])
    depth, cos_inc = render_clean(scene, k)
    valid = depth > 0
    # flying pixels: mixed returns where the depth jumps by more than 2 cm
    if c.flying > 0:
        pad = np.pad(depth, 1, mode="edge")
        nb = np.stack([pad[:-2, 1:-1], pad[2:, 1:-1], pad[1:-1, :-2], pad[1:-1, 2:]])
        dmax, dmin = nb.max(axis=0), nb.min(axis=0)
        edge = valid & ((dmax - depth > 0.02) | (depth - dmin > 0.02))
        fly = edge & (rng.random(depth.shape) < c.flying)
        far = np.where(dmax - depth > 0.02, dmax, dmin)
        wmix = rng.random(depth.shape)
        depth = np.where(fly, depth + wmix * (far - depth), depth)
    sigma = _sigma_mm(depth, cos_inc) * 1e-3 * c.noise_scale
    depth = depth + rng.standard_normal(depth.shape) * sigma
    drop = (rng.random(depth.shape) < c.dropout) | (cos_inc < 0.17) | (depth < 0.5) | (depth > 4.5)
    depth = np.where(valid & ~drop, depth, 0.0)
    return np.clip(np.round(depth * 1000.0), 0, 65535).astype(np.uint16)
