"""Calibration of BPM micro-parameters to laboratory targets.

Elastic targets (Young's modulus, Poisson's ratio) through the differentiable equilibrium
test (``lab.elastic``), by nonlinear least squares: minimise sum_k r_k(theta)^2 with

    r_k = log(m_k / t_k) / tol_k  (moduli, strengths),   r_k = (m_k - t_k) / tol_k  (nu),

m_k the measured property at the micro-parameters p(theta), t_k its target, tol_k its
tolerance (:func:`residuals`), and p(theta) a transform that keeps each free variable
positive (``log``: p = exp theta) or within its bounds (``logit``: p = lo + (hi - lo)
sigmoid theta).  The default solver is Levenberg-Marquardt (optimistix), with dogleg and
Gauss-Newton as alternatives; the Jacobian is exact (forward mode through the implicit
linear solve).  optax Adam on log(p), clipped to the bounds, on the misfit
sum_k ((m_k - t_k) / s_k)^2 (s_k = t_k, 0.05 for nu) stays available.  ``measure`` is any
jax-traceable function of the parameters returning a dict of properties, so further
residuals (strengths from a differentiable breakage) join by merging dicts.  Strength
targets (UCS) are fitted by the scaling argument, since hard breakage gives a zero
gradient: at fixed ratios UCS is proportional to the bond strengths, so
s <- s * UCS_target / UCS(s) converges in a few full compression tests
(bpm-reference-data sec. 5).  A free variable may drive several tied leaves (E_c = E_bar,
k_n/k_s = k_bar_n/k_bar_s as P&C keep them).

Levenberg-Marquardt: More (1978), "The Levenberg-Marquardt algorithm: implementation and
theory", Lecture Notes in Mathematics 630; optimistix: Rader, Lyons & Kidger (2024),
arXiv:2402.09983.
"""
from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import matplotlib
import numpy as np
import optax
import optimistix as optx
import tomli_w
import tomllib

from quanta_jax.lab.elastic import elastic_test, ensemble_elastic_test
from quanta_jax.lab.ensemble import ensemble_statistics
from quanta_jax.lab.genesis import GenesisSpec, cached_genesis
from quanta_jax.lab.sweep import set_leaf
from quanta_jax.lab.virtual_tests import Loading, brazilian, uniaxial_compression
from quanta_jax.scenes.model import Solid

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ABSOLUTE_SCALES = {"poisson_ratio": 0.05}


TRANSFORMS = ("log", "logit")
LEAST_SQUARES = {"levenberg_marquardt": optx.LevenbergMarquardt, "gauss_newton":
                 optx.GaussNewton, "dogleg": optx.Dogleg}
METHODS = (*LEAST_SQUARES, "adam")


@dataclasses.dataclass(frozen=True)
class FreeVariable:
    """One optimised number setting every leaf in ``leaves``.  The least-squares solvers
    work on theta with value = ``physical(theta)``: ``transform = "log"`` (moduli,
    strengths: positive and scale-free; ``bounds`` are checked on the result) or ``"logit"``
    (ratios with limits: value within ``bounds`` always).  Adam works on log(value) clipped
    to ``bounds``.  ``ratios`` (one per leaf, default 1): leaf = ratio * value, e.g. a
    strength and its standard deviation moved together at a fixed coefficient of
    variation."""

    leaves: tuple
    bounds: tuple
    transform: str = "log"
    ratios: tuple | None = None

    def leaf_ratios(self) -> tuple:
        return self.ratios if self.ratios is not None else (1.0,) * len(self.leaves)

    def physical(self, theta):
        if self.transform == "log":
            return jnp.exp(theta)
        lo, hi = self.bounds
        return lo + (hi - lo) * jax.nn.sigmoid(theta)

    def unconstrained(self, value: float) -> float:
        if self.transform == "log":
            return math.log(value)
        lo, hi = self.bounds
        if not lo < value < hi:
            raise ValueError(f"the logit variable of {list(self.leaves)} must start strictly "
                             f"within its bounds {list(self.bounds)}; it starts at {value:g}")
        s = (value - lo) / (hi - lo)
        return math.log(s / (1.0 - s))


@dataclasses.dataclass
class CalibrationResult:
    params: object
    values: dict  # free variable -> calibrated value
    measured: dict  # target name -> final measured value
    history: list  # per iteration: {"loss", values..., measured...}
    converged: bool
    wall_time_s: float
    evaluations: int  # model evaluations (each one measure with its gradient or Jacobian)


def apply(params, free: dict, values: dict):
    """``params`` with every free variable's leaves set to its value."""
    for name, var in free.items():
        for leaf, ratio in zip(var.leaves, var.leaf_ratios()):
            params = set_leaf(params, leaf, ratio * values[name])
    return params


