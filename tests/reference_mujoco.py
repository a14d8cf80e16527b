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
