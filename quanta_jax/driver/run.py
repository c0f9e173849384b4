"""The run loop.

Inside: ``lax.scan`` over ``chunk_steps`` steps (a loop of the chunk's own step count where
the schedule's chunks differ in length), jitted, with the neighbour list updated
(skin check) each step.  Outside, per chunk: neighbour-overflow check (reallocate from the
end-of-chunk positions and redo the chunk; a chunk that overflows again is replayed step by
step, since a non-finite particle overflows any list), health check (NaN/Inf, runaway
density, escaped particles), output frames, progress bar.  Nothing in the hot loop touches
the host.
"""
from __future__ import annotations

import contextlib
import dataclasses
import signal
import threading
import time
from pathlib import Path
from typing import Optional

import h5py
import jax
import jax.numpy as jnp
import numpy as np

from quanta_jax.core.neighbours import (
    cell_list_overflowed,
    overflow_flag,
    pair_buffer_overflowed,
)
from quanta_jax.driver.guards import InstabilityError, diagnose, is_healthy
from quanta_jax.driver.prepare import build
from quanta_jax.driver.progress import Progress
from quanta_jax.driver.reallocation import MAX_REALLOCATIONS, reallocate
from quanta_jax.driver.simulation import Simulation
from quanta_jax.io.checkpoint import read_checkpoint, restore
from quanta_jax.io.hdf5 import OutputError, RunWriter, claim_output, write_unstarted
from quanta_jax.scenes.model import Scene
from quanta_jax.scenes.size import scene_size
from quanta_jax.scenes.validate import validate

MAX_PAIRS_PER_PARTICLE = 100  # a 2D kernel support holds ~10-30 neighbours at rest


@dataclasses.dataclass
class RunResult:
    simulation: Simulation
    state: object
    nbrs: object
    frames: list  # dicts of numpy arrays (t, r, v, rho, p), also written to ``path``
    path: Optional[Path]
    log: dict


def make_chunk(sim: Simulation):
    """jit of one chunk: ``chunk(state, nbrs, params)`` scans ``chunk_steps`` steps,
    ``chunk(state, nbrs, params, steps)`` (an int32 array) loops ``steps`` of them (a
    schedule whose chunks differ in length, compiled once); retraced only when the buffer
    size changes."""
    step = sim.step

    def chunk(state, nbrs, params, steps=None):
        def advance(carry):
            s, n = carry
            new, n = step(s, n, params)
            # once a rebuild overflows, the list misses pairs: hold the last good state so
            # the redone chunk's bigger list is sized from valid positions
            held = overflow_flag(n)
            new = jax.tree_util.tree_map(lambda a, b: jnp.where(held, a, b), s, new)
            return new, n

        if steps is None:
            return jax.lax.scan(lambda c, _: (advance(c), None), (state, nbrs), None,
                                length=sim.chunk_steps)[0]
        return jax.lax.fori_loop(0, steps, lambda i, c: advance(c), (state, nbrs))

    return jax.jit(chunk)


def _capacity(nbrs) -> int:
    lists = nbrs if isinstance(nbrs, tuple) else (nbrs,)
    return sum(int(n.idx.shape[1]) for n in lists if n is not None)


def _stop(writer, out, state, msg: str):
    """Keep the last good state on disk and raise :class:`InstabilityError` with ``msg``."""
    if writer:
        writer.write_last_good(state)
        msg += f" Last good state (step {int(state.step)}) saved in {out}."
    raise InstabilityError(msg, int(state.step), [])


def _unstable(sim, writer, out, state, nbrs, c, new_state, always=False):
    """Replay chunk ``c`` from its good start ``state`` one step at a time; raise
    :class:`InstabilityError` naming the first bad step and particles, with the last good
    state on disk.  If every step checks out, raise only when ``always``."""
    found = diagnose(sim, state, nbrs, sim.steps_in_chunk(c))
    if found is None and not always:
        return
    msg, step, worst, good = found if found else (
        f"run went unstable in chunk {c} (steps {int(state.step)}-"
        f"{int(new_state.step)})", None, [], state)
    if writer:
        writer.write_last_good(good)
        msg += f" Last good state (step {int(good.step)}) saved in {out}:/last_good."
    raise InstabilityError(msg, step, worst)


def _sizes(nbrs) -> str:
    """Each buffer's size for the log: pairs (of them fluid-wall, where the list keeps
    those first), and the cell slots where it keeps a cell list (a cell-list overflow grows
    only those)."""
    lists = nbrs if isinstance(nbrs, tuple) else (nbrs,)
    return " + ".join(
        f"{n.idx.shape[1]} pairs"
        + (f", {n.wall_pairs} of them fluid-wall" if getattr(n, "wall_pairs", None) else "")
        + (f" ({n.cell_list_capacity} per cell)" if n.cell_list_capacity else "")
        for n in lists if n is not None)