def variable_value(params, var: FreeVariable):
    """The value of ``var`` in ``params`` (its first leaf over that leaf's ratio; traceable)."""
    field, _, index = var.leaves[0].partition("[")
    leaf = jnp.ravel(getattr(params, field))[int(index.rstrip("]")) if index else 0]
    return leaf / var.leaf_ratios()[0]


def current_values(params, free: dict) -> dict:
    return {k: float(variable_value(params, v)) for k, v in free.items()}


def residuals(measured: dict, targets: dict, tolerances: dict):
    """The least-squares residuals in units of each target's tolerance (default 0.01), in
    the order of ``targets``: r_k = log(m_k / t_k) / tol_k for moduli and strengths
    (relative: = (m_k / t_k - 1) / tol_k to first order; E is proportional to E_c = E_bar,
    so log E is linear in log E_c and a Gauss-Newton step sets E exactly however far the
    start), r_k = (m_k - t_k) / tol_k for the ``ABSOLUTE_SCALES`` (Poisson's ratio).  So
    |r_k| <= 1 is (to first order) within tolerance, and the damping the solver starts with
    (lambda = 1 against J^T J ~ 1 / tol^2) hardly shortens the first Gauss-Newton steps.
    An ensemble's properties are (K,) arrays (one per specimen): the residuals are those of
    their means (a loss averaged over the members' own residuals also weighs their spread,
    which the parameters move too, and settles off the targets: measured, 3 specimens of
    74 discs, mean nu 0.247 against 0.26 at the optimum of that loss)."""
    def scaled(k, t):
        m = jnp.mean(measured[k])
        error = m - t if k in ABSOLUTE_SCALES else jnp.log(m / t)
        return error / tolerances.get(k, 0.01)

    return jnp.stack([scaled(k, t) for k, t in targets.items()])


def misfit(measured: dict, targets: dict):
    """sum_k ((m_k - t_k) / s_k)^2: Adam's loss, and the loss both report (an ensemble's
    m_k: the mean over its members)."""
    return sum(((jnp.mean(measured[k]) - t) / ABSOLUTE_SCALES.get(k, t)) ** 2
               for k, t in targets.items())


def summary(measured: dict) -> dict:
    """Floats of a measurement: an ensemble's mean per property, and its standard
    deviation (ddof 1) as ``NAME_std``."""
    out = {}
    for k, v in measured.items():
        v = np.asarray(v, float)
        out[k] = float(v.mean())
        if v.size > 1:
            out[f"{k}_std"] = float(v.std(ddof=1))
    return out


def within(measured: dict, targets: dict, tolerances: dict) -> bool:
    ok = True
    for k, t in targets.items():
        tol = tolerances.get(k, 0.01)
        err = abs(measured[k] - t) if k in ABSOLUTE_SCALES else abs(measured[k] / t - 1)
        ok &= err <= tol
    return bool(ok)


def _record(history: list, row: dict, measured: dict, targets: dict, tolerances: dict,
            log) -> bool:
    """Append an iterate's ``row`` to ``history``, log it; whether it meets every target."""
    history.append(row)
    if log:
        log("  " + ", ".join(f"{k} {v:.5g}" for k, v in row.items()))
    return within(measured, targets, tolerances)


def calibrate_gradient(measure, params, targets: dict, free: dict, tolerances: dict,
                       steps: int = 50, learning_rate: float = 0.1, rescale=None, log=print):
    """Adam on log(free variables) against ``targets`` (names of ``measure``'s outputs).
    Stops once every target is within its tolerance (relative, absolute for nu).

    ``rescale = (variable, target name)``: that variable scales its target exactly (E is
    linear in the stiffnesses at fixed ratios), so instead of a gradient step it is set
    each iteration by the one-step rule value * target / measured, and Adam moves only the
    others (for E and nu: the stiffness ratio is then a one-dimensional search for nu)."""
    t0 = time.perf_counter()
    lo = {k: math.log(v.bounds[0]) for k, v in free.items()}
    hi = {k: math.log(v.bounds[1]) for k, v in free.items()}
    z = {k: jnp.asarray(math.log(v)) for k, v in current_values(params, free).items()}

    def loss(z):
        p = apply(params, free, {k: jnp.exp(v) for k, v in z.items()})
        m = measure(p)
        return misfit(m, targets), m

    grad = jax.jit(jax.value_and_grad(loss, has_aux=True))
    opt = optax.adam(learning_rate)
    state = opt.init(z)
    history, converged = [], False
    for it in range(steps + 1):
        (value, m), g = grad(z)
        m = summary(m)
        row = {"iteration": it, "evaluations": it + 1, "loss": float(value)} | {
            k: float(np.exp(v)) for k, v in z.items()} | m
        if _record(history, row, m, targets, tolerances, log):
            converged = True
            break
        if it == steps:
            break
        if rescale is not None:
            g = g | {rescale[0]: jnp.zeros_like(g[rescale[0]])}
        updates, state = opt.update(g, state)
        z = {k: jnp.clip(z[k] + updates[k], lo[k], hi[k]) for k in z}
        if rescale is not None:
            var, key = rescale
            z[var] = jnp.clip(z[var] + math.log(targets[key] / m[key]), lo[var], hi[var])
    values = {k: float(np.exp(v)) for k, v in z.items()}
    return CalibrationResult(apply(params, free, values), values, m, history, converged,
                             time.perf_counter() - t0, len(history))


