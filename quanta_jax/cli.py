"""Command line: ``quanta run | cases | info | plot | validate``."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

# the keys of quanta_jax.validation.VALIDATIONS (named here so that the help text does not
# import JAX; tests/test_run_io_cli.py checks that the two agree)
VALIDATION_NAMES = (
    "poiseuille", "poiseuille_quanta", "hydrostatic", "sod", "cavity", "cavity_re1",
    "cantilever", "impact", "energy", "compression", "brazilian", "biaxial",
    "biaxial_flat_joints", "lac_du_bonnet", "lac_du_bonnet_flat_joints", "loading_rate",
    "lock_exchange", "dam_break", "coupling", "gas_cylinder", "viscous_cylinder",
    "wide_cylinder", "floating", "wavemaker", "channel_flow")


def compile_cache_dir() -> Path:
    """Where ``quanta run`` keeps JAX's persistent compilation cache: $QUANTA_JAX_CACHE, or
    $XDG_CACHE_HOME/quanta_jax/jax (default ~/.cache/quanta_jax/jax)."""
    if os.environ.get("QUANTA_JAX_CACHE"):
        return Path(os.environ["QUANTA_JAX_CACHE"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "quanta_jax" / "jax"


def _use_compile_cache(args) -> None:
    """JAX's persistent compilation cache, so that a second run of a scene skips most of
    its compilation (``--no-compile-cache``: off)."""
    if args.no_compile_cache:
        return
    import jax

    jax.config.update("jax_compilation_cache_dir", str(compile_cache_dir()))
    # the step programs take ~0.5-2 s to compile; smaller ones are not worth a file
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.2)


def _run(args):
    _use_compile_cache(args)
    from quanta_jax.driver.guards import InstabilityError
    from quanta_jax.driver.run import RunInterrupted, run
    from quanta_jax.scenes.cases import resolve_scene

    scene = resolve_scene(args.scene)
    if args.precision:
        scene = scene.with_numerics(precision=args.precision)
    if args.t_end is not None:  # --t-end 0 is refused by the validator, not ignored
        scene = scene.with_numerics(t_end=args.t_end)
    if args.resume and args.out and Path(args.out) != Path(args.resume):
        print(f"error: --resume {args.resume} continues that file: drop --out {args.out}",
              file=sys.stderr)
        return 2
    out = Path(args.resume or args.out or Path("out") / f"{scene.name}.h5")
    again = " ".join(["quanta run", args.scene]
                     + ([f"--precision {args.precision}"] if args.precision else [])
                     + ([f"--t-end {args.t_end:g}"] if args.t_end is not None else [])
                     + [f"--resume {out}"])
    try:
        run(scene, out=out, progress=False if args.no_progress else None, keep_frames=False,
            overwrite=args.overwrite, resume=bool(args.resume),
            max_memory=None if args.max_memory is None else args.max_memory * 2**30)
    except InstabilityError as err:
        print(f"error: {err}", file=sys.stderr)
        return 3
    except KeyboardInterrupt as err:  # the run loop has closed the file
        where = f"{out} keeps the frames written so far" if out.exists() else "no frame written"
        print(f"interrupted ({err or 'SIGINT'}): {where}; continue it with: {again}",
              file=sys.stderr)
        return err.exit_code if isinstance(err, RunInterrupted) else 130
    print(f"wrote {out} and {out.with_suffix('.xdmf')} (open the .xdmf in ParaView)")
    return 0


def _cases(args):
    from quanta_jax.scenes.cases import case_names, load_case

    for name in case_names():
        sc = load_case(name)
        first = sc.description.strip().splitlines()[0] if sc.description else ""
        print(f"{name:24s} {first}")
    return 0


def _info(args):
    from quanta_jax.io.hdf5 import load

    d = load(args.file)
    sc = d.scene
    print(f"{d.path}: scene '{sc.name}', status {d.status}")
    if d.message:
        print(f"  message: {d.message}")
    if len(d.t):
        print(f"  particles {d.r.shape[1]}, frames {len(d.t)}, t = {d.t[0]:.4g} .. "
              f"{d.t[-1]:.4g} s")
    else:
        print("  no frames")
    print(f"  effects: {', '.join(sc.effects)}; kernel {sc.numerics.kernel}, "
          f"dx {sc.numerics.dx:g} m, {sc.numerics.precision}")
    for k, v in d.log.items():
        print(f"  {k}: {v}")
    return 0


def _plot(args):
    from quanta_jax.io.hdf5 import load
    from quanta_jax.plotting import animate, plot_frame

    d = load(args.file)
    n = len(d.t)
    if not args.animate and not -n <= args.frame < n:
        print(f"error: --frame {args.frame}: {args.file} holds {n} frames (0 .. {n - 1}, or "
              f"-1 .. -{n} from the end)", file=sys.stderr)
        return 2
    ext = "gif" if args.animate else "png"
    out = Path(args.out) if args.out else Path(args.file).with_suffix(f".{args.field}.{ext}")
    if args.animate:
        animate(d, args.field, out)
    else:
        plot_frame(d, args.frame if args.frame >= 0 else len(d.t) + args.frame, args.field,
                   out)
    print(f"wrote {out}")
    return 0


def _validate(args):
    from quanta_jax.validation import VALIDATIONS
    from quanta_jax.validation.summary import run_validations, summary_table

    names = list(VALIDATIONS) if args.all else args.names
    unknown = [n for n in names if n not in VALIDATIONS]
    if not names or unknown:
        what = f"no validation {unknown[0]!r}" if unknown else "name a validation or --all"
        print(f"error: {what}; known: {', '.join(VALIDATIONS)}", file=sys.stderr)
        return 2
    if len(names) == 1 and not args.summary:
        kw = {"precision": args.precision} if args.precision else {}
        return 0 if VALIDATIONS[names[0]](tier=args.tier, **kw) else 1
    records = run_validations(VALIDATIONS, names, args.tier, args.precision, args.summary)
    print(summary_table(records))
    if args.summary:
        print(f"wrote {args.summary}")
    return 0 if all(r.result == "met" for r in records) else 1


def _calibrate(args):
    from quanta_jax.lab.calibration import run_study

    out = Path(args.out) if args.out else Path("out") / Path(args.targets).stem
    report = run_study(args.targets, out, method=args.optimizer)
    final = report["final_test"]
    test = ("final uniaxial tests (means)" if isinstance(report["discs"], list)
            else "final uniaxial test")
    print(f"{report['name']}: {report['discs']} discs; {test}: E = "
          f"{final['youngs_modulus'] / 1e9:.3f} GPa, nu = {final['poisson_ratio']:.3f}, UCS = "
          f"{final['ucs'] / 1e6:.1f} MPa; {report['wall_time_s']:.0f} s")
    print(f"wrote {out}/calibrated.toml, {out}/history.json, {out}/report.png")
    ok = (report.get("elastic_converged", True) and report.get("ucs_converged", True)
          and report.get("test_within_tolerance", True))
    return 0 if ok else 1


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="quanta", description="quanta_jax: BPM-SPH simulator")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scene (TOML path or bundled case name)")
    r.add_argument("scene", help="path to a scene .toml, or a bundled case (see 'quanta cases')")
    r.add_argument("--out", help="output HDF5 file (default out/<scene>.h5); an earlier "
                   "run's file there is moved to NAME.1.h5, ...")
    r.add_argument("--overwrite", action="store_true",
                   help="replace an earlier run's --out file instead of moving it aside")
    r.add_argument("--precision", choices=["float32", "float64"], help="override precision")
    r.add_argument("--t-end", type=float, help="override the end time [s]")
    r.add_argument("--no-compile-cache", action="store_true",
                   help="do not keep compiled programs between runs (default: kept in "
                   "$QUANTA_JAX_CACHE or ~/.cache/quanta_jax/jax)")
    r.add_argument("--no-progress", action="store_true",
                   help="no progress bar (none is drawn anyway when stderr is not a terminal)")
    r.add_argument("--resume", metavar="RUN.h5",
                   help="continue the stopped run in this file from its last checkpoint "
                   "(give the scene and options it was started with)")
    r.add_argument("--max-memory", type=float, metavar="GIB",
                   help="refuse a scene whose memory estimate exceeds this many GiB "
                   "(default 80 %% of this machine's memory)")
    r.set_defaults(fn=_run)

    c = sub.add_parser("cases", help="list bundled cases")
    c.set_defaults(fn=_cases)

    i = sub.add_parser("info", help="summarise a run file")
    i.add_argument("file")
    i.set_defaults(fn=_info)

    pl = sub.add_parser("plot", help="PNG (or animated GIF) of particles coloured by a field")
    pl.add_argument("file")
    from quanta_jax.plotting import FIELD_NAMES

    pl.add_argument("--field", default="speed", choices=FIELD_NAMES)
    pl.add_argument("--frame", type=int, default=-1, help="frame index (negative from the end)")
    pl.add_argument("--out", help="PNG/GIF path (default next to the run file)")
    pl.add_argument("--animate", action="store_true", help="every frame as an animated GIF")
    pl.set_defaults(fn=_plot)

    v = sub.add_parser("validate", help="run validations against analytical/published values")
    v.add_argument("names", nargs="*", metavar="NAME",
                   help="one or more of: " + ", ".join(VALIDATION_NAMES))
    v.add_argument("--all", action="store_true", help="run every validation")
    v.add_argument("--summary", metavar="PATH",
                   help="write one Markdown table of the runs (goal lines, result, wall "
                   "time, figures) to PATH, updated after each")
    v.add_argument("--tier", choices=["coarse", "full", "study"], default="full",
                   help="coarse: fast check; full: the stated resolution; study: cost table")
    v.add_argument("--precision", choices=["float32", "float64"],
                   help="override the validation's own precision (each states its default)")
    v.set_defaults(fn=_validate)

    cal = sub.add_parser("calibrate", help="calibrate BPM micro-parameters to lab targets")
    cal.add_argument("targets", help="calibration TOML (see calibration/*.toml)")
    cal.add_argument("--out", help="report folder (default out/<targets name>)")
    cal.add_argument("--optimizer", help="override the study's optimizer.method "
                     "(levenberg_marquardt, gauss_newton, dogleg, adam)")
    cal.set_defaults(fn=_calibrate)

    args = p.parse_args(argv)
    try:
        return args.fn(args)
    except (ValueError, KeyError, FileNotFoundError) as err:
        msg = err.args[0] if isinstance(err, KeyError) and err.args else err
        print(f"error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