def _which(nbrs) -> str:
    """Which buffers overflowed: the pair buffer, jax-md's cell list, or both."""
    lists = nbrs if isinstance(nbrs, tuple) else (nbrs,)
    lists = [n for n in lists if n is not None]
    pairs = any(pair_buffer_overflowed(n) for n in lists)
    cells = any(cell_list_overflowed(n) for n in lists)
    return " and ".join(w for w, f in (("pair buffer", pairs), ("cell list", cells)) if f)


def _pairs_found(nbrs) -> int:
    """Pairs the lists hold (not their buffer size, which has spare room)."""
    lists = nbrs if isinstance(nbrs, tuple) else (nbrs,)
    return sum(int(jnp.sum(n.idx[0] < n.reference_position.shape[0])) for n in lists
               if n is not None)


def _frame(fields, sim, state, nbrs):
    out = {k: np.asarray(v) for k, v in fields(state, nbrs, sim.params).items()}
    return {"t": float(state.t), "step": int(state.step)} | out


def _overflowed(nbrs) -> bool:
    return bool(overflow_flag(nbrs))


def _settled(sim, budget, state, nbrs) -> bool:
    """Quasi-static stop: every load at full size and kinetic / strain energy below the
    scene's ``numerics.stop_kinetic_ratio``."""
    sc = sim.scene
    ratio = sc.numerics.stop_kinetic_ratio
    if ratio is None or budget is None or float(state.t) < max(sc.load_ramp,
                                                               sc.body_force_ramp):
        return False
    b = budget(state, nbrs, sim.params)
    strain = float(b["bond_strain"] + b["contact_strain"])
    return strain > 0 and float(b["kinetic"]) < ratio * strain


class RunInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a run between two chunks; the file keeps every finished
    frame, with status "interrupted".  ``exit_code``: 128 + the signal number;
    ``between_chunks``: False for a second signal, raised wherever the run was."""

    def __init__(self, signum: int, between_chunks: bool = True):
        super().__init__(f"stopped by {signal.Signals(signum).name}")
        self.exit_code = 128 + signum
        self.between_chunks = between_chunks


class _StopRequest:
    """Set by SIGINT/SIGTERM; the run loop looks between chunks.  Raising from the handler
    itself could land inside JAX's compilation and leave it half-done (the interpreter then
    crashed at exit); a second signal does raise at once."""

    def __init__(self):
        self.signum = None

    def handler(self, signum, frame):
        if self.signum is not None:
            raise RunInterrupted(signum, between_chunks=False)
        self.signum = signum

    def check(self):
        if self.signum is not None:
            raise RunInterrupted(self.signum)


@contextlib.contextmanager
def _stop_on_signals():
    """A :class:`_StopRequest` that SIGINT and SIGTERM set (only the main thread can take
    signals; elsewhere nothing is installed)."""
    stop = _StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    old = {s: signal.signal(s, stop.handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def run(scene, out=None, progress: Optional[bool] = None, keep_frames: bool = True,
        log=print, overwrite: bool = False, max_memory: Optional[float] = None,
        resume: bool = False) -> RunResult:
    """Run ``scene`` (a :class:`Scene`, TOML path, bundled case name, or an already
    prepared :class:`Simulation`) to its end time.

    Frames go to the HDF5 file ``out`` (if given) as soon as each is computed, and are kept
    in memory when ``keep_frames``.  ``progress``: a progress bar on stderr (default: only
    where a person watches, a terminal or a notebook, not in a log file or a test).
    ``out`` is checked and held before any compute
    (``io.hdf5.claim_output``: a folder, an unwritable place or a file another run is
    writing raise :class:`OutputError`; an earlier run's file is moved aside to
    ``NAME.1.h5``, ... unless ``overwrite``).  Raises :class:`InstabilityError` (after
    writing the last good state to ``out``) when the run goes unstable.  SIGINT and SIGTERM
    end the run after the chunk in progress: the file keeps its frames with status
    "interrupted", and :class:`RunInterrupted` is raised.  A scene whose memory estimate
    (``scenes.size``) exceeds ``max_memory`` [bytes] (default 80 % of the machine's) is
    refused before anything is allocated.

    With ``resume``, ``out`` is the file of an earlier run of the same scene that stopped
    (killed, interrupted, out of time): the run continues from its last checkpoint
    (``io.checkpoint``, written every ``numerics.checkpoint_every`` frames and on a clean
    stop) to the end time, appending to that file, and ends exactly as an uninterrupted run
    would (bit for bit on the same machine and precision).  ``frames`` then holds the frames
    of this session only.
    """
    with _stop_on_signals() as stop:
        return _run(scene, out, progress, keep_frames, log, overwrite, stop, max_memory,
                    resume)


def _resumable(claim, scene):
    """The checkpoint of the run file ``claim`` holds, checked against ``scene``."""
    path = claim.path
    try:
        with h5py.File(path, "r", locking=False) as f:
            status = str(f.attrs.get("status", ""))
            stored = Scene.from_toml(f["scene"].attrs["toml"])
            ckpt = read_checkpoint(f) if "checkpoint" in f else None
    except (OSError, KeyError) as err:
        raise OutputError(f"--resume {path}: not a run file with a checkpoint ({err})") from None
    if status in ("finished", "settled"):
        raise OutputError(f"--resume {path}: that run {status}; nothing to resume")
    if ckpt is None:
        raise OutputError(f"--resume {path}: the run stopped before its first checkpoint "
                          "(numerics.checkpoint_every frames): start it again")
    if stored.to_toml() != scene.to_toml():  # as the file holds it
        a, b = stored.to_dict(), scene.to_dict()
        diff = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
        raise OutputError(f"--resume {path}: it holds a run of another scene ('{stored.name}'"
                          f", differing in {', '.join(diff)}): resume with the scene file and "
                          "options it was started with")
    return ckpt


def _run(scene, out, progress, keep_frames, log, overwrite, stop, max_memory,
         resume) -> RunResult:
    from quanta_jax.scenes.cases import resolve_scene

    t0 = time.perf_counter()
    if not isinstance(scene, Simulation):
        scene = scene if isinstance(scene, Scene) else resolve_scene(scene)
        validate(scene, max_memory)  # a bad scene fails before the output is touched
    if resume and (out is None or isinstance(scene, Simulation) or not Path(out).is_file()):
        raise OutputError(f"resume needs the run file of the stopped run and its scene; "
                          f"got out = {out}")
    claim = claim_output(out, overwrite or resume) if out is not None else None
    ckpt = None
    if resume:
        try:
            ckpt = _resumable(claim, scene)
        except BaseException:
            claim.release()
            raise
    if claim is not None and claim.moved is not None and log:
        log(f"  the earlier {out} was moved to {claim.moved} (overwrite=True replaces it)")
    if log and not isinstance(scene, Simulation):
        size = scene_size(scene)
        log(f"{scene.name}: about {size['particles'] + size['discs']:,} particles and discs, "
            f"about {size['bytes'] / 2**30:.2g} GiB of memory; setting up and compiling")
    try:
        sim = scene if isinstance(scene, Simulation) else build(scene)  # validated above
        stop.check()
    except KeyboardInterrupt as err:  # the file says so, and why it has no frames
        if claim is not None and resume:  # the stopped run's file stays as it was
            claim.release()
        elif claim is not None:
            write_unstarted(claim, getattr(scene, "scene", scene), "interrupted",
                            f"interrupted during set-up and "
                            f"compile, before the first frame ({err or 'SIGINT'})")
        raise
    except BaseException:
        if claim is not None:
            claim.release(remove_if_empty=not resume)
        raise
    scene = sim.scene
    num = scene.numerics
    limits = ", ".join(f"{k} {v:.3g} s" for k, v in sim.limits.items())
    if log:
        discs = (f" and {sim.state.discs.n} discs ({sim.substeps} solid sub-steps per step)"
                 if sim.family == "coupled" else "")
        log(f"{scene.name}: {sim.state.n} particles{discs}, dt = {sim.dt:.4g} s "
            f"(limits: {limits}), "
            f"{sim.n_steps} steps in {sim.n_chunks} chunks of "
            f"{'up to ' if sim.chunk_counts else ''}{sim.chunk_steps}, {num.precision}")
    frames = []
    state, nbrs, params = sim.state, sim.nbrs, sim.params
    chunk = make_chunk(sim)
    healthy = jax.jit(lambda s: is_healthy(sim, s))
    fields = jax.jit(sim.frame_fields)
    budget = jax.jit(sim.budget) if sim.budget is not None else None
    done = 0  # chunks finished
    if ckpt is None:
        writer = RunWriter(claim, scene, sim.params, sim.state) if claim is not None else None
        first = _frame(fields, sim, state, nbrs)
        if keep_frames:
            frames.append(first)
        if writer:
            writer.write_frame(first)
    else:
        state, nbrs = restore(state, nbrs, ckpt)
        done = ckpt["chunk"]
        writer = RunWriter.reopen(claim, state, ckpt["frames"])
        if log:
            log(f"  resumed at t = {ckpt['t']:.6g} s (step {ckpt['step']}, chunk {done} of "
                f"{sim.n_chunks}) from the checkpoint in {out}")
    every = num.checkpoint_every
    reallocations, compile_time = 0, 0.0
    bar = Progress(sim.n_steps, sim.dt, enabled=progress)
    bar.update(sum(sim.steps_in_chunk(c) for c in range(1, done + 1)), float(state.t))
    status, message = "finished", ""
    start = done + 1
    try:
        for c in range(start, sim.n_chunks + 1):
            stop.check()
            tc = time.perf_counter()
            steps = None if sim.chunk_counts is None else jnp.int32(sim.chunk_counts[c - 1])
            new_state, new_nbrs = chunk(state, nbrs, params, steps)
            redone = 0
            while _overflowed(new_nbrs):
                reallocations += 1
                redone += 1
                if reallocations > MAX_REALLOCATIONS * sim.n_chunks:
                    raise RuntimeError("neighbour buffer keeps overflowing")
                if redone in (2, MAX_REALLOCATIONS + 1):
                    # a particle with a non-finite position overflows any cell list, however
                    # big: at the second redo, and before giving up, replay the chunk step
                    # by step to name it
                    _unstable(sim, writer, out, state, nbrs, c, new_state)
                if redone > MAX_REALLOCATIONS:
                    # each redo had a buffer 25 % bigger: no flow compresses that fast
                    _stop(writer, out, state,
                          f"run stopped in chunk {c} (t = {float(state.t):.6g} s): the "
                          f"neighbour list overflowed {redone} times in this chunk although "
                          "it grew by 25 % each time, and a step-by-step replay found no "
                          "non-finite or escaped particle: particles are clumping (fluid "
                          "piling up against a body or wall without kernel support): "
                          "lower numerics.cfl or check the wall and coupling set-up.")
                if sim.reallocate is not None:
                    state, nbrs = sim.reallocate(sim, state, new_state, nbrs, new_nbrs)
                else:
                    bigger = reallocate(sim, state, new_state, new_nbrs)
                    if sim.adapt is not None:
                        state = sim.adapt(state, nbrs, bigger)
                    nbrs = bigger
                if log:
                    log(f"  neighbour buffer overflowed in chunk {c} ({_which(new_nbrs)}): "
                        f"reallocated to {_sizes(nbrs)}, chunk redone")
                if _pairs_found(nbrs) > MAX_PAIRS_PER_PARTICLE * sim.state.n:
                    _stop(writer, out, state,
                          f"run stopped in chunk {c} (t = {float(state.t):.6g} s): the "
                          f"neighbour list holds {_pairs_found(nbrs)} pairs, more than "
                          f"{MAX_PAIRS_PER_PARTICLE} per particle: particles are clumping "
                          "(typically fluid piling up against a body or wall that gives it "
                          "no kernel support, or a time step too large for the impact "
                          "speed).")
                new_state, new_nbrs = chunk(state, nbrs, params, steps)
            if c == start:
                compile_time = time.perf_counter() - tc
            if not bool(healthy(new_state)):
                _unstable(sim, writer, out, state, nbrs, c, new_state, always=True)
            state, nbrs, done = new_state, new_nbrs, c
            bar.update(sim.steps_in_chunk(c), float(state.t))
            settled = _settled(sim, budget, state, nbrs)
            if c in sim.frame_chunks or settled:
                fr = _frame(fields, sim, state, nbrs)
                if keep_frames:
                    frames.append(fr)
                if writer:
                    writer.write_frame(fr)
                    if every and (len(writer.frames) - 1) % every == 0 and not settled:
                        writer.write_checkpoint(state, nbrs, c)
            if settled:
                status = "settled"
                if log:
                    log(f"  settled at t = {float(state.t):.6g} s (kinetic / strain energy < "
                        f"{num.stop_kinetic_ratio:g})")
                break
    except InstabilityError as err:
        status, message = "unstable", str(err)
        raise
    except KeyboardInterrupt as err:
        status, message = "interrupted", f"interrupted at t = {float(state.t):.6g} s"
        if writer and every and getattr(err, "between_chunks", False):
            writer.write_checkpoint(state, nbrs, done)  # resume from here
        if isinstance(err, RunInterrupted):
            message += f" ({err})"
        raise
    finally:
        bar.close()
        wall = time.perf_counter() - t0
        run_log = {"dt": sim.dt, "steps": int(state.step), "n_particles": sim.state.n,
                   "wall_time_s": wall, "compile_time_s": compile_time,
                   "reallocations": reallocations,
                   "pair_capacity": _capacity(nbrs),
                   "limits": sim.limits, "precision": num.precision,
                   "backend": jax.default_backend()}
        if writer:
            writer.finish(status, run_log, message)
    if log:
        log(f"done: {int(state.step)} steps, wall {wall:.2f} s (first chunk incl. compile "
            f"{compile_time:.2f} s), {reallocations} neighbour reallocations"
            + (f", output {out}" if out else ""))
    return RunResult(sim, state, nbrs, frames, Path(out) if out else None, run_log)