def calibrate_least_squares(measure, params, targets: dict, free: dict, tolerances: dict,
                            method: str = "levenberg_marquardt", steps: int = 20,
                            rtol: float = 1e-8, atol: float = 1e-8, log=print):
    """Minimise sum_k r_k^2 (:func:`residuals` of ``measure``'s outputs against ``targets``)
    over theta, the free variables through their transforms, by the optimistix solver
    ``method`` (a key of ``LEAST_SQUARES``), at most ``steps`` solver steps.  Stepped one
    solver step at a time from Python, so every accepted iterate enters the history and the
    solve stops as soon as every target is within its tolerance (as
    :func:`calibrate_gradient` does); it also stops on optimistix's own test (successive
    iterates and residuals within ``rtol``, ``atol``) without that.  Each solver step is one
    model evaluation, residuals and Jacobian (forward mode, one tangent per free variable),
    at the trial point, accepted or not: ``evaluations`` counts them; iterations are the
    accepted steps."""
    t0 = time.perf_counter()
    solver = LEAST_SQUARES[method](rtol=rtol, atol=atol)

    def residual_fn(theta, _):
        m = measure(apply(params, free, {k: free[k].physical(v) for k, v in theta.items()}))
        return residuals(m, targets, tolerances), m

    theta = {k: jnp.asarray(free[k].unconstrained(v), float)  # strong type: as steps return
             for k, v in current_values(params, free).items()}
    # closed-over arrays (the seated specimen) become inputs, not constants of the
    # Jacobian's jaxpr, so every step reuses one compiled step (as optx.least_squares does)
    fn = eqx.filter_closure_convert(residual_fn, theta, None)
    f_struct, aux_struct = fn.out_struct
    state = solver.init(fn, theta, None, {}, f_struct, aux_struct, frozenset())
    # one compiled step: the state's static part (the Jacobian's jaxpr) is held fixed and
    # only its arrays pass in and out, as optimistix's own loop does
    dynamic, static = eqx.partition(state, eqx.is_array)

    @jax.jit
    def step(theta, dynamic):
        theta, new, _ = solver.step(fn, theta, None, {}, eqx.combine(dynamic, static),
                                    frozenset())
        return theta, eqx.partition(new, eqx.is_array)[0]

    history, converged, accepted = [], False, 0
    while int(state.num_steps) < steps:
        theta, dynamic = step(theta, dynamic)
        state = eqx.combine(dynamic, static)
        if int(state.num_accepted_steps) == accepted:
            if log:  # a rejected trial: the damping grows, theta stays
                log(f"  rejected trial step {int(state.num_steps)}")
            continue
        accepted = int(state.num_accepted_steps)
        m = summary(state.aux)
        values = {k: float(free[k].physical(v)) for k, v in theta.items()}
        row = {"iteration": accepted - 1, "evaluations": int(state.num_steps),
               "loss": float(misfit(state.aux, targets))} | values | m
        if _record(history, row, m, targets, tolerances, log):
            converged = True
            break
        if bool(state.terminate):
            break
    outside = [k for k, v in values.items() if not free[k].bounds[0] <= v <= free[k].bounds[1]]
    if outside and log:
        log(f"  {outside} left their bounds: not converged")
    return CalibrationResult(apply(params, free, values), values, m, history,
                             converged and not outside, time.perf_counter() - t0,
                             int(state.num_steps))


def rescale_modulus(measure, params, target: float, free_modulus: FreeVariable,
                    key: str = "youngs_modulus"):
    """The one-step calibration linearity allows: every stiffness in ``free_modulus`` times
    target / measured.  Returns ``(params, measured before, measured after)``."""
    before = float(np.mean(measure(params)[key]))
    value = current_values(params, {"m": free_modulus})["m"] * target / before
    new = apply(params, {"m": free_modulus}, {"m": value})
    return new, before, float(np.mean(measure(new)[key]))


def calibrate_strength(run_test, params, target: float, strengths: tuple, key: str = "ucs",
                       tolerance: float = 0.05, max_tests: int = 5, log=print):
    """Scale the strength leaves together until ``run_test(params)[key]`` is within
    ``tolerance`` of ``target`` (the scaling argument; each step one full test)."""
    history = []
    for it in range(max_tests):
        value = float(run_test(params)[key])
        history.append({"iteration": it, key: value} | {
            s: float(np.asarray(getattr(params, s)).ravel()[0]) for s in strengths})
        if log:
            log("  " + ", ".join(f"{k} {v:.5g}" for k, v in history[-1].items()))
        if abs(value / target - 1) <= tolerance:
            return params, history, True
        factor = target / value
        for s in strengths:
            params = params.replace(**{s: getattr(params, s) * factor})
    return params, history, False


