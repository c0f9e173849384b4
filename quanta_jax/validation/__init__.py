"""Validations (the lab layer): bundled cases run against analytical or published values.

Each entry of ``VALIDATIONS`` is ``fn(tier, precision) -> bool`` and prints its table;
``quanta validate NAME --tier coarse|full|study`` calls it.
"""
from quanta_jax.validation.biaxial import validate_biaxial, validate_biaxial_flat_joints
from quanta_jax.validation.brazilian import validate_brazilian
from quanta_jax.validation.cantilever import validate_cantilever
from quanta_jax.validation.cavity import validate_cavity, validate_cavity_re1
from quanta_jax.validation.channel_flow import validate_channel_flow
from quanta_jax.validation.compression import validate_compression
from quanta_jax.validation.coupling import validate_coupling
from quanta_jax.validation.dam_break import validate_dam_break
from quanta_jax.validation.energy import validate_energy
from quanta_jax.validation.floating import validate_floating
from quanta_jax.validation.gas_cylinder import validate_gas_cylinder
from quanta_jax.validation.hydrostatic import validate_hydrostatic
from quanta_jax.validation.impact import validate_impact
from quanta_jax.validation.lac_du_bonnet import (
    validate_lac_du_bonnet,
    validate_lac_du_bonnet_flat_joints,
)
from quanta_jax.validation.loading_rate import validate_loading_rate
from quanta_jax.validation.lock_exchange import validate_lock_exchange
from quanta_jax.validation.poiseuille import validate_poiseuille, validate_poiseuille_quanta
from quanta_jax.validation.sod import validate_sod
from quanta_jax.validation.viscous_cylinder import (
    validate_viscous_cylinder,
    validate_wide_cylinder,
)
from quanta_jax.validation.wavemaker import validate_wavemaker

VALIDATIONS = {
    "poiseuille": validate_poiseuille,
    "poiseuille_quanta": validate_poiseuille_quanta,
    "hydrostatic": validate_hydrostatic,
    "sod": validate_sod,
    "cavity": validate_cavity,
    "cavity_re1": validate_cavity_re1,
    "cantilever": validate_cantilever,
    "impact": validate_impact,
    "energy": validate_energy,
    "compression": validate_compression,
    "brazilian": validate_brazilian,
    "biaxial": validate_biaxial,
    "biaxial_flat_joints": validate_biaxial_flat_joints,
    "lac_du_bonnet": validate_lac_du_bonnet,
    "lac_du_bonnet_flat_joints": validate_lac_du_bonnet_flat_joints,
    "loading_rate": validate_loading_rate,
    "lock_exchange": validate_lock_exchange,
    "dam_break": validate_dam_break,
    "coupling": validate_coupling,
    "gas_cylinder": validate_gas_cylinder,
    "viscous_cylinder": validate_viscous_cylinder,
    "wide_cylinder": validate_wide_cylinder,
    "floating": validate_floating,
    "wavemaker": validate_wavemaker,
    "channel_flow": validate_channel_flow,
}
