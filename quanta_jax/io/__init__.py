"""Output: one HDF5 file per run (h5py), an XDMF index beside it for ParaView, readers."""
from quanta_jax.io.hdf5 import OutputError, RunData, RunWriter, claim_output, load

__all__ = ["OutputError", "RunData", "RunWriter", "claim_output", "load"]