# -- a calibration study from a TOML file (``quanta calibrate``) ------------------------------

ELASTIC = ("youngs_modulus", "poisson_ratio")
STRENGTH_LEAVES = ("tensile_strength", "tensile_strength_std", "shear_strength",
                   "shear_strength_std")
# [strength_test]: lab.strength.strength_test's loading (n_steps, strain_per_step,
# viscous_damping, breakage_steps, contact_damping) and the softmax peak's temperature [Pa]
STRENGTH_TEST_KEYS = ("n_steps", "strain_per_step", "viscous_damping", "breakage_steps",
                      "contact_damping", "temperature")


def load_study(path) -> dict:
    """Read a calibration TOML: [specimen] (GenesisSpec fields), [solid] (starting
    micro-parameters, Solid fields), [targets], [tolerances], [free.NAME] (leaves, bounds,
    optional transform = "log" | "logit", default "log"), [optimizer] (method, one of
    ``METHODS``, default "levenberg_marquardt"; steps: solver steps or Adam iterations;
    least squares: optional rtol, atol; Adam: learning_rate, optional rescale =
    [variable, target]; each method ignores the other's keys, so one study runs with either;
    optional one_step = variable: also report the one-step rescale of that modulus variable,
    match_secant = variable: after the gradient calibration, rescale that modulus variable
    once so the uniaxial test's secant E meets the target),
    optional [loading] (Loading fields), optional [brazilian] (GenesisSpec fields of the
    Brazilian disc that follows a UCS calibration, e.g. a finer r_min, r_max; default: the
    specimen's)."""
    data = tomllib.loads(Path(path).read_text())
    unknown = set(data) - {"name", "specimen", "solid", "targets", "tolerances", "free",
                           "optimizer", "loading", "precision", "brazilian", "strength_test",
                           "ensemble"}
    if unknown:
        raise ValueError(f"{path}: unknown sections {sorted(unknown)}")
    for key in ("specimen", "solid", "targets"):
        if key not in data:
            raise ValueError(f"{path}: [{key}] is missing")
    bad = set(data["targets"]) - set(ELASTIC) - {"ucs"}
    if bad:
        raise ValueError(f"{path}: targets {sorted(bad)} are not supported; use "
                         f"{list(ELASTIC) + ['ucs']}")
    if set(data["targets"]) & set(ELASTIC) and not data.get("free"):
        raise ValueError(f"{path}: elastic targets need at least one [free.NAME] table")
    if "strength_test" in data:
        unknown = set(data["strength_test"]) - set(STRENGTH_TEST_KEYS)
        if unknown:
            raise ValueError(f"{path}: unknown [strength_test] keys {sorted(unknown)}; use "
                             f"{list(STRENGTH_TEST_KEYS)}")
        if "ucs" not in data["targets"] or not data.get("free"):
            raise ValueError(f"{path}: [strength_test] calibrates the UCS by gradient: it "
                             "needs targets.ucs and [free.NAME] tables (the strengths among "
                             "them)")
    if "ensemble" in data:
        ens = data["ensemble"]
        if set(ens) != {"seeds"}:
            raise ValueError(f"{path}: [ensemble] takes one key, seeds = [genesis seeds], got "
                             f"{sorted(ens)}")
        seeds = ens["seeds"]
        if (not isinstance(seeds, list) or len(seeds) < 2 or len(set(seeds)) != len(seeds)
                or not all(isinstance(x, int) for x in seeds)):
            raise ValueError(f"{path}: ensemble.seeds must list two or more different integer "
                             f"genesis seeds, got {seeds!r}")
        if "seed" in data["specimen"]:
            raise ValueError(f"{path}: with [ensemble] the specimens' seeds are "
                             "ensemble.seeds: remove specimen.seed")
    spec_fields = {f.name for f in dataclasses.fields(GenesisSpec)}
    for section in ("specimen", "brazilian"):
        unknown = set(data.get(section, {})) - spec_fields
        if unknown:
            raise ValueError(f"{path}: unknown [{section}] keys {sorted(unknown)}; use "
                             f"GenesisSpec fields {sorted(spec_fields)}")
    for name, var in data.get("free", {}).items():
        unknown = set(var) - {"leaves", "bounds", "transform", "ratios"}
        if unknown:
            raise ValueError(f"{path}: unknown [free.{name}] keys {sorted(unknown)}; use "
                             "leaves, bounds, transform, ratios")
        if "ratios" in var and (len(var["ratios"]) != len(var["leaves"])
                                or min(var["ratios"]) <= 0):
            raise ValueError(f"{path}: free.{name}.ratios needs one positive number per leaf "
                             f"({len(var['leaves'])} leaves), got {var['ratios']}")
        if var.get("transform", "log") not in TRANSFORMS:
            raise ValueError(f"{path}: free.{name}.transform = {var['transform']!r}; use one "
                             f"of {list(TRANSFORMS)}")
    opt = data.get("optimizer", {})
    unknown = set(opt) - {"method", "steps", "learning_rate", "rescale", "rtol", "atol",
                          "one_step", "match_secant", "match_test", "match_rounds"}
    if unknown:
        raise ValueError(f"{path}: unknown [optimizer] keys {sorted(unknown)}; use method, "
                         "steps, learning_rate, rescale, rtol, atol, one_step, match_secant, "
                         "match_test, match_rounds")
    bad = set(opt.get("match_test", ())) - ({"poisson_ratio", "ucs"} & set(data["targets"]))
    if bad or ("match_test" in opt and "match_secant" not in opt):
        raise ValueError(f"{path}: optimizer.match_test = {opt['match_test']} corrects "
                         "targets.poisson_ratio / targets.ucs by the uniaxial test that "
                         "optimizer.match_secant runs: name only those targets, with "
                         "match_secant set")
    check_method(opt, path)
    for key, var in (("rescale", (opt.get("rescale") or [None])[0]),
                     ("one_step", opt.get("one_step")),
                     ("match_secant", opt.get("match_secant"))):
        if key in opt and var not in data.get("free", {}):
            raise ValueError(f"{path}: optimizer.{key} names {var!r}, which is not a "
                             f"[free.NAME] table; free: {sorted(data.get('free', {}))}")
    for key in ("one_step", "match_secant"):
        if key in opt and "youngs_modulus" not in data["targets"]:
            raise ValueError(f"{path}: optimizer.{key} rescales to the Young's modulus: add "
                             "targets.youngs_modulus")
    return data


