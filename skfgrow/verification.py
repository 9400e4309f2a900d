"""Analytic benchmark problems for the solid-shell element.

Each function builds a problem, solves it and returns the ratio of the finite
element answer to the analytic one, so tests, benchmarks and the command line
share one definition.  References:

* Kirchhoff square plate, side a, D = E t^3 / (12 (1 - nu^2)), centre
  deflection under uniform q: simply supported 0.00406235 q a^4 / D, clamped
  0.00126532 q a^4 / D (Timoshenko & Woinowsky-Krieger, Theory of Plates and
  Shells, tables 8 and 35).
* Thin curved beam (Castigliano, bending energy only): quarter ring of radius
  R clamped at one end, tip force P along the radius of the clamped end
  (tangent to the ring at the tip): M(phi) = P R (1 - sin phi), tip deflection
  (3 pi / 4 - 2) P R^3 / (E I).
* Euler-Bernoulli cantilever, first bending frequency
  omega_1 = 1.87510^2 sqrt(E I / (rho A L^4)).
* Bend growth of a free strip (+g on the back, -g on the front, nu = 0): a
  stress-free cylinder of curvature kappa = bend_curvature(g, t) (the
  element's own quadrature; :func:`skfgrow.growth.bend_curvature`).
* Self-equilibrated stress: a body without loads in equilibrium (div sigma
  = 0 inside, sigma n = 0 on its whole boundary) has int sigma dV = 0, since
  sigma_ij = d(x_j sigma_ik)/dx_k there and the divergence theorem leaves
  only the boundary's zero traction (the mean of any self-equilibrated stress
  vanishes; e.g. Mura, Micromechanics of Defects in Solids, 1987).  For the
  element: a linear virtual field u = L x is exact on a flat sheet, so where
  the plastic forces vanish sum_q sigma_q dV_q = 0 to round-off.
* Post-buckling of a strip clamped at both ends (immovable) under uniform
  isotropic growth g, nu = 0: von Karman's strip buckles at the Euler strain
  g_c = pi^2 t^2 / (3 L^2) into w = (A / 2) (1 - cos(2 pi x / L)) with the
  exact amplitude A = (2 L / pi) sqrt(g - g_c) (the membrane force stays at
  the Euler load and the growth in excess of g_c is taken up by the arc
  length: Timoshenko & Gere, Theory of Elastic Stability, 2nd ed., 2.7).
* A free band folded by bend growth that varies only across it (along y): the
  antisymmetric profile has no mid-plane strain, so to first order in the
  growth the band is a stress-free generalised cylinder whose mid-surface
  keeps its rest length and whose curvature at each y is bend_curvature(gain *
  absorbed(y), t); the normal turns in all by the integral of that curvature
  along y.  The elements integrate the growth with their shape functions, so
  the curvature at each y is the mean over the width weighted by the vertices'
  lumped areas: the fold is (1 / width) sum_i A_i kappa_i.  On diagonals all
  one way the field depends on y only and that is the integral along the
  centreline; on alternate diagonals the lumped-mass diffusion leaves a
  checkerboard between the vertices where 4 and 8 triangles meet (their
  lumped areas are 2 h^2 / 3 and 4 h^2 / 3), up to 6.2 % on the flanks at
  h = 0.05, falling as h^2, and a centreline sample overstates the fold by
  0.10 to 0.13 % on 20 squares across (a linear solve of the element on a
  diffused band meets the area mean to 1e-6).  At second order the finite stretches the three levels
  accumulate (exp(+-g), not 1 +- g) do not lie on a line through the
  thickness, and a wedge (linear through it) leaves the difference as a
  residual strain symmetric through the thickness. Measured in the crease
  (|y| < 0.1, 1 x 2 strip, peak growth 0.23), the residual strain along y:
  (front + back) / 2 - mid 1.35 % on 20 squares across, 1.14 % on 10, 0.089 %
  at a quarter of the gain (quadratic).  The column that balances those
  stretches (:func:`skfgrow.growth.finite_bend_curvature`) turns 0.2 % less
  than the linear oracle says at this growth, and the band converges to it:
  +0.51 / +0.08 / -0.004 % on 10 / 20 / 40 across at its force equilibrium.
  The antisymmetric part (front - back) / 2, a bending residual, is the
  mesh's: -0.50 / -0.16 / -0.04 % on 10 / 20 / 40 across. Table:
  docs/verification_fold.md (benchmarks/fold_study.py).
* A half-plane held at concentration c with first-order absorption k
  (u_t = D u_xx - k u, u(0, t) = c, u(x, 0) = 0): the flux into the free half
  is c sqrt(D k) [erf(sqrt(k t)) + exp(-k t) / sqrt(pi k t)] (Danckwerts,
  Trans. Faraday Soc. 47 (1951) 1014; Crank, The Mathematics of Diffusion,
  2nd ed., 1975, 14.2), and what entered at s has decayed by exp(-k (T - s))
  at T, so the free half has absorbed int_0^T F(s) (1 - exp(-k (T - s))) ds.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import mesh as meshes
from .dynamics import solve_static
from .shell.geometry import Shell
from .shell.material import LinearElastic

__all__ = ["PLATE_COEFFICIENTS", "PlateResult", "square_plate", "quarter_ring",
           "cantilever_frequency", "bend_roll", "circle_curvature", "StripBuckling",
           "clamped_strip_buckling", "FreeSheetBuckling", "free_sheet_buckling",
           "FoldedBand", "folded_band", "SelfEquilibrium", "mean_stress_ratio",
           "self_equilibrated_bump", "held_half_plane_dose", "held_half_plane_scene",
           "produced_dose", "refined_field_through_remesh"]

#: Kirchhoff centre-deflection coefficients w = c q a^4 / D.
PLATE_COEFFICIENTS = {"simply_supported": 0.00406235, "clamped": 0.00126532}


@dataclass
class PlateResult:
    ratio: float          # w_FE / w_Kirchhoff at the centre
    w_centre: float       # FE centre deflection [m]
    w_reference: float    # Kirchhoff deflection [m]
    n_elements: int
    shell: Shell | None = None


def square_plate(n: int, slenderness: float, support: str = "simply_supported", *,
                 formulation="ans", nu: float = 0.3, pattern: str = "right",
                 perturbation: float = 0.0, seed: int = 0, side: float = 1.0,
                 E: float = 1.0e6, load: float = 1.0, solver: str = "auto",
                 keep_shell: bool = False) -> PlateResult:
    """Centre deflection of a square plate under uniform load, relative to Kirchhoff.

    Parameters
    ----------
    n : squares per side (2 triangles each, 4 for ``pattern="crossed"``).
    slenderness : side / thickness (L/t).
    support : ``"simply_supported"`` (hard: w = 0 and the director's tilt along
        the edge fixed, the Kirchhoff condition dw/ds = 0) or ``"clamped"``
        (front and back nodes fixed).
    perturbation : interior vertices moved by up to this fraction of h = side/n.
    """
    if support not in PLATE_COEFFICIENTS:
        raise ValueError(f"support must be one of {sorted(PLATE_COEFFICIENTS)}, got {support!r}")
    h = side / n
    p, t = meshes.rectangle(n, n, side, side, pattern=pattern, center=True)
    if perturbation:
        p = meshes.perturb(p, t, perturbation * h, seed=seed)
    thickness = side / slenderness
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(E, nu)
    nn = shell.n_nodes
    tol = 1e-9 * side
    on_x = np.abs(np.abs(p[:, 0]) - side / 2) < tol        # edges x = +-a/2 (run along y)
    on_y = np.abs(np.abs(p[:, 1]) - side / 2) < tol
    fixed = np.zeros((2, nn, 3), bool)
    if support == "clamped":
        fixed[:, on_x | on_y, :] = True
    else:
        fixed[:, on_x | on_y, 2] = True
        # director tilt along the edge: fix that component on both nodes (front and
        # back move together along the edge direction)
        fixed[:, on_x, 1] = True
        fixed[:, on_y, 0] = True
        # remove the in-plane rigid motion that remains: the edge-parallel
        # components are now fixed, so only the centre's normal-to-edge
        # directions are free -- no further constraint is needed.
    forces = shell.area_load([0.0, 0.0, -load])
    res = solve_static(shell, mat, formulation=formulation, fixed=fixed, forces=forces, solver=solver)
    centre = np.argmin(np.linalg.norm(p[:, :2], axis=1))
    w = -res.mid[centre, 2]
    D = E * thickness**3 / (12 * (1 - nu**2))
    w_ref = PLATE_COEFFICIENTS[support] * load * side**4 / D
    return PlateResult(ratio=w / w_ref, w_centre=w, w_reference=w_ref, n_elements=shell.n_elements,
                       shell=shell if keep_shell else None)


def quarter_ring(n_arc: int, slenderness: float, *, formulation="ans", n_width: int = 1,
                 radius: float = 1.0, width: float = 0.1, E: float = 1.0e6,
                 solver: str = "auto") -> float:
    """Tip deflection of a clamped quarter ring under an end load / thin-beam theory.

    The ring (radius R, width b, thickness t = R / slenderness, nu = 0 so the
    strip is a beam) spans 90 degrees in the x-z plane; the end at angle 0 is
    clamped, the other end carries a force P along the clamped end's radius.
    Reference: delta = (3 pi/4 - 2) P R^3 / (E I), I = b t^3 / 12 (bending only; axial
    and shear contributions are O((t/R)^2)).
    """
    angles = np.linspace(0.0, np.pi / 2, n_arc + 1)
    ys = np.linspace(-width / 2, width / 2, n_width + 1)
    A, Y = np.meshgrid(angles, ys, indexing="xy")
    # ring in the x-z plane, outward normal = radial direction
    pts = np.column_stack([radius * np.cos(A.ravel()), Y.ravel(), radius * np.sin(A.ravel())])
    tris = []
    for j in range(n_width):
        for i in range(n_arc):
            a = j * (n_arc + 1) + i
            b, c, d = a + 1, a + n_arc + 1, a + n_arc + 2
            tris += [[a, c, d], [a, d, b]]
    tris = np.array(tris)
    # orient so the right-hand normal points outward (radially)
    nrm = np.cross(pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]])
    centroid = pts[tris].mean(axis=1)
    radial = centroid * [1, 0, 1]
    flip = np.einsum("ij,ij->i", nrm, radial) < 0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    t = radius / slenderness
    # radial directors: the ring's exact normals
    directors = pts * [1, 0, 1] / radius * t
    shell = Shell.from_surface(pts, tris, t, directors=directors)
    mat = LinearElastic(E, 0.0)
    nn = shell.n_nodes
    fixed = np.zeros((2, nn, 3), bool)
    clamped = np.isclose(A.ravel(), 0.0)
    tip = np.isclose(A.ravel(), np.pi / 2)
    fixed[:, clamped, :] = True
    P = 1.0
    forces = np.zeros((2, nn, 3))
    # force along x (the radius of the clamped end), split over tip front/back nodes
    forces[:, tip, 0] = P / (2 * tip.sum())
    res = solve_static(shell, mat, formulation=formulation, fixed=fixed, forces=forces, solver=solver)
    delta = res.mid[tip, 0].mean()
    EI = E * width * t**3 / 12
    return delta / ((0.75 * np.pi - 2.0) * P * radius**3 / EI)


def cantilever_frequency(n_length: int = 40, n_width: int = 2, *, length: float = 1.0,
                         width: float = 0.05, thickness: float = 0.01, formulation="ans",
                         E: float = 1.0e6, density: float = 100.0):
    """First bending frequency of a cantilever strip (nu = 0) from K and lumped M.

    Returns (omega_FE, omega_EB) [rad/s].
    """
    import scipy.sparse.linalg as spla
    from .dynamics import ShellOperators, solve_basis

    p, t = meshes.rectangle(n_length, n_width, length, width, pattern="alternate", center=False)
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(E, 0.0, density=density)
    ops = ShellOperators(shell, mat, formulation)
    fixed = np.zeros((2, shell.n_nodes, 3), bool)
    fixed[:, np.isclose(p[:, 0], 0.0), :] = True
    _, fixed_y, _ = solve_basis(fixed)
    free = ~fixed_y
    K = ops.K[free][:, free].tocsc()
    M = ops.M[free][:, free].tocsc()
    vals = spla.eigsh(K, k=3, M=M, sigma=0.0, which="LM", return_eigenvectors=False)
    omega = np.sqrt(np.sort(vals)[0])
    I = width * thickness**3 / 12
    omega_eb = 1.875104068711961**2 * np.sqrt(E * I / (density * width * thickness * length**4))
    return omega, omega_eb


def circle_curvature(u, v):
    """Curvature [1/m] of the least-squares circle through the plane points (u, v), each (k,).

    Fits u^2 + v^2 + a u + b v + c = 0 (algebraic fit, exact for points on a circle).
    """
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    a, b, c = np.linalg.lstsq(np.column_stack([u, v, np.ones_like(u)]), -(u**2 + v**2), rcond=None)[0]
    return 1.0 / np.sqrt(a * a / 4 + b * b / 4 - c)


def bend_roll(turns: float, *, method: str = "embed", thickness: float = 0.01, n_length: int = 20,
              n_grow: int = 100, n_relax: int = 300, formulation="ans", E: float = 1e5,
              dt: float = 0.01, alpha: float = 1.0, beta: float = 0.05, iterations: int = 0,
              tolerance: float = 0.0, every: int = 0):
    """Roll a free strip (1 x 0.1, nu = 0) by bend growth; curvature over the predicted one.

    The growth for ``turns`` full turns of the strip's length is spread over
    ``n_grow`` steps of ``dt`` [s], then the strip relaxes ``n_relax`` steps.
    ``method``: ``"embed"`` (plastic embedding) or ``"multiplicative"`` (fixed
    rest configuration, corotated linear world with the accumulated plastic
    strain).  ``alpha`` [1/s], ``beta`` [s]: Rayleigh damping alpha M + beta K
    (the thesis's 1.0 and 0.05).  ``iterations``: quasi-static corrections per
    step, ``tolerance`` their stopping rule (:meth:`skfgrow.embedding.EmbeddingSolver.step`).  Returns the ratio of the fitted circle's curvature to
    ``turns * 2 pi / length``; with ``every > 0`` returns ``(steps, ratios)``
    sampled every ``every`` steps instead.
    """
    from .embedding import EmbeddingSolver, add_growth, initial_target, rest_geometry
    from .growth import Species, bend_curvature, growth_frames, plastic_increment
    if method not in ("embed", "multiplicative"):
        raise ValueError(f"bend_roll: method must be 'embed' or 'multiplicative', got {method!r}")
    length, width = 1.0, 0.1
    p, t = meshes.rectangle(n_length, 2, length, width, pattern="alternate")
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(E, 0.0, density=1.0)
    rest0 = np.stack([shell.front, shell.back])
    _, k1 = bend_curvature(1.0, thickness)
    g_total = turns * 2 * np.pi / (abs(k1) * length)
    species = [Species("b", 0.0, growth="PAR", subtype="bend")]
    absorbed = np.full((len(p), 1), g_total / n_grow)
    kappa = abs(k1) * g_total
    samples = ([], [])

    def ratio(shape):
        mid = 0.5 * (shape[0] + shape[1])
        return circle_curvature(mid[:, 0], mid[:, 2]) / kappa

    def sample(k, shape):
        samples[0].append(k)
        samples[1].append(ratio(shape))

    if method == "embed":
        solver = EmbeddingSolver(t, len(p), mat, formulation, alpha=alpha, beta=beta)
        shape, v = rest0.copy(), np.zeros_like(rest0)
        target = initial_target(rest_geometry(shape, t, formulation))
        for k in range(n_grow + n_relax):
            if k < n_grow:
                rg = rest_geometry(shape, t, formulation)
                inc = plastic_increment(absorbed, t, species, growth_frames(rg.M, (1.0, 0, 0)))
                target = add_growth(rg, target, inc)
            shape, v, _ = solver.step(shape, v, target, dt, iterations=iterations, tolerance=tolerance)
            if every and (k + 1) % every == 0:
                sample(k + 1, shape)
    else:
        from .corotation import CorotatedWorld
        world_solver = CorotatedWorld(t, len(p), mat, formulation, alpha=alpha, beta=beta)
        rg0 = rest_geometry(rest0, t, formulation)
        inc = plastic_increment(absorbed, t, species, growth_frames(rg0.M, (1.0, 0, 0)))
        shape, v = rest0.copy(), np.zeros_like(rest0)
        plastic = np.zeros_like(inc)
        for k in range(n_grow + n_relax):
            if k < n_grow:
                plastic = plastic + inc
            shape, v = world_solver.step(rest0, shape, v, dt, plastic=plastic)
            if every and (k + 1) % every == 0:
                sample(k + 1, shape)
    if every:
        return np.array(samples[0]), np.array(samples[1])
    return ratio(shape)


def end_rows_fold(front, triangles, origin, x_mask=None) -> float:
    """Angle [deg] between the mean normals of the last row of elements at each end of a strip.

    front : (n, 3) positions to measure [m]; triangles : (m, 3); origin : (n, 3)
    rest layout, a structured grid whose ends are its lowest and highest y.
    x_mask : optional callable on the elements' rest x that keeps only some of
    each row.  Face normals only (no vertex normals, no extrapolation), so it
    measures the turn between the two ends whatever the fold's shape.
    """
    w, t, X = np.asarray(front, float), np.asarray(triangles), np.asarray(origin, float)
    centre = X[t].mean(axis=1)
    normal = np.cross(w[t[:, 1]] - w[t[:, 0]], w[t[:, 2]] - w[t[:, 0]])
    low, high = X[:, 1].min(), X[:, 1].max()
    row = np.diff(np.unique(X[:, 1])).max()             # element size along y
    keep = np.ones(len(t), bool) if x_mask is None else x_mask(centre[:, 0])
    a = normal[keep & (centre[:, 1] > high - row)].sum(axis=0)
    b = normal[keep & (centre[:, 1] < low + row)].sum(axis=0)
    return float(np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b)))


@dataclass
class FoldedBand:
    """A free band folded by diffused bend growth: the fold angle against its growth's.

    measured : total turning of the front surface's normal along the rest
        centreline x = 0 (:func:`skfgrow.measures.rolled_angle`) [deg].
    predicted : the oracle, the integral along y of bend_curvature(gain *
        absorbed, t) averaged over the width as the elements integrate it:
        (1 / width) sum_i A_i kappa_i with the lumped vertex areas A_i of the
        rest layout, from the run's record of absorbed morphogen [deg].
    centreline : the same integral of the vertices on the centreline alone
        (trapezoidal rule) [deg]: 0.1 % more than ``predicted`` on
        alternate diagonals, whose diffusion leaves a vertex checkerboard
        (module docstring), equal on diagonals all one way.
    finite : ``predicted`` with the growth taken as it accumulates,
        multiplicatively (:func:`skfgrow.growth.finite_bend_curvature`) [deg]:
        0.2 % less at the reference gain; the band converges to it under mesh
        refinement (docs/verification_fold.md).
    wall : seconds for the run.
    scene : the scene after the run.
    """

    measured: float
    predicted: float
    centreline: float
    finite: float
    wall: float
    scene: object

    @property
    def ratio(self) -> float:
        return self.measured / self.predicted

    def force_equilibrium(self):
        """(rest (2, n, 3) [m], residuals [N]) where the plastic forces vanish.

        :meth:`skfgrow.embedding.EmbeddingSolver.force_equilibrium` from the
        scene's final state, which it leaves unchanged: where the dynamics
        come to rest.
        """
        from .embedding import EmbeddingSolver
        s = self.scene.state
        return EmbeddingSolver(s.triangles, s.n_nodes, self.scene.material,
                               self.scene.config.formulation).force_equilibrium(s.rest, s.target)

    def at_force_equilibrium(self) -> float:
        """The fold [deg] at :meth:`force_equilibrium`, measured as :attr:`measured`."""
        from .measures import rolled_angle
        balanced, _ = self.force_equilibrium()
        return rolled_angle(balanced[0], self.scene.state.triangles, self.scene.origin)


def folded_band(corrections: int = 4, *, n: int = 10, length: float = 4.0, gain: float = 0.6,
                thickness: float = 0.1, end_time: float = 5.0, diffusion: float | None = None,
                dt: float | None = None, nu: float | None = None,
                tolerance: float = 1e-3, imperfection: float = 1e-3, seed: int = 0,
                pattern: str = "alternate") -> FoldedBand:
    """Fold a free 1 x ``length`` strip [m] by a bend morphogen held on the band |y| < 0.1.

    The arc ridge's layout and rates (thesis 4.1; ``n`` squares across, a
    morphogen held at 1 for 1 s, diffusion 1e-3 m^2/s, absorption 0.001 per
    0.01 s, E = 1e5 Pa, nu = 0.33, density 100, dt = 0.01 s), but with one
    species only: bend growth along y (PAR = y) with ``gain``
    [-/concentration], which diffuses out of the band and folds it about the
    x axis.  ``corrections``: equilibrium corrections per step
    (``SceneConfig.equilibrium_iterations``; 0 = the thesis's single damped
    step), stopped early by ``tolerance`` (``SceneConfig.equilibrium_tolerance``).
    ``diffusion`` [m^2/s], ``dt`` [s] and ``nu`` replace the arc ridge's values
    when given (benchmarks/fold_study.py varies them).  ``imperfection``
    [-]: amplitude of the scene's seeded random offset along the normals
    (``Scene(imperfection=..., seed=seed)``) over the thickness; it is
    stress-free, so the band keeps it and it tilts the end rows by up to
    0.1 deg (0 for the fold study's rows).  ``pattern``: the diagonals of
    the squares (:func:`skfgrow.mesh.rectangle`).  Oracle in the module
    docstring.
    """
    import time

    from .demos import BASIC_DIFFUSION, THESIS_DEFAULTS as thesis
    from .diffusion import lumped_mass
    from .growth import Species, bend_curvature, finite_bend_curvature
    from .measures import centreline, rolled_angle
    from .runner import run
    from .scene import MorphogenSource, Scene, SceneConfig
    p, t = meshes.rectangle(n, int(round(length * n)), 1.0, length, pattern=pattern)
    species = Species("bend", BASIC_DIFFUSION if diffusion is None else diffusion, growth="PAR",
                      subtype="bend", absorption=thesis["absorption"], gain=gain)
    config = SceneConfig(dt=thesis["dt"] if dt is None else dt, end_time=end_time,
                         damping_alpha=thesis["damping_alpha"], damping_beta=thesis["damping_beta"],
                         equilibrium_iterations=corrections, equilibrium_tolerance=tolerance)
    scene = Scene(Shell.from_surface(p, t, thickness),
                  LinearElastic(1e5, thesis["nu"] if nu is None else nu, density=thesis["density"]),
                  [species],
                  sources=[MorphogenSource(np.abs(p[:, 1]) < 0.1, {"bend": 1.0}, 0.0, 1.0)],
                  config=config, imperfection=imperfection * thickness, seed=seed, name="folded_band")
    t0 = time.perf_counter()
    run(scene, None, progress=False, measures=False)
    wall = time.perf_counter() - t0
    s = scene.state
    g = gain * s.absorbed[:, 0]
    _, kappa = bend_curvature(g, thickness)
    _, turn = finite_bend_curvature(g, thickness)
    area = lumped_mass(scene.origin, s.triangles) / float(np.ptp(scene.origin[:, 0]))
    path = centreline(scene.origin, triangles=s.triangles)
    along = float(np.degrees(abs(np.trapezoid(kappa[path], scene.origin[path, 1]))))
    return FoldedBand(rolled_angle(s.world[0], s.triangles, scene.origin),
                      float(np.degrees(abs(area @ kappa))), along, float(np.degrees(abs(area @ turn))),
                      wall, scene)


@dataclass
class SelfEquilibrium:
    """Mean residual stress of a free sheet: |sum_q sigma_q dV_q| / sum_q |sigma_q| dV_q.

    Largest component of the volume integral of the residual stress
    (:func:`skfgrow.embedding.residual_stress`, global components) over the
    integral of its Frobenius norm, each [-]:

    before : the grown sheet not yet moved.
    balanced : at its force equilibrium (f_p = 0 to 1e-11 of the force scale).
    corrected : after one step with up to 20 equilibrium corrections and no
        tolerance (the line search on the residual energy).
    iterations : force-equilibrium iterations; corrections: those the step made.
    energy_balanced, energy_corrected : residual energies of the two states [J].
    """

    before: float
    balanced: float
    corrected: float
    iterations: int
    corrections: int
    energy_balanced: float
    energy_corrected: float


def mean_stress_ratio(rest, triangles, target, material: LinearElastic, formulation="ans") -> float:
    """|sum_q sigma_q dV_q| / sum_q |sigma_q| dV_q of the residual stress of ``rest`` [-].

    0 for a self-equilibrated stress (a free sheet at its force equilibrium);
    see :class:`SelfEquilibrium`.
    """
    from .embedding import residual_stress, rest_geometry
    rg = rest_geometry(rest, triangles, formulation)
    S = residual_stress(rg, target, material, formulation)
    dV = rg.geom.dV
    return float(np.abs(np.einsum("eqij,eq->ij", S, dV)).max()
                 / np.einsum("eq,eq->", np.linalg.norm(S, axis=(-1, -2)), dV))


def self_equilibrated_bump(amplitude: float = 0.03, *, n: int = 8, thickness: float = 0.05,
                           curvature: float = 0.0) -> SelfEquilibrium:
    """A free irregular 1 x 1 sheet [m] grown by a Gaussian bump of isotropic in-plane growth.

    The growth amplitude * exp(-r^2 / 0.1) is incompatible, so the sheet keeps
    a residual stress; free of loads, that stress is self-equilibrated and its
    volume integral vanishes (module docstring).  ``n`` squares a side
    (perturbed by 0.03 of the side), E = 1e5 Pa, nu = 0.3; ``curvature``
    [1/m] bends the sheet into z = curvature (x^2 - y^2 / 2) first.
    """
    from .embedding import (EmbeddingSolver, add_growth, initial_target, residual_energy,
                            rest_geometry)
    p, t = meshes.rectangle(n, n, 1.0, 1.0, pattern="alternate")
    p = meshes.perturb(p, t, 0.03, seed=4)
    p = np.c_[p[:, :2], curvature * (p[:, 0] ** 2 - 0.5 * p[:, 1] ** 2)]
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(1e5, 0.3, density=100.0)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    c = p[t].mean(axis=1)
    g = amplitude * np.exp(-(c[:, 0] ** 2 + c[:, 1] ** 2) / 0.1)
    increment = np.zeros(rg.G.shape)
    increment[..., 0, 0] = increment[..., 1, 1] = g[:, None]
    target = add_growth(rg, initial_target(rg), increment)
    es = EmbeddingSolver(t, len(p), mat)   # one topology cache; only step() counts corrections
    balanced, residuals = es.force_equilibrium(rest, target, tolerance=1e-11)
    corrected, _, _ = es.step(rest, np.zeros_like(rest), target, 0.01, iterations=20, tolerance=0.0)
    return SelfEquilibrium(
        mean_stress_ratio(rest, t, target, mat), mean_stress_ratio(balanced, t, target, mat),
        mean_stress_ratio(corrected, t, target, mat), len(residuals) - 1, es.corrections,
        residual_energy(rest_geometry(balanced, t), target, mat),
        residual_energy(rest_geometry(corrected, t), target, mat))


def _grow_held_source(p, t, source, total_growth, *, thickness, E, nu, steps, corrections,
                      imperfection, every, pinned=None, formulation="ans", name="scene"):
    """Grow a flat sheet whose ``source`` nodes hold the morphogen at 1 and absorb it.

    One isotropic stretch species without diffusion, absorbing 1e-3 per step of 0.01 s,
    with the gain that brings the source nodes' growth to ``total_growth`` in ``steps``
    steps; ``corrections`` quasi-static corrections per step; a random imperfection of
    ``imperfection`` [length].  Returns the mean growth of the source nodes (k,) and the
    mid-surfaces (k, n, 3) every ``every`` steps, and the wall time [s].
    """
    import time

    from .buckling import AbsorbedGrowth
    from .growth import Species
    from .scene import MorphogenSource, Scene, SceneConfig
    absorption = 1e-3                      # the Species default, per 0.01 s
    scene = Scene(Shell.from_surface(p, t, thickness), LinearElastic(E, nu, density=100.0),
                  [Species("g", 0.0, growth="ISO", absorption=absorption,
                           gain=total_growth / (steps * absorption))],
                  sources=[MorphogenSource(source, {"g": 1.0})], pinned=pinned,
                  imperfection=imperfection, seed=0,
                  config=SceneConfig(dt=0.01, end_time=steps * 0.01, equilibrium_iterations=corrections,
                                     formulation=formulation), name=name)
    record = AbsorbedGrowth(scene)
    growth, shapes = [], []
    t0 = time.perf_counter()
    for k in range(1, steps + 1):
        scene.step()
        record(scene)
        if k % every == 0:
            growth.append(float(record.growth[-1][source].mean()))
            shapes.append(0.5 * (scene.state.rest[0] + scene.state.rest[1]))
    return np.array(growth), np.array(shapes), time.perf_counter() - t0


@dataclass
class StripBuckling:
    """Post-buckling path of a clamped strip, sampled during the run.

    growth : (k,) growth strain over the Euler strain, g / g_c [-].
    amplitude : (k,) peak deflection of the mid-surface over the thickness, A / t [-].
    exact : (k,) von Karman's amplitude (2 L / pi) sqrt(g - g_c) / t (0 below g_c) [-].
    wall : seconds for the run.
    """

    growth: np.ndarray
    amplitude: np.ndarray
    exact: np.ndarray
    wall: float


def clamped_strip_buckling(n_length: int = 40, *, thickness: float = 0.01, corrections: int = 2,
                           overshoot: float = 4.0, steps: int = 400, every: int = 40,
                           imperfection: float = 1e-4, formulation: str = "ans") -> StripBuckling:
    """Grow a 1 x 0.05 strip, clamped and immovable at both ends, past its Euler strain.

    The whole scene pipeline (:class:`skfgrow.scene.Scene`): a morphogen held
    at 1 on every node, one isotropic stretch species whose gain brings the
    growth to ``overshoot * g_c`` in ``steps`` steps of 0.01 s, both end rows
    pinned (front and back nodes: clamped), ``nu = 0`` (so that the plate strip
    is exactly the beam of the analytic solution), E = 1e5, a random
    imperfection of ``imperfection * thickness``.  ``corrections``: quasi-static
    corrections per step (``SceneConfig.equilibrium_iterations``; 0 = the
    thesis's single damped step).  Sampled every ``every`` steps.
    """
    length, width = 1.0, 0.05
    p, t = meshes.rectangle(n_length, 2, length, width, pattern="alternate")
    ends = np.abs(np.abs(p[:, 0]) - length / 2) < 1e-9
    g_c = np.pi**2 * thickness**2 / (3.0 * length**2)
    growth, shapes, wall = _grow_held_source(
        p, t, np.ones(len(p), bool), overshoot * g_c, thickness=thickness, E=1e5, nu=0.0,
        steps=steps, corrections=corrections, imperfection=imperfection * thickness, every=every,
        pinned=ends, formulation=formulation, name="clamped strip")
    growth = growth / g_c
    amplitude = np.abs(shapes[:, :, 2]).max(axis=1) / thickness
    exact = 2.0 * length / np.pi * np.sqrt(np.maximum(growth - 1.0, 0.0) * g_c) / thickness
    return StripBuckling(growth=growth, amplitude=amplitude, exact=exact, wall=wall)


def fvk_path_through_onset(points, triangles, growth, loads, onset, *, unstable_modes=False, **kw):
    """The FvK plate (:func:`skfgrow.fvk.fvk_growth_path`, keywords ``kw``) at ``loads``.

    loads : (k,) increasing load factors [-]; onset : the linear onset's load factor [-].
    The plate is followed through the union of ``loads`` and steps of 0.1 ``onset``
    (larger steps cross the bifurcation and are halved by fvk_growth_path until they
    land on the buckled branch) and returned at ``loads`` only, with the unstable
    directions, if asked for, computed there only.  Returns ``(FvkPath, seconds)``.
    """
    import time

    from .fvk import fvk_growth_path
    loads = np.asarray(loads, float)
    grid = np.union1d(loads, onset * np.arange(0.1, loads[-1] / onset, 0.1))
    t0 = time.perf_counter()
    path = fvk_growth_path(points, triangles, growth, grid,
                           unstable_modes=loads if unstable_modes else False, **kw)
    return path.select(np.searchsorted(grid, loads)), time.perf_counter() - t0


@dataclass
class FreeSheetBuckling:
    """A free thin sheet grown past its onset, by the solid-shell and by the FvK plate.

    points, triangles : the flat template, (n, 3) and (m, 3).
    growth : (n,) the growth profile of the source (1 on its nodes, 0
        elsewhere) [-]: the growth is ``loads[i] * onset * growth``.
    onset : growth at the onset (the linear FvK oracle's) [-].
    loads : (k,) sampled growth of the source nodes over ``onset`` [-].
    shell : (k, n, 3) solid-shell mid-surfaces at those samples [length].
    fvk : :class:`skfgrow.fvk.FvkPath` at the same growths.
    wall_shell, wall_fvk : seconds.
    """

    points: np.ndarray
    triangles: np.ndarray
    growth: np.ndarray
    onset: float
    loads: np.ndarray
    shell: np.ndarray
    fvk: object
    wall_shell: float
    wall_fvk: float


def free_sheet_buckling(layout: str = "disk", n: int = 20, *, thickness: float = 0.01,
                        E: float = 1e5, nu: float = 0.33, steps: int = 400, overshoot: float = 4.0,
                        corrections: int = 2, samples: int = 10,
                        unstable_modes: bool = False) -> FreeSheetBuckling:
    """Grow a free flat sheet on the bulge's disk or the arc ridge's band past its onset.

    ``layout``: ``"disk"`` (1 x 1, source r < 0.2) or ``"band"`` (1 x 4, source
    |y| < 0.1); ``n`` squares per unit length.  The source nodes hold the
    morphogen at 1 and absorb it; there is no diffusion, so the growth keeps
    its profile (1 on the source nodes, 0 elsewhere, linear in each triangle)
    and only its size grows, to ``overshoot`` times the onset in ``steps``
    steps of 0.01 s.  The solid-shell scene takes ``corrections`` quasi-static
    corrections per step (random imperfection 1e-4 t); the FvK plate
    (:func:`skfgrow.fvk.fvk_growth_path`, imperfection 0.01 t in its first
    mode) is followed through the growths the scene reached; with
    ``unstable_modes`` it also reports the direction in which each unstable
    equilibrium of the plate could leave its branch (``FvkPath.unstable_modes``).
    """
    from .buckling import growth_buckling
    if layout == "disk":
        p, t = meshes.rectangle(n, n, 1.0, 1.0, pattern="alternate")
        source = np.linalg.norm(p[:, :2], axis=1) < 0.2 + 1e-9
    elif layout == "band":
        p, t = meshes.rectangle(n, 4 * n, 1.0, 4.0, pattern="alternate")
        source = np.abs(p[:, 1]) < 0.1 + 1e-9
    else:
        raise ValueError(f"free_sheet_buckling: layout must be 'disk' or 'band', got {layout!r}")
    growth = source.astype(float)
    onset = float(growth_buckling(p, t, growth, thickness=thickness, E=E, nu=nu, n_modes=1).factors[0])
    loads, shapes, wall_shell = _grow_held_source(
        p, t, source, overshoot * onset, thickness=thickness, E=E, nu=nu, steps=steps,
        corrections=corrections, imperfection=1e-4 * thickness, every=max(1, steps // samples),
        name=f"free sheet, {layout}")
    path, wall_fvk = fvk_path_through_onset(p, t, growth, loads, onset, thickness=thickness, E=E,
                                            nu=nu, imperfection=0.01 * thickness,
                                            unstable_modes=unstable_modes)
    return FreeSheetBuckling(points=p, triangles=t, growth=growth, onset=onset, loads=loads / onset,
                             shell=shapes, fvk=path, wall_shell=wall_shell, wall_fvk=wall_fvk)


#: the held half-plane of :func:`held_half_plane_scene`: the bulge's diffusion
#: (1e-3 m^2/s) held at 1 for 1 s, absorption 0.01 per step of 0.01 s; strip
#: [-0.1, 0.3] x [0, 0.05] m, held where x <= 0
HALF_PLANE = dict(diffusion=1e-3, concentration=1.0, absorption=0.01, dt=0.01, end_time=1.0,
                  width=0.05, held_length=0.1, free_length=0.3)


def held_half_plane_dose(diffusion=1e-3, concentration=1.0, absorption=0.01, dt=0.01, end_time=1.0,
                         width=0.05, held_length=0.1, **_) -> float:
    """Dose (concentration x area) a strip has absorbed at ``end_time`` [s] when its
    part x <= 0 (``held_length`` x ``width`` [m]) is held at ``concentration`` from
    t = 0 and its part x > 0 is long enough to be semi-infinite (Danckwerts).

    ``absorption`` is the fraction absorbed per step of ``dt`` (the scene's
    rule): a held vertex absorbs ``absorption * c`` every step, so the held part
    contributes that exactly over ``round(end_time / dt)`` steps; the free part
    uses the continuous rate ``k = -ln(1 - absorption) / dt``.
    """
    from scipy.integrate import quad
    from scipy.special import erf
    D, c, T = float(diffusion), float(concentration), float(end_time)
    k = -np.log1p(-absorption) / dt

    def integrand(sigma):            # s = sigma^2 removes the flux's 1/sqrt(s): F ds = (F sigma) 2 dsigma
        s = sigma * sigma
        f_sigma = c * np.sqrt(D * k) * (erf(np.sqrt(k * s)) * sigma + np.exp(-k * s) / np.sqrt(np.pi * k))
        return 2.0 * f_sigma * (1.0 - np.exp(-k * (T - s)))
    free = quad(integrand, 0.0, np.sqrt(T), epsabs=1e-15, limit=200)[0]
    return absorption * round(T / dt) * c * held_length * width + width * free


def produced_dose(rate, area, absorption, dt, n_steps, window_steps) -> float:
    """Dose (concentration x area) absorbed after ``n_steps`` steps of ``dt`` [s]
    from a production source of ``area`` [m^2] releasing ``rate``
    [concentration / s] in its first ``window_steps`` steps, with the fraction
    ``absorption`` absorbed after every step (:func:`skfgrow.growth.absorb`).

    Exact for any mesh and diffusion coefficient: the Laplacian's columns sum
    to zero, so the total ``M`` only grows by ``dt rate area`` per producing
    step, and each step absorbs ``absorption M``:
    ``M_k^- = M_{k-1} + dt rate area``, ``dose += absorption M_k^-``,
    ``M_k = (1 - absorption) M_k^-``.
    """
    total = dose = 0.0
    for k in range(int(n_steps)):
        if k < int(window_steps):
            total += float(dt) * float(rate) * float(area)
        dose += absorption * total
        total -= absorption * total
    return dose


def held_half_plane_scene(nx: int, window=(0.0, np.inf), *, gain=1.0, refinement=0, **parameters):
    """The :data:`HALF_PLANE` strip as a scene on ``nx`` squares along it (``nx // 8``
    across), alternate diagonals, x = 0 a grid line on every mesh (``nx`` a multiple
    of 4), one ISO stretch species ``"g"`` (growth per absorbed unit ``gain``) held
    during ``window`` [s], its diffusion refined ``refinement`` times
    (``SceneConfig.diffusion_refinement``)."""
    from .growth import Species
    from .scene import MorphogenSource, Scene, SceneConfig
    h = dict(HALF_PLANE, **parameters)
    p, t = meshes.rectangle(nx, max(1, nx // 8), h["held_length"] + h["free_length"], h["width"],
                            pattern="alternate", center=False)
    p[:, 0] -= h["held_length"]
    return Scene(Shell.from_surface(p, t, 0.01), LinearElastic(1e5, 0.3),
                 [Species("g", h["diffusion"], growth="ISO", subtype="stretch", absorption=h["absorption"],
                          gain=gain)],
                 sources=[MorphogenSource(p[:, 0] <= 1e-12, {"g": h["concentration"]}, *window)],
                 config=SceneConfig(dt=h["dt"], end_time=h["end_time"], diffusion_refinement=refinement),
                 name="held half-plane")


def refined_field_through_remesh(linear=None) -> dict:
    """The refined diffusion's field carried through one remesh
    (``Scene._remesh_fine``): the bulge on 8 squares, its diffusion refined
    once, grown 6 steps, then remeshed to edge lengths in [0.04, 0.1].

    ``linear``: optional ``f(template points (n, 3)) -> (n, 1)`` put in the
    refined field just before the remesh (a field linear in the template
    coordinates must come out exact).  Returns ``{"scene", "before", "after"}``:
    the remeshed scene and the amount ``sum A_f u_f`` over the refined rest
    surface before and after, plus ``"low", "high"``: the field's extremes before.
    """
    from dataclasses import replace
    from .demos import basic_shape
    from .diffusion import lumped_mass
    from .remesh import RemeshConfig
    scene = basic_shape("centre", n=8, end_time=0.3, diffusion_refinement=1)
    for _ in range(6):
        scene.step()
    scene.config = replace(scene.config, remesh=RemeshConfig(size_min=0.04, size_max=0.1),
                           remesh_interval=0.03)
    if linear is not None:
        scene.state.morphogen_fine = linear(scene._refined[0] @ scene.origin)

    def amount():
        P, fine = scene._refined
        return float(lumped_mass(P @ scene.state.rest[0], fine) @ scene.state.morphogen_fine[:, 0])
    before, low, high = amount(), scene.state.morphogen_fine.min(), scene.state.morphogen_fine.max()
    scene._remesh()
    return {"scene": scene, "before": before, "after": amount(), "low": float(low), "high": float(high)}
