"""The BPM-SPH coupling effects a scene may list (exactly one in a scene with fluid and
discs), and what each means.  ``quanta_jax.compose.coupled_step`` traces only the one
listed."""
from __future__ import annotations

COUPLING_EFFECTS = {
    "dummy_particle_coupling": "SPH wall particles ride on the discs and give the fluid "
                               "kernel support, pressure and no-slip; their force goes back "
                               "to the discs (Adami, Hu & Adams 2012; needs 'adami_walls')",
    "momentum_exchange_coupling": "contact impulse / penalty spring between overlapping "
                                  "fluid particles and discs (Lanari & Fakhimi 2015; QUANTA)",
}