def check_method(opt: dict, where) -> str:
    """``opt``'s optimizer.method (default Levenberg-Marquardt), refused unless known."""
    method = opt.get("method", METHODS[0])
    if method not in METHODS:
        raise ValueError(f"{where}: optimizer.method = {method!r} is not known; use one of "
                         f"{list(METHODS)}")
    return method


def free_variables(data: dict) -> dict:
    """The study's [free.NAME] tables as :class:`FreeVariable`."""
    return {k: FreeVariable(tuple(v["leaves"]), tuple(v["bounds"]), v.get("transform", "log"),
                            tuple(v["ratios"]) if "ratios" in v else None)
            for k, v in data["free"].items()}


def calibrate(measure, params, targets: dict, free: dict, tolerances: dict, opt: dict,
              log=print) -> CalibrationResult:
    """The optimiser the study's [optimizer] table ``opt`` names (see :func:`load_study`)."""
    method = check_method(opt, "calibrate")
    if method == "adam":
        rescale = tuple(opt["rescale"]) if "rescale" in opt else None
        return calibrate_gradient(measure, params, targets, free, tolerances,
                                  steps=opt.get("steps", 50),
                                  learning_rate=opt.get("learning_rate", 0.1),
                                  rescale=rescale, log=log)
    return calibrate_least_squares(measure, params, targets, free, tolerances, method,
                                   steps=opt.get("steps", 20), rtol=opt.get("rtol", 1e-8),
                                   atol=opt.get("atol", 1e-8), log=log)


def joint_measure(test, specimens, solid, free: dict, config: dict):
    """``measure(params) -> {youngs_modulus, poisson_ratio, ucs}``: E and nu of the elastic
    ``test`` (implicit gradients) and the UCS of ``lab.strength``'s differentiable uniaxial
    test on the same specimens, smooth breakage, ``config`` its loading and the softmax
    peak's ``temperature`` [Pa]; the free variables carry over from ``params`` to the
    strength test's own parameters (damping there differs), and its derivative is forward
    mode (``strength.forward_jacobian_peak``).  ``specimens``: one specimen (``test`` an
    ``ElasticTest``: scalars) or a list (``test`` an ``EnsembleElasticTest`` of them: (K,)
    arrays, one vmapped program)."""
    from quanta_jax.lab import strength

    config = dict(config)
    temperature = config.pop("temperature", 0.0)
    if isinstance(specimens, (list, tuple)):
        st = strength.ensemble_strength_test(specimens, solid, "uniaxial", **config)
        peak = strength.ensemble_peak_stress(st, temperature=temperature)
        start = st.ensemble.params
    else:
        st = strength.strength_test(specimens.positions, specimens.radii, solid, "uniaxial",
                                    **config)
        peak = strength.differentiable_peak_stress(st, temperature=temperature)
        start = st.sim.params
    names = list(free)
    ucs = strength.forward_jacobian_peak(
        lambda v: peak(apply(start, free, dict(zip(names, v)))))

    def measure(params):
        values = jnp.stack([variable_value(params, free[k]) for k in names])
        return test.measure(params) | {"ucs": ucs(values)}

    return measure


