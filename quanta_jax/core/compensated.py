"""Compensated (Kahan / two-sum) accumulation, so that float32 displacements keep the
precision that stiff solids need.

A disc's displacement grows by v dt each step.  In float32 an increment of 4e-9 m added to a
displacement of 4.5e-4 m (ulp 3e-11 m) loses ~1 % of itself every step; the lost parts walk
randomly and heat an undamped bonded lattice (measured: +1.2 % energy over 1e5 steps).
Keeping the rounding error in a second array (hi + lo) makes the accumulated displacement
as accurate as float64 (measured: the drift vanishes).  Pair differences use both parts:
(hi_j - hi_i) + (lo_j - lo_i), where the hi parts of nearby values subtract exactly.
"""
from __future__ import annotations


def compensated_add(hi, lo, increment):
    """``(hi', lo')`` with hi' + lo' = hi + lo + increment to about twice the working
    precision (Knuth's two-sum, then renormalised so |lo'| <= ulp(hi') / 2)."""
    s = hi + increment
    b = s - hi
    err = (hi - (s - b)) + (increment - b)
    lo = lo + err
    new_hi = s + lo
    return new_hi, lo - (new_hi - s)

