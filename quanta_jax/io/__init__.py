"""Output: one HDF5 file per run (h5py), an XDMF index beside it for ParaView, readers."""
from quanta_jax.io.hdf5 import RunData, RunWriter, load

__all__ = ["RunData", "RunWriter", "load"]