def sensitivity(measure, params, free: dict) -> dict:
    """The Jacobian of the (ensemble-mean) properties in the free variables at ``params``:
    {property: {variable: d log(m) / d log(p)}} (d nu / d log(p) for Poisson's ratio), by
    forward mode."""
    names = list(free)
    log_p = jnp.log(jnp.stack([variable_value(params, free[k]) for k in names]))

    def properties(z):
        m = measure(apply(params, free, {k: jnp.exp(z[i]) for i, k in enumerate(names)}))
        return {k: jnp.mean(v) if k in ABSOLUTE_SCALES else jnp.log(jnp.mean(v))
                for k, v in m.items()}

    jac = jax.jit(jax.jacfwd(properties))(log_p)
    return {k: dict(zip(names, map(float, v))) for k, v in jac.items()}


def study_specimens(data: dict, log=print, shape: dict | None = None) -> list:
    """The study's genesis specimens: one, or one per ensemble seed (``shape``: GenesisSpec
    fields replacing the specimen's, e.g. the Brazilian disc)."""
    spec = dataclasses.replace(GenesisSpec(**data["specimen"]), **(shape or {}))
    seeds = data.get("ensemble", {}).get("seeds", [spec.seed])
    return [cached_genesis(dataclasses.replace(spec, seed=k), log) for k in seeds]


