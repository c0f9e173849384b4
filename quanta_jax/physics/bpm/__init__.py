"""Bonded Particle Model physics (Potyondy & Cundall 2004): pure functions of arrays."""
