"""Two-disc normal impact with the linear spring-dashpot contact.

Analytical (linear spring k = K_n, dashpot 2 zeta sqrt(m_eff k), contact ends when the
overlap returns to zero): zeta = -ln(e) / sqrt(pi^2 + ln(e)^2), contact duration
t_c = pi / (omega_n sqrt(1 - zeta^2)), omega_n = sqrt(k / m_eff), restitution e.
Measured from every step of the rollout; contact start and end are interpolated linearly
between steps.
"""
from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from quanta_jax.driver.prepare import prepare
from quanta_jax.lab.rollout import rollout
from quanta_jax.scenes.model import DiscGroup, Numerics, Scene, SceneDomain, Solid

RADIUS, DENSITY, MODULUS, SPEED = 0.01, 2650.0, 1e8, 0.1


def damping_ratio(e: float) -> float:
    return -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)


def impact_scene(e: float, steps_per_contact: int = 400, precision: str = "float64") -> Scene:
    """Two equal discs 1 mm apart approaching at +-SPEED."""
    mass = DENSITY * math.pi * RADIUS**2
    k = MODULUS * 1.0  # K_n = E_c t for equal discs
    t_c = math.pi / (math.sqrt(k / (0.5 * mass)) * math.sqrt(1 - damping_ratio(e) ** 2))
    gap = 1e-3
    return Scene(
        name=f"impact_e{e:g}", domain=SceneDomain((-0.05, -0.05), (0.05, 0.05)),
        effects=("linear_contact", "contact_dashpots"),
        solids=(Solid("rock", DENSITY, contact_modulus=MODULUS, contact_stiffness_ratio=2.5,
                      normal_damping=damping_ratio(e)),),
        discs=(DiscGroup("a", "rock", positions=((-RADIUS - gap / 2, 0.0),), radii=(RADIUS,),
                         velocity=(SPEED, 0.0)),
               DiscGroup("b", "rock", positions=((RADIUS + gap / 2, 0.0),), radii=(RADIUS,),
                         velocity=(-SPEED, 0.0))),
        numerics=Numerics(t_end=gap / (2 * SPEED) + 2 * t_c, output_every=None,
                          output_times=(gap / (2 * SPEED) + 2 * t_c,),
                          dt=t_c / steps_per_contact, precision=precision))


def measure_impact(e: float, steps_per_contact: int = 400, precision: str = "float64") -> dict:
    scene = impact_scene(e, steps_per_contact, precision)
    sim = prepare(scene)

    def observe(s, n, p):
        gap = jnp.abs(s.r[1, 0] - s.r[0, 0]) - s.radius[0] - s.radius[1]
        return {"overlap": -gap, "v_rel": s.v[1, 0] - s.v[0, 0], "t": s.t}

    _, _, obs = rollout(sim, sim.n_steps, observe)
    ov, t = obs["overlap"], obs["t"]
    on = np.nonzero(ov > 0)[0]
    k0, k1 = on[0], on[-1]

    def cross(a):  # interpolate the zero of the overlap between steps a and a + 1
        return t[a] + (t[a + 1] - t[a]) * (0 - ov[a]) / (ov[a + 1] - ov[a])

    duration = cross(k1) - cross(k0 - 1)
    restitution = -obs["v_rel"][-1] / (-2 * SPEED)
    mass = DENSITY * math.pi * RADIUS**2
    zeta = damping_ratio(e)
    t_exact = math.pi / (math.sqrt(MODULUS / (0.5 * mass)) * math.sqrt(1 - zeta**2))
    return {"e": e, "restitution": float(restitution), "duration": float(duration),
            "duration_exact": t_exact, "dt": sim.dt}


def validate_impact(tier: str = "full", precision: str = "float64") -> bool:
    """Restitution and contact duration for e = 0.9, 0.5, 0.1 within 1 %."""
    steps = 400  # 100 steps per contact: e = 0.1 off by 4.4 % (float64)
    ok = True
    print(f"two-disc impact, linear spring-dashpot, {steps} steps per contact, {precision}")
    print(f"{'e':>5} {'e measured':>11} {'err %':>7} {'t_c [s]':>11} {'t_c exact':>11} "
          f"{'err %':>7}")
    for e in (0.9, 0.5, 0.1):
        m = measure_impact(e, steps, precision)
        ee = 100 * abs(m["restitution"] / e - 1)
        et = 100 * abs(m["duration"] / m["duration_exact"] - 1)
        ok &= ee <= 1.0 and et <= 1.0
        print(f"{e:5.2f} {m['restitution']:11.5f} {ee:7.3f} {m['duration']:11.4e} "
              f"{m['duration_exact']:11.4e} {et:7.3f}")
    print("goal: both within 1 %:", "met" if ok else "MISSED")
    return ok
