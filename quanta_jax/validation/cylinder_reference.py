"""Reference drag of a fixed circular cylinder: steady Navier-Stokes by finite elements.

An independent check for the SPH "viscous cylinder" validation, computed with scikit-fem
(Gustafsson & McBain 2020, J. Open Source Softw. 5:2369) on a mesh made by Triangle
(Shewchuk 1996), both OPTIONAL dependencies: ``pip install -e .[reference]``.  They are
imported inside the functions, so ``quanta_jax`` imports without them.

Equations (kinematic pressure p / rho, viscosity nu), steady and incompressible::

    (u . grad) u - nu lap u + grad p = 0,    div u = 0      in the fluid

weak form for all test (v, q): ``nu (grad u, grad v) + ((u . grad) u, v) - (p, div v)
- (q, div u) = 0``.  Discretisation: Taylor-Hood P2/P1 triangles (Taylor & Hood 1973,
Comput. Fluids 1:73-100), inf-sup stable, third order in velocity; the mesh is quadratic
(isoparametric), its cylinder-edge midpoints moved onto the circle.  Stokes start, Picard
(Oseen) steps until the update is below 0.1 U, then Newton to 1e-10 relative update.

Boundary conditions:

* inlet x = x0: u = (U, 0);  cylinder: u = 0 (no slip);
* outlet x = x1: natural "do-nothing" condition nu du/dn - p n = 0 of the weak form above;
* lateral y = y0, y1, ``lateral="slip"``: v = 0 (Dirichlet on the normal component) and the
  natural du/dy = 0 for the tangential one; ``lateral="freestream"``: u = (U, 0).

Why free slip stands for the SPH run's periodic y: a periodic column of cylinders with pitch H
has, for the steady flow at low Re (<= about 46, below the Hopf bifurcation), the symmetry
y -> 2 y_c - y about each cylinder's centreline, and the periodicity then makes the lines
midway between two cylinders (y_c +- H/2, i.e. y = 0 and y = 0.57 here) symmetry lines too:
there v = 0 and du/dy = 0, exactly the free-slip wall.  It would not hold for an unsteady,
shedding wake.

Forces: the "variational" (volume) form, F_x = -rho R_u(u_h, p_h; w) with R_u the momentum
residual above and w a discrete field equal to (1, 0) on the cylinder and 0 on the other
Dirichlet boundaries (lift: (0, 1)).  R_u vanishes for interior test functions, so any
extension of w gives the same number; it is equal to the boundary traction integral in the
continuum but converges at the rate of the energy error squared (Giles, Larson, Levenstam &
Suli 1997), not at the rate of the wall gradients.  C_d = F_x / (0.5 rho U^2 D), C_l alike.

Literature for the unbounded cylinder (``main``'s big-domain check): Dennis & Chang 1970,
J. Fluid Mech. 42:471-489: C_d = 2.045 (Re 20), 1.522 (Re 40), recirculation length
L/D = 0.94 and 2.345; other steady solutions give C_d 2.00-2.09 and 1.50-1.57 (the low end:
Fornberg 1980, J. Fluid Mech. 98:819-855, C_d 2.00 and 1.50, L/D 0.91 and 2.24).  A finite
square of side W raises C_d by about 2.5 % at W = 40 D and a few 0.1 % at 80 D: the viscous
far field decays slowly at these Re.

Run ``python -m quanta_jax.validation.cylinder_reference`` to rewrite
``data/viscous_cylinder_reference.json`` (10-25 minutes on 2 cores, mostly n_circle 256).
"""
from __future__ import annotations

import datetime
import json
import time
from importlib import metadata
from pathlib import Path

import numpy as np

DATA_FILE = Path(__file__).with_name("data") / "viscous_cylinder_reference.json"

# The SPH "viscous cylinder" case (SI units)
CHANNEL = dict(box=((0.0, 0.0), (0.77, 0.57)), centre=(0.25, 0.285), radius=0.1, U=1.0)
RE_CHANNEL = 30.0


def _require_reference_deps():
    """Import the optional FE stack, or say how to get it."""
    try:
        import skfem
        import triangle
    except ImportError as err:
        raise ImportError(
            "the cylinder reference needs scikit-fem and triangle: "
            "pip install -e .[reference]") from err
    return skfem, triangle


