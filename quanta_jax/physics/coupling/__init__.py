"""BPM-SPH coupling: how fluid particles and solid discs push on each other.

* ``momentum_exchange``: the Lanari & Fakhimi (2015) contact impulse (QUANTA's method).
* ``dummy_particles``: SPH boundary particles carried by the discs (Adami, Hu & Adams 2012
  applied to moving bodies); the fluid's force on them is summed back onto their discs.
"""