def run_study(path, out_dir, method: str | None = None, log=print) -> dict:
    """Run the calibration described by ``path`` (``method`` overrides optimizer.method);
    write the report into ``out_dir``: ``report.png`` (loss and properties per iteration,
    final stress-strain curves), ``calibrated.toml`` (the solid with the calibrated
    micro-parameters), ``history.json``.  With [ensemble] every measurement runs on all
    the seeds' specimens at once (``lab.ensemble``), the loss is the ensemble mean, and
    the report gives each property's mean and standard deviation over the specimens and
    the properties' sensitivity to the free variables at the optimum."""
    data = load_study(path)
    if method is not None:
        data["optimizer"] = data.get("optimizer", {}) | {"method": method}
        check_method(data["optimizer"], f"{path} (--optimizer)")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with jax.enable_x64(True):
        specimens = study_specimens(data, log)
        if "ucs" in data["targets"]:  # the Brazilian discs now: a genesis that fails
            # should stop the study before the calibration, not after it
            discs = study_specimens(data, log, {"shape": "disc", "height": 0.0}
                                    | data.get("brazilian", {}))
        ensemble = "ensemble" in data
        solid = Solid(**data["solid"])
        targets, tol = data["targets"], data.get("tolerances", {})
        opt = data.get("optimizer", {})
        loading = Loading(**data.get("loading", {}))
        report = {"name": data.get("name", Path(path).stem),
                  "discs": [sp.n for sp in specimens] if ensemble else specimens[0].n,
                  "targets": targets}
        joint = "strength_test" in data
        gradient_targets = {k: v for k, v in targets.items() if k in ELASTIC or joint}
        if ensemble:
            t1 = time.perf_counter()
            test = ensemble_elastic_test(specimens, solid)
            params = test.ensemble.params
            report["seeds"] = data["ensemble"]["seeds"]
            report["seating_wall_time_s"] = time.perf_counter() - t1
        else:
            test = elastic_test(specimens[0].positions, specimens[0].radii, solid)
            params = test.sim.params
        measure = test.measure
        history = []
        if gradient_targets:
            free = free_variables(data)
            if joint:
                measure = joint_measure(test, specimens if ensemble else specimens[0], solid,
                                        free, data["strength_test"])
            if "one_step" in opt:  # what the linear rule alone gives, for comparison
                t1 = time.perf_counter()
                _, before, after = rescale_modulus(test.measure, params,
                                                   gradient_targets["youngs_modulus"],
                                                   free[opt["one_step"]])
                report["one_step"] = {"before": before, "after": after,
                                      "wall_time_s": time.perf_counter() - t1}
                log(f"  one-step rescale of {opt['one_step']}: E {before / 1e9:.4g} -> "
                    f"{after / 1e9:.6g} GPa")
            shifted, evaluations, wall = dict(gradient_targets), 0, 0.0
            for round_ in range(opt.get("match_rounds", 1) if "match_test" in opt else 1):
                res = calibrate(measure, params, shifted, free, tol, opt, log)
                params, evaluations = res.params, evaluations + res.evaluations
                wall += res.wall_time_s
                offset = history[-1]["iteration"] + 1 if history else 0
                history += [h | {"iteration": h["iteration"] + offset, "round": round_}
                            for h in res.history]
                if "match_secant" in opt:
                    params, test_values, factor = _match_secant(
                        specimens, solid, params, free, opt["match_secant"], targets,
                        loading, report, log)
                    # the equilibrium E scales with the rescaled modulus: move its target
                    # with it, or the next round's fit undoes the rescale
                    shifted["youngs_modulus"] *= factor
                if "match_test" not in opt:
                    break
                # the uniaxial test's nu (secant, at 50 % of the peak) and UCS differ from
                # the equilibrium nu and the differentiable test's UCS: shift the gradient
                # targets by the measured gap and calibrate again (defect correction)
                matched = {k: targets[k] for k in opt["match_test"]}
                log(f"  round {round_}: uniaxial test " + ", ".join(
                    f"{k} {test_values[k]:.5g}" for k in matched))
                report["test_within_tolerance"] = within(test_values, matched, tol)
                if report["test_within_tolerance"]:
                    break
                for k in matched:
                    shifted[k] = (shifted[k] + targets[k] - test_values[k]
                                  if k in ABSOLUTE_SCALES
                                  else shifted[k] * targets[k] / test_values[k])
            report |= {"method": check_method(opt, path),
                       "elastic_converged": res.converged, "iterations": len(history) - 1,
                       "evaluations": evaluations, "elastic_wall_time_s": wall,
                       "elastic": res.measured, "values": res.values,
                       "gradient_targets": shifted}
            if ensemble:
                t1 = time.perf_counter()
                report["sensitivity"] = sensitivity(measure, params, free)
                report["sensitivity_wall_time_s"] = time.perf_counter() - t1
                for k, row in report["sensitivity"].items():
                    how = "d" if k in ABSOLUTE_SCALES else "d log"
                    log(f"  sensitivity {how} {k} / d log: " + ", ".join(
                        f"{v} {x:+.3f}" for v, x in row.items()))
        calibrated = _solid_from_params(solid, params)
        if "ucs" in targets and joint:
            report["ucs_converged"] = res.converged
        elif "ucs" in targets:
            def run_ucs(p):
                return {"ucs": np.mean([uniaxial_compression(
                    sp.positions, sp.radii, _solid_from_params(solid, p), loading).ucs
                    for sp in specimens])}

            params, s_hist, ok = calibrate_strength(run_ucs, params, targets["ucs"],
                                                    STRENGTH_LEAVES,
                                                    tolerance=tol.get("ucs", 0.05), log=log)
            report |= {"ucs_converged": ok, "ucs_history": s_hist}
            calibrated = _solid_from_params(solid, params)
        finals = [uniaxial_compression(sp.positions, sp.radii, calibrated, loading)
                  for sp in specimens]
        members = {"youngs_modulus": [f.youngs_modulus for f in finals],
                   "poisson_ratio": [f.poisson_ratio for f in finals],
                   "ucs": [f.ucs for f in finals]}
        if "ucs" in targets:
            # the tensile strength that comes with it (Brazilian discs of the same width)
            members["brazilian"] = [brazilian(d.positions, d.radii, calibrated,
                                              dataclasses.replace(loading, post_peak=0.5)
                                              ).tensile_strength for d in discs]
            report |= {"brazilian": float(np.mean(members["brazilian"])),
                       "brazilian_discs": [d.n for d in discs] if ensemble else discs[0].n}
        report["final_test"] = {k: float(np.mean(v)) for k, v in members.items()
                                if k != "brazilian"}
        if ensemble:
            report["members"] = members
            report["statistics"] = {k: ensemble_statistics(v) for k, v in members.items()}
        report["wall_time_s"] = time.perf_counter() - t0
        if "brazilian" in report:
            report["brazilian_over_ucs"] = report["brazilian"] / report["final_test"]["ucs"]
            log(f"  Brazilian strength {report['brazilian'] / 1e6:.2f} MPa "
                f"({report['brazilian_discs']} discs); Brazilian / UCS = "
                f"{report['brazilian_over_ucs']:.3f} (laboratory LdB 9.3 / 200 = 0.047)")
        if ensemble:
            for k, st in report["statistics"].items():
                scale = 1.0 if k == "poisson_ratio" else (1e9 if k == "youngs_modulus"
                                                          else 1e6)
                log(f"  {k}: mean {st['mean'] / scale:.4g}, std {st['std'] / scale:.3g} "
                    f"over {len(specimens)} specimens")
    (out / "calibrated.toml").write_text(tomli_w.dumps({"solid": _solid_dict(calibrated)}))
    (out / "history.json").write_text(json.dumps({"history": history} | report, indent=1,
                                                 default=float))
    _report_figure(history or report.get("ucs_history", []), finals, targets,
                   out / "report.png", report["name"])
    return report


