"""Analytical solutions used by the validations."""
from __future__ import annotations

import numpy as np


def poiseuille_startup(y, t, F, nu, L, terms: int = 200):
    """Start-up plane Poiseuille flow between plates at y = 0 and y = L driven by F
    (Morris, Fox & Zhu 1997, eq. 21):

        u = F/(2 nu) y (L - y) - sum_n 4 F L^2 / (nu pi^3 (2n+1)^3)
                                  sin((2n+1) pi y / L) exp(-(2n+1)^2 pi^2 nu t / L^2)
    """
    y = np.asarray(y, dtype=np.float64)
    u = F / (2 * nu) * y * (L - y)
    for n in range(terms):
        k = 2 * n + 1
        u -= (4 * F * L**2 / (nu * np.pi**3 * k**3) * np.sin(k * np.pi * y / L)
              * np.exp(-(k**2) * np.pi**2 * nu * t / L**2))
    return u


def _riemann_f(p, rho_k, p_k, gamma):
    """Toro (2009) eq. 4.6-4.7: f_K(p) and f_K'(p), shock (p > p_K) or rarefaction."""
    c_k = np.sqrt(gamma * p_k / rho_k)
    if p > p_k:
        a, b = 2.0 / ((gamma + 1.0) * rho_k), (gamma - 1.0) / (gamma + 1.0) * p_k
        f = (p - p_k) * np.sqrt(a / (p + b))
        return f, np.sqrt(a / (b + p)) * (1.0 - 0.5 * (p - p_k) / (b + p))
    ex = (gamma - 1.0) / (2.0 * gamma)
    f = 2.0 * c_k / (gamma - 1.0) * ((p / p_k) ** ex - 1.0)
    return f, (p / p_k) ** (-(gamma + 1.0) / (2.0 * gamma)) / (rho_k * c_k)


def riemann_star(left, right, gamma, tol=1e-12):
    """Star-region pressure and velocity of the Riemann problem for the Euler equations of
    an ideal gas (Toro 2009, "Riemann Solvers and Numerical Methods for Fluid Dynamics",
    3rd ed., ch. 4.2-4.3): Newton iteration on f_L(p) + f_R(p) + u_R - u_L = 0 from the
    two-rarefaction guess.  ``left``/``right`` = (rho, u, p).  Returns (p*, u*)."""
    (rl, ul, pl), (rr, ur, pr) = left, right
    cl, cr = np.sqrt(gamma * pl / rl), np.sqrt(gamma * pr / rr)
    ex = (gamma - 1.0) / (2.0 * gamma)
    p = ((cl + cr - 0.5 * (gamma - 1.0) * (ur - ul)) / (cl / pl**ex + cr / pr**ex)) ** (1 / ex)
    for _ in range(100):
        fl, dl = _riemann_f(p, rl, pl, gamma)
        fr, dr = _riemann_f(p, rr, pr, gamma)
        p_new = max(p - (fl + fr + ur - ul) / (dl + dr), tol)
        done = abs(p_new - p) < tol * 0.5 * (p_new + p)
        p = p_new
        if done:
            break
    fl, _ = _riemann_f(p, rl, pl, gamma)
    fr, _ = _riemann_f(p, rr, pr, gamma)
    return p, 0.5 * (ul + ur) + 0.5 * (fr - fl)


def riemann_solution(x, t, left, right, gamma, x0=0.0):
    """Exact (rho, u, p) at positions ``x`` and time t > 0 of the Riemann problem with the
    discontinuity at ``x0`` (Toro 2009, sec. 4.5, sampling the wave pattern: a shock or a
    rarefaction on each side of the contact u*)."""
    ps, us = riemann_star(left, right, gamma)
    g = gamma
    gm, gp = (g - 1.0) / (g + 1.0), (g - 1.0) / (2.0 * g)
    s = (np.asarray(x, dtype=np.float64) - x0) / t
    rho, u, p = np.empty_like(s), np.empty_like(s), np.empty_like(s)
    for side, (rk, uk, pk), sign in (("L", left, -1.0), ("R", right, 1.0)):
        ck = np.sqrt(g * pk / rk)
        on = s < us if side == "L" else s >= us
        # sign = -1 (left): waves travel at u - c; +1 (right): u + c
        if ps > pk:  # shock
            rho_s = rk * (ps / pk + gm) / (gm * ps / pk + 1.0)
            speed = uk + sign * ck * np.sqrt((g + 1) / (2 * g) * ps / pk + (g - 1) / (2 * g))
            ahead = on & ((s < speed) if side == "L" else (s > speed))
            star = on & ~ahead
            rho[star], u[star], p[star] = rho_s, us, ps
        else:  # rarefaction
            rho_s = rk * (ps / pk) ** (1.0 / g)
            c_s = ck * (ps / pk) ** gp
            head, tail = uk + sign * ck, us + sign * c_s
            ahead = on & ((s < head) if side == "L" else (s > head))
            star = on & ((s > tail) if side == "L" else (s < tail))
            fan = on & ~ahead & ~star
            rho[star], u[star], p[star] = rho_s, us, ps
            uf = 2.0 / (g + 1.0) * (-sign * ck + (g - 1.0) / 2.0 * uk + s[fan])
            cf = 2.0 / (g + 1.0) * ck - sign * gm * (uk - s[fan])
            rho[fan] = rk * (cf / ck) ** (2.0 / (g - 1.0))
            u[fan], p[fan] = uf, pk * (cf / ck) ** (2.0 * g / (g - 1.0))
        rho[ahead], u[ahead], p[ahead] = rk, uk, pk
    return rho, u, p