def _size_function(centre, radius, h0, grading, h_max, wake_length):
    """Target edge length: h0 on the cylinder, growing linearly off it and off a wake strip.

    All lengths scale with h0 (grading is per radius), so successive n_circle give a
    self-similar mesh family, which Richardson extrapolation assumes.
    """
    xc, yc = centre

    def size(x, y):
        d_cyl = np.hypot(x - xc, y - yc) - radius
        # the recirculation bubble and shear layers behind the cylinder: twice h0 on its axis
        xs = np.clip(x, xc, xc + wake_length)
        d_wake = np.maximum(np.hypot(x - xs, y - yc) - radius, 0.0)
        h = np.minimum(h0 * (1.0 + grading * np.maximum(d_cyl, 0.0) / radius),
                       h0 * (2.0 + grading * d_wake / radius))
        return np.minimum(h, h_max)

    return size


def _edge_points(a, b, size):
    """Points on segment a -> b (a included, b not) spaced by ``size``: the boundary is fixed
    beforehand because Triangle is run with 'Y' (no Steiner points on segments), which keeps
    the cylinder vertices on the circle."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    s = np.linspace(0.0, 1.0, 2001)
    xy = a[None] + s[:, None] * (b - a)[None]
    density = np.linalg.norm(b - a) / size(xy[:, 0], xy[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(s))])
    n = max(1, int(round(cum[-1])))
    s_pts = np.interp(np.arange(n) * cum[-1] / n, cum, s)
    return a[None] + s_pts[:, None] * (b - a)[None]


def _build_mesh(box, centre, radius, n_circle, grading, h_max_over_h0, wake_length):
    """Quadratic triangle mesh of the box minus the disc, boundaries named.

    Triangle (the ``triangle`` wheel) rather than gmsh: it is a self-contained C extension,
    while the gmsh wheel links the system's libGLU/libGL/libX11 and fails where those are
    missing; Triangle's per-triangle area constraint ('r' + 'a') gives the graded mesh.
    """
    skfem, triangle = _require_reference_deps()
    (x0, y0), (x1, y1) = box
    xc, yc = centre
    h0 = 2.0 * np.pi * radius / n_circle
    size = _size_function(centre, radius, h0, grading, h_max_over_h0 * h0, wake_length)

    theta = 2.0 * np.pi * np.arange(n_circle) / n_circle
    circle = np.c_[xc + radius * np.cos(theta), yc + radius * np.sin(theta)]
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    outer = np.vstack([_edge_points(corners[k], corners[(k + 1) % 4], size) for k in range(4)])
    nc, no = len(circle), len(outer)
    segments = np.vstack([np.c_[np.arange(nc), (np.arange(nc) + 1) % nc],
                          nc + np.c_[np.arange(no), (np.arange(no) + 1) % no]])
    pslg = dict(vertices=np.vstack([circle, outer]), segments=segments, holes=[[xc, yc]])
    area = np.sqrt(3.0) / 4.0  # equilateral triangle of unit edge
    tri = triangle.triangulate(pslg, f"pq30Ya{area * (h_max_over_h0 * h0) ** 2:.6e}")
    # refine until every triangle is within 10 % of its target area (a few passes)
    for _ in range(10):
        cen = tri["vertices"][tri["triangles"]].mean(axis=1)
        target = area * size(cen[:, 0], cen[:, 1]) ** 2
        v = tri["vertices"][tri["triangles"]]
        e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
        actual = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        if np.all(actual <= 1.1 * target):
            break
        tri = triangle.triangulate(dict(vertices=tri["vertices"], triangles=tri["triangles"],
                                        segments=tri["segments"],
                                        triangle_max_area=target[:, None]), "rpq30Ya")

    mesh1 = skfem.MeshTri1(tri["vertices"].T.copy(), tri["triangles"].T.copy())
    mesh = skfem.MeshTri2.from_mesh(mesh1)
    # isoparametric: put the P2 geometry nodes of the cylinder edges onto the circle
    on_cyl = mesh.facets_satisfying(
        lambda x: np.hypot(x[0] - xc, x[1] - yc) < radius + 1e-3 * h0, boundaries_only=True)
    dofs = np.unique(mesh.dofs.get_facet_dofs(on_cyl).flatten())
    doflocs = mesh.doflocs.copy()
    rel = doflocs[:, dofs] - np.array([[xc], [yc]])
    doflocs[:, dofs] = np.array([[xc], [yc]]) + radius * rel / np.linalg.norm(rel, axis=0)
    mesh = skfem.MeshTri2(doflocs, mesh.t)
    eps = 1e-9 * max(x1 - x0, y1 - y0)
    return mesh.with_boundaries({
        "inlet": lambda x: x[0] < x0 + eps,
        "outlet": lambda x: x[0] > x1 - eps,
        "lateral": lambda x: (x[1] < y0 + eps) | (x[1] > y1 - eps),
        "cylinder": lambda x: np.hypot(x[0] - xc, x[1] - yc) < radius + 1e-3 * h0,
    })


def steady_cylinder_drag(box=CHANNEL["box"], centre=CHANNEL["centre"], radius=CHANNEL["radius"],
                         U=CHANNEL["U"], nu=CHANNEL["U"] * 0.2 / RE_CHANNEL, lateral="slip",
                         outflow="do_nothing", n_circle=128, grading=2.0, h_max_over_h0=6.0,
                         wake_length=None, rho=1000.0):
    """Steady Taylor-Hood P2/P1 solve around a fixed cylinder; forces and wake length.

    ``box`` = ((x0, y0), (x1, y1)); ``lateral`` "slip" (v = 0, symmetry / periodic row) or
    "freestream" (u = (U, 0)); ``outflow`` "do_nothing" (viscous term nu grad u : grad v,
    natural condition nu du/dn - p n = 0) or "traction_free" (2 nu eps(u) : eps(v), natural
    condition (-p I + 2 nu eps(u)) n = 0): the two agree where the outlet flow is parallel and
    fully developed, so their difference measures the outlet's influence.

    Mesh: ``n_circle`` edges on the cylinder (h0 = 2 pi R / n), edge length growing as
    h0 (1 + grading d / R) with the distance d from the cylinder, capped at ``h_max_over_h0``
    h0, and 2 h0 along a strip of ``wake_length`` behind the centre (default 3 D).

    Returns cd, cl, wake_length_over_d (rear stagnation point to the first zero of u on the
    centreline, 0 if the flow does not separate), n_dofs, the forces per unit depth (N/m, with
    ``rho``), the mesh size and the solve's iteration counts and wall time.
    """
    t_start = time.perf_counter()
    skfem, _ = _require_reference_deps()
    import scipy.sparse as sp
    from skfem.helpers import ddot, div, dot, grad, mul, sym_grad

    if lateral not in ("slip", "freestream"):
        raise ValueError(f"lateral must be 'slip' or 'freestream', not {lateral!r}")
    if outflow not in ("do_nothing", "traction_free"):
        raise ValueError(f"outflow must be 'do_nothing' or 'traction_free', not {outflow!r}")
    diameter = 2.0 * radius
    if wake_length is None:
        wake_length = 3.0 * diameter
    mesh = _build_mesh(box, centre, radius, n_circle, grading, h_max_over_h0, wake_length)
    # order 5 integrates the convective term u.grad(u).v exactly on straight P2 triangles
    basis_u = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP2()), intorder=5)
    basis_p = basis_u.with_element(skfem.ElementTriP1())
    nu_dofs, np_dofs = basis_u.N, basis_p.N

    @skfem.BilinearForm
    def viscous(u, v, _):
        if outflow == "traction_free":
            return 2.0 * nu * ddot(sym_grad(u), sym_grad(v))
        return nu * ddot(grad(u), grad(v))

    @skfem.BilinearForm
    def minus_div(u, q, _):
        return -q * div(u)

    @skfem.BilinearForm
    def oseen(u, v, w):  # (u0 . grad) u . v: Picard matrix, and C(u0) u0 is the convection
        return dot(mul(grad(u), w["u0"]), v)

    @skfem.BilinearForm
    def newton_extra(u, v, w):  # (u . grad) u0 . v: the rest of the convection's Jacobian
        return dot(mul(grad(w["u0"]), u), v)

    K = skfem.asm(viscous, basis_u)
    B = skfem.asm(minus_div, basis_u, basis_p)
    zero_pp = sp.csr_matrix((np_dofs, np_dofs))

    def saddle(Kuu):
        return sp.bmat([[Kuu, B.T], [B, zero_pp]], format="csr")

    # Dirichlet data (velocity dofs only; the do-nothing outlet fixes the pressure level)
    inlet = basis_u.get_dofs("inlet")
    cyl = basis_u.get_dofs("cylinder")
    lat = basis_u.get_dofs("lateral")
    lat_dofs = lat.all("u^2") if lateral == "slip" else lat.all()
    D = np.unique(np.concatenate([inlet.all(), cyl.all(), lat_dofs]))
    x = np.zeros(nu_dofs + np_dofs)
    x[inlet.all("u^1")] = U
    if lateral == "freestream":
        x[lat.all("u^1")] = U

    def convection(x):
        u0 = basis_u.interpolate(x[:nu_dofs])
        return skfem.asm(oseen, basis_u, u0=u0), u0

    def residual(x, Kconv):
        return saddle(K + Kconv) @ x

    x = skfem.solve(*skfem.condense(saddle(K), np.zeros_like(x), x=x, D=D))  # Stokes
    n_picard = n_newton = 0
    scale = max(abs(U), 1e-30)
    for _ in range(30):
        C, _u0 = convection(x)
        dx = skfem.solve(*skfem.condense(saddle(K + C), -residual(x, C), D=D))
        x += dx
        n_picard += 1
        # Newton's basin at Re <= 40 is reached after a few Oseen steps; each costs a solve
        if np.max(np.abs(dx[:nu_dofs])) < 1e-1 * scale:
            break
    for _ in range(20):
        C, u0 = convection(x)
        J = saddle(K + C + skfem.asm(newton_extra, basis_u, u0=u0))
        dx = skfem.solve(*skfem.condense(J, -residual(x, C), D=D))
        x += dx
        n_newton += 1
        if np.max(np.abs(dx[:nu_dofs])) < 1e-10 * scale:
            break
    else:
        raise RuntimeError(f"Newton did not converge (last update {np.abs(dx).max():.2e})")

    # variational forces: minus the momentum residual tested with w = e_x / e_y on the cylinder
    r_u = residual(x, convection(x)[0])[:nu_dofs]
    fx = -rho * r_u[cyl.all("u^1")].sum()
    fy = -rho * r_u[cyl.all("u^2")].sum()
    q_dyn = 0.5 * rho * U ** 2 * diameter
    # pressure part of the drag, int p n_x ds (n the fluid's outward normal: into the body;
    # p here is kinematic, p / rho); the rest is the viscous (skin-friction) part
    facets = skfem.FacetBasis(mesh, skfem.ElementTriP1(), facets=mesh.boundaries["cylinder"],
                              intorder=4)

    @skfem.Functional
    def pressure_x(w):
        return w["p"] * w.n[0]

    fx_p = rho * pressure_x.assemble(facets, p=facets.interpolate(x[nu_dofs:]))

    # wake: first sign change of u on the centreline behind the rear stagnation point
    xc, yc = centre
    x_end = box[1][0]
    xs = np.linspace(xc + radius * (1.0 + 1e-6), x_end - 1e-9 * (x_end - xc), 4001)
    # scikit-fem has no point locator for quadratic meshes: probe on the straight-sided mesh of
    # the same topology (same dof numbering); the two differ only in the cells touching the
    # cylinder, where u is O(h) anyway and does not change sign
    straight = skfem.Basis(skfem.MeshTri1(mesh.p, mesh.t), basis_u.elem)
    probes = straight.probes(np.vstack([xs, np.full_like(xs, yc)]))
    u_line = (probes @ x[:nu_dofs])[: xs.size]
    wake = 0.0
    if u_line[1] < 0.0:
        k = int(np.argmax(u_line[1:] >= 0.0)) + 1
        if u_line[k] < 0.0:
            raise RuntimeError("the recirculation reaches the outlet: lengthen the domain")
        x0 = xs[k - 1] - u_line[k - 1] * (xs[k] - xs[k - 1]) / (u_line[k] - u_line[k - 1])
        wake = (x0 - (xc + radius)) / diameter

    return dict(cd=float(fx / q_dyn), cl=float(fy / q_dyn), cd_pressure=float(fx_p / q_dyn),
                wake_length_over_d=float(wake),
                n_dofs=int(nu_dofs + np_dofs), n_triangles=int(mesh.nelements),
                fx_n_per_m=float(fx), fy_n_per_m=float(fy), picard_steps=n_picard,
                newton_steps=n_newton, wall_s=round(time.perf_counter() - t_start, 2))


def _richardson(levels):
    """Converged value from the three finest levels (refinement ratio 2 in h0).

    Returns (estimate, observed order); the order is None, and the estimate the finest value,
    when the differences do not shrink monotonically (unstructured meshes are only roughly
    self-similar, so at round-off-sized differences the order is meaningless).
    """
    c1, c2, c3 = (lev["cd"] for lev in levels[-3:])
    d12, d23 = c2 - c1, c3 - c2
    if d12 == 0.0 or d23 / d12 <= 0.0 or abs(d23) >= abs(d12):
        return c3, None
    order = float(np.log2(d12 / d23))
    return float(c3 + d23 / (2.0 ** order - 1.0)), order


def _unbounded_check(re, width_d, n_circle, lateral="slip"):
    """Cylinder D = 0.2 in a square of ``width_d`` D, centre at 1/3 of the length."""
    return _cylinder_in_channel(re, width_d, width_d, width_d / 3.0, n_circle, lateral)


def _cylinder_in_channel(re, length_d, width_d, upstream_d, n_circle, lateral="slip"):
    """Cylinder D = 0.2, U = 1 in a channel ``length_d`` x ``width_d`` D, centre
    ``upstream_d`` D behind the inlet and at mid-height."""
    D = 0.2
    L, W = length_d * D, width_d * D
    return steady_cylinder_drag(box=((0.0, 0.0), (L, W)), centre=(upstream_d * D, W / 2.0),
                                radius=D / 2, U=1.0, nu=D / re, lateral=lateral,
                                n_circle=n_circle, grading=2.0,
                                # far field 1 D per edge (2 D in the 80 D square)
                                h_max_over_h0=n_circle / np.pi
                                * max(1.0, max(length_d, width_d) / 40.0),
                                wake_length=1.0)


def add_wide_box(box_d=(20.0, 20.0), upstream_d=7.0, n_circle=64, res=(20, 40),
                 out=DATA_FILE):
    """Add the steady C_d of the SPH wide-box cylinder (``viscous_cylinder.wide_box_scene``:
    D = 0.2 m, a channel ``box_d`` D with the centre ``upstream_d`` D behind the inlet, slip
    walls = periodic row) at each Reynolds number of ``res`` to an existing data file."""
    data = json.loads(Path(out).read_text())
    runs = {}
    for re in res:
        r = _cylinder_in_channel(re, box_d[0], box_d[1], upstream_d, n_circle)
        runs[f"re{re}"] = r
        print(f"wide box Re {re}: C_d {r['cd']:.4f}  L/D {r['wake_length_over_d']:.3f}  "
              f"{r['wall_s']} s", flush=True)
    data["wide_box"] = {"settings": dict(box_d=list(box_d), upstream_d=upstream_d, D=0.2,
                                         n_circle=n_circle, lateral="slip (= periodic row)"),
                        "runs": runs}
    Path(out).write_text(json.dumps(data, indent=1) + "\n")
    return runs


def add_pressure_split(n_circle=128, out=DATA_FILE):
    """Add the pressure part of the channel C_d (level ``n_circle``) to an existing data
    file (one solve instead of the whole study)."""
    nu = CHANNEL["U"] * 2.0 * CHANNEL["radius"] / RE_CHANNEL
    res = steady_cylinder_drag(**CHANNEL, nu=nu, n_circle=n_circle)
    data = json.loads(Path(out).read_text())
    data["channel"]["cd_pressure"] = res["cd_pressure"]
    data["channel"]["cd_pressure_n_circle"] = n_circle
    Path(out).write_text(json.dumps(data, indent=1) + "\n")
    print(f"C_d {res['cd']:.6f} = pressure {res['cd_pressure']:.6f} + viscous "
          f"{res['cd'] - res['cd_pressure']:.6f} (n_circle {n_circle})")


def main(levels=(32, 64, 128, 256), out=DATA_FILE):
    """Convergence study of the SPH channel case and the Re 20 / 40 solver check -> JSON."""
    _require_reference_deps()  # fail now, not after the first runs
    t0 = time.perf_counter()
    nu = CHANNEL["U"] * 2.0 * CHANNEL["radius"] / RE_CHANNEL
    study = []
    for n in levels:
        res = steady_cylinder_drag(**CHANNEL, nu=nu, n_circle=n)
        study.append(dict(n_circle=n, **res))
        print(f"channel Re 30  n_circle {n:4d}: C_d {res['cd']:.6f}  C_l {res['cl']:+.1e}  "
              f"L/D {res['wake_length_over_d']:.4f}  dofs {res['n_dofs']}  {res['wall_s']} s",
              flush=True)
    cd_conv, order = _richardson(study)
    # outlet-condition and outlet-position sensitivity on the second level
    n_sens = levels[1]
    sens = {
        "traction_free_outflow": steady_cylinder_drag(**CHANNEL, nu=nu, n_circle=n_sens,
                                                      outflow="traction_free"),
        "outlet_at_x_1.5": steady_cylinder_drag(**{**CHANNEL, "box": ((0.0, 0.0), (1.5, 0.57))},
                                                nu=nu, n_circle=n_sens),
    }
    base = study[1]["cd"]
    for name, res in sens.items():
        res["cd_change_rel"] = res["cd"] / base - 1.0
        print(f"sensitivity {name}: C_d {res['cd']:.6f} ({res['cd_change_rel']:+.1e})",
              flush=True)

    literature = {20: dict(cd=2.045, wake_length_over_d=0.94),
                  40: dict(cd=1.522, wake_length_over_d=2.345)}
    checks = []
    for re, lit in literature.items():
        for width_d, n in ((40, 64), (40, 96), (80, 64)):
            res = _unbounded_check(re, width_d, n)
            res.update(re=re, domain_d=width_d, n_circle=n,
                       cd_vs_dennis_chang_rel=res["cd"] / lit["cd"] - 1.0)
            checks.append(res)
            print(f"unbounded Re {re}  {width_d} D  n_circle {n}: C_d {res['cd']:.4f} "
                  f"({res['cd_vs_dennis_chang_rel']:+.2%} vs {lit['cd']})  "
                  f"L/D {res['wake_length_over_d']:.3f} (vs {lit['wake_length_over_d']})  "
                  f"{res['wall_s']} s", flush=True)

    data = {
        "description": "Steady Navier-Stokes (Taylor-Hood P2/P1, Newton) drag of the SPH "
                       "viscous-cylinder case; see quanta_jax/validation/cylinder_reference.py",
        "date": datetime.date.today().isoformat(),
        "versions": {pkg: metadata.version(pkg) for pkg in ("scikit-fem", "triangle", "numpy",
                                                            "scipy")},
        "channel": {
            "settings": dict(box=CHANNEL["box"], centre=CHANNEL["centre"],
                             radius=CHANNEL["radius"], U=CHANNEL["U"], nu=nu, rho=1000.0,
                             re=RE_CHANNEL, lateral="slip (= periodic row, pitch 0.57)",
                             outflow="do_nothing", grading=2.0, h_max_over_h0=6.0),
            "levels": study,
            "cd_converged": cd_conv,
            "cd_observed_order": order,
            "cd_finest_minus_previous": study[-1]["cd"] - study[-2]["cd"],
            "cl_finest": study[-1]["cl"],
            "wake_length_over_d": study[-1]["wake_length_over_d"],
            "cd_pressure": study[-1]["cd_pressure"],
            "sensitivity_at_n_circle": n_sens,
            "sensitivity": sens,
        },
        "unbounded_checks": {
            "settings": "square of domain_d D, centre at 1/3 length and mid-height, inlet "
                        "u = (U, 0), slip top/bottom, do-nothing outlet, grading 2, far "
                        "field 1 D (40 D) / 2 D (80 D)",
            "literature": {f"re{re}": dict(lit, source="Dennis & Chang 1970")
                           for re, lit in literature.items()},
            "runs": checks,
        },
        "total_wall_s": round(time.perf_counter() - t0, 1),
    }
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"C_d converged {cd_conv:.6f} (order {order}); wrote {out}")
    return data


if __name__ == "__main__":
    main()
