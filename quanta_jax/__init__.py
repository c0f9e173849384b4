"""quanta_jax: a 2D differentiable simulator of multi-phase solid-fluid media in JAX."""
from quanta_jax._version import __version__  # noqa: F401
from quanta_jax.core.discs import DiscKind  # noqa: E402
from quanta_jax.core.state import Kind  # noqa: E402
from quanta_jax.driver.prepare import prepare  # noqa: E402
from quanta_jax.driver.run import RunResult, run  # noqa: E402
from quanta_jax.driver.simulation import Simulation  # noqa: E402
from quanta_jax.io.hdf5 import OutputError, load  # noqa: E402
from quanta_jax.scenes import Scene, SceneError, validate  # noqa: E402
from quanta_jax.scenes.cases import case_names, load_case  # noqa: E402

__all__ = ["DiscKind", "Kind", "OutputError", "RunResult", "Scene", "SceneError",
           "Simulation", "case_names", "load", "load_case", "prepare", "run", "validate"]
