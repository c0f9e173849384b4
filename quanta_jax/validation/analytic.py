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
