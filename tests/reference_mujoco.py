"""A second reference for the nonlinear model: MuJoCo's ball-joint pendulum (slow tests only).

A point mass m on a massless rod of length L = g / omega_n^2 hangs from a ball joint. In the
pivot's frame the pivot acceleration a(t) acts as extra gravity, so MuJoCo's gravity is set to
-(g e_z + a) at the middle of every step (the input of tests/reference_sloshing.py's pieces);
the ball joint's damping d = 2 xi omega_n m L^2 is the damping on the motion relative to the
container. The bob is axisymmetric about the rod (inertia 2e-4 m L^2 across it — it adds 2e-4 to
the swing's m L^2 — and twice that about it, MuJoCo's A + B >= C), so its spin about the rod
stays zero and does not enter the swing; the spin inertia only keeps the damped spin mode slow
enough for explicit RK4. Fixed step; the angle of the surface normal
n = R e_z is sampled at every step.
"""

from __future__ import annotations

import math

import numpy as np


def mujoco_nonlinear_max(omega_n: float, xi: float, pieces, tail_periods: float = 3.0,
                         dt: float = 1e-4, g: float = 9.80665) -> float:
    """Largest sloshing angle (rad) over the pieces and a free tail of ``tail_periods``."""
    import mujoco

    length = g / omega_n**2
    damping = 2.0 * xi * omega_n * length * length
    i_perp = 2e-4 * length * length
    xml = f"""<mujoco><option timestep="{dt}" integrator="RK4" gravity="0 0 -{g}"/>
      <worldbody><body name="bob"><joint name="ball" type="ball" damping="{damping}"/>
      <inertial pos="0 0 {-length}" mass="1" diaginertia="{i_perp} {i_perp} {2 * i_perp}"/>
      </body></worldbody>
      </mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    rot = np.zeros(9)
    best = 0.0
    t = pieces[0].t0
    end = pieces[-1].t1 + tail_periods * 2 * math.pi / omega_n
    for p in [*pieces, None]:
        t1 = end if p is None else p.t1
        while t < t1 - 1e-12:
            h = min(dt, t1 - t)
            model.opt.timestep = h
            a = np.zeros(3) if p is None else p.a0 + p.slope * (t + 0.5 * h - p.t0)
            model.opt.gravity[:] = -(np.array([0.0, 0.0, g]) + a)
            mujoco.mj_step(model, data)
            t += h
            mujoco.mju_quat2Mat(rot, data.qpos)
            n = rot.reshape(3, 3)[:, 2]
            best = max(best, math.atan2(math.hypot(n[0], n[1]), n[2]))
    return best


def mujoco_turning_max(omega_n: float, xi: float, pieces, axis, phi, r_fixed,
                       tail_periods: float = 3.0, dt: float = 1e-4, g: float = 9.80665,
                       spin_inertia: float = 5e-5):
    """Largest alpha_rel (rad) of the ball-joint pendulum in a container that turns, over the
    pieces and a free tail, and the largest error of the container's turn (rad).

    The container's orientation is ``Rot(axis, phi(t)) r_fixed``: a heavy body (1e7 kg m^2,
    centred on the pivot) on a hinge about ``axis`` at the pivot, driven by the torque
    I phi''(t) at the middle of every step (the pendulum's reaction, <= m g L, turns it by
    < 1e-8 rad over a few seconds: the error returned); the container frame is a child of it
    rotated by ``r_fixed``, and the pendulum's ball joint hangs from that frame. MuJoCo's ball
    joint damping acts on the joint velocity, the bob's angular velocity *relative to the
    container*: d = 2 xi omega_n I (I the bob's inertia across the rod about the pivot) on it is
    the model's damping on n' - w_c x n. The bob's inertia about its centre (``spin_inertia``
    m L^2 across the rod, twice that about it) is compensated exactly in the swing: the bob sits
    at the radius at which the physical pendulum equals the simple one of length L. About the
    rod it is not: a container turning at w_c spins the bob up, and its spin couples into the
    swing gyroscopically by about spin_inertia w_c / omega_n relative (2e-4: 0.004 deg on a
    30 deg swing turning at 7 rad/s; hence 5e-5). Explicit RK4 needs the spin's damping rate
    2 xi omega_n / (2 spin_inertia) below ~2.7 / dt. The pivot's
    translation is, as in :func:`mujoco_nonlinear_max`, the gravity -(g e_z + a(t)) of the
    (non-rotating) pivot frame. ``phi(t)`` returns (phi, phi'').
    """
    import mujoco
    from scipy.spatial.transform import Rotation

    length = g / omega_n**2
    i_perp = spin_inertia * length * length
    # the bob at r with inertia i_perp across the rod is the simple pendulum of length
    # (m r^2 + i_perp) / (m r) = L exactly (gravity and the pivot's acceleration both act with
    # m r); so r solves r^2 - L r + i_perp = 0, and the damping is 2 xi w (m r^2 + i_perp)
    r = 0.5 * (length + math.sqrt(length * length - 4.0 * i_perp))
    damping = 2.0 * xi * omega_n * r * length
    big = 1e7
    qx, qy, qz, qw = Rotation.from_matrix(r_fixed).as_quat()
    ax = " ".join(f"{v:.17g}" for v in axis)
    xml = f"""<mujoco><option timestep="{dt}" integrator="RK4" gravity="0 0 -{g}"/>
      <worldbody><body name="turn"><joint name="hinge" type="hinge" axis="{ax}"/>
      <inertial pos="0 0 0" mass="{big}" diaginertia="{big} {big} {big}"/>
      <body name="container" quat="{qw:.17g} {qx:.17g} {qy:.17g} {qz:.17g}">
      <inertial pos="0 0 0" mass="1e-3" diaginertia="1e-9 1e-9 1e-9"/>
      <body name="bob"><joint name="ball" type="ball" damping="{damping}"/>
      <inertial pos="0 0 {-r}" mass="1" diaginertia="{i_perp} {i_perp} {2 * i_perp}"/>
      </body></body></body></worldbody>
      </mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qpos[1:5] = [qw, -qx, -qy, -qz]          # the bob hangs vertically at the start
    mujoco.mj_forward(model, data)
    bob = model.body("bob").id
    cont = model.body("container").id
    best = 0.0
    turn_err = 0.0
    t = pieces[0].t0
    end = pieces[-1].t1 + tail_periods * 2 * math.pi / omega_n
    for p in [*pieces, None]:
        t1 = end if p is None else p.t1
        while t < t1 - 1e-12:
            h = min(dt, t1 - t)
            model.opt.timestep = h
            tm = t + 0.5 * h
            a = np.zeros(3) if p is None else p.a0 + p.slope * (tm - p.t0)
            model.opt.gravity[:] = -(np.array([0.0, 0.0, g]) + a)
            data.qfrc_applied[0] = big * phi(min(tm, pieces[-1].t1))[1] if p is not None else 0.0
            mujoco.mj_step(model, data)
            t += h
            n = data.xmat[bob].reshape(3, 3)[:, 2]
            z = data.xmat[cont].reshape(3, 3)[:, 2]
            best = max(best, math.atan2(np.linalg.norm(np.cross(n, z)), float(n @ z)))
            turn_err = max(turn_err, abs(data.qpos[0] - phi(min(t, pieces[-1].t1))[0]))
    return best, turn_err
