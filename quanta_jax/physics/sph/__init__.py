"""Weakly compressible SPH: kernels, density, equations of state, forces, walls."""