def _match_secant(specimens, solid, params, free, var, targets, loading, report, log):
    """One uniaxial test per specimen and one rescale of the modulus variable ``var`` so
    that the tests' mean secant E meets the target: ``(params, {youngs_modulus,
    poisson_ratio, ucs}, f)`` (the tests' mean nu and UCS, unchanged by the rescale, and
    the rescale factor f).  The equilibrium E is the tangent at the seat stress; the
    uniaxial test reports the secant at 50 % of the peak, lower where microcracks open
    before it.  At fixed ratios and strengths, scaling every stiffness by f scales the
    whole quasi-static curve's strain by 1/f (same forces, same breaks), so the rescale is
    exact."""
    material = _solid_from_params(solid, params)
    tests = [uniaxial_compression(sp.positions, sp.radii, material, loading)
             for sp in specimens]
    secant = float(np.mean([uc.youngs_modulus for uc in tests]))
    factor = targets["youngs_modulus"] / secant
    value = current_values(params, {var: free[var]})[var]
    params = apply(params, {var: free[var]}, {var: value * factor})
    report["secant_before_match"] = secant
    log(f"  uniaxial secant E {secant / 1e9:.5g} GPa: {var} x {factor:.5f}")
    return params, {"youngs_modulus": targets["youngs_modulus"],
                    "poisson_ratio": float(np.mean([uc.poisson_ratio for uc in tests])),
                    "ucs": float(np.mean([uc.ucs for uc in tests]))}, factor


def _solid_from_params(solid, params):
    fields = {f.name for f in dataclasses.fields(solid)}
    vals = {k: float(np.asarray(getattr(params, k))[0]) for k in fields
            if hasattr(params, k) and k not in ("density",)}
    if "bond_friction_angle" in vals:
        vals["bond_friction_angle"] = math.degrees(vals["bond_friction_angle"])
    return dataclasses.replace(solid, **vals)


def _solid_dict(solid) -> dict:
    return {k: v for k, v in dataclasses.asdict(solid).items() if not (
        isinstance(v, float) and math.isinf(v))}


def _report_figure(history, finals, targets, path, title):
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    if history:
        it = [h["iteration"] for h in history]
        if "loss" in history[0]:
            axes[0].semilogy(it, [max(h["loss"], 1e-16) for h in history], "o-")
            axes[0].set_ylabel("loss")
        else:  # strength scaling: the factor applied so far
            axes[0].plot(it, [h["tensile_strength"] / 1e6 for h in history], "o-")
            axes[0].set_ylabel("bond strength sigma_c = tau_c [MPa]")
        axes[0].set_xlabel("iteration")
        nu_axis = axes[1].twinx() if "poisson_ratio" in history[0] else None
        for k, color in zip(ELASTIC + ("ucs",), ("C0", "C1", "C2")):
            if k in history[0]:
                ax = nu_axis if k == "poisson_ratio" else axes[1]
                scale = {"youngs_modulus": 1e9, "ucs": 1e6}.get(k, 1.0)
                ax.plot(it, [h[k] / scale for h in history], "o-", color=color, label=k)
                if k in targets:
                    ax.axhline(targets[k] / scale, color=color, ls="--")
        # the quasi-static uniaxial test of the calibrated material (stars), and where a
        # match_test round restarted from targets shifted by that test's gap (dotted)
        x_end = it[-1] + 0.5
        for k, color in zip(ELASTIC + ("ucs",), ("C0", "C1", "C2")):
            if k in history[0] and k in targets:
                ax = nu_axis if k == "poisson_ratio" else axes[1]
                scale = {"youngs_modulus": 1e9, "ucs": 1e6}.get(k, 1.0)
                for final in finals:
                    value = {"youngs_modulus": final.youngs_modulus, "ucs": final.ucs,
                             "poisson_ratio": final.poisson_ratio}[k]
                    ax.plot([x_end], [value / scale], "*", ms=12, color=color)
        for h in history[1:]:
            if h["iteration"] > 0 and h.get("round", 0) != history[h["iteration"] - 1].get(
                    "round", 0):
                axes[1].axvline(h["iteration"] - 0.5, color="0.6", ls=":")
        axes[1].set_xlabel("iteration (stars: final uniaxial test)")
        axes[1].set_ylabel("E [GPa], UCS [MPa] (dashed: targets)")
        if nu_axis is not None:
            nu_axis.set_ylabel("Poisson's ratio (orange)", color="C1")
        axes[1].legend(fontsize=8, loc="center right")
    for k, final in enumerate(finals):
        c = final.curve
        axes[2].plot(1e3 * c.gauge_axial, c.stress / 1e6, color="C0", lw=1.0,
                     label="axial (gauge)" if k == 0 else None)
        axes[2].plot(-1e3 * c.gauge_lateral, c.stress / 1e6, color="C1", lw=1.0,
                     label="lateral (gauge, expansion < 0)" if k == 0 else None)
    if "ucs" in targets:
        axes[2].axhline(targets["ucs"] / 1e6, color="k", ls="--", label="target UCS")
    if "youngs_modulus" in targets:
        eps = np.linspace(0, 1e3 * float(np.max(finals[0].curve.gauge_axial)), 10)
        axes[2].plot(eps, targets["youngs_modulus"] * eps / 1e3 / 1e6, ":",
                     label="target E")
    axes[2].set_xlabel("strain [1e-3]")
    axes[2].set_ylabel("stress [MPa]")
    axes[2].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
