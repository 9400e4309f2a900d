"""Morphogen species and the growth tensor (thesis section 3.5).

A morphogen *species* diffuses over the front surface (:mod:`skfgrow.diffusion`);
every step each node converts a fixed fraction of it into growth
(:func:`absorb`).  The absorbed amount, times the species' gain, is a strain
[-] that is interpolated to the 9 integration points with the in-plane shape
functions (the thesis's extrapolation matrix M), laid on the tensor of the
species' growth direction and distributed through the thickness by its
subtype (:func:`plastic_increment`).  The directions come from a polarity
field projected onto each element (:func:`growth_frames`).

Frames and components
---------------------
Everything per element is expressed in the element frame of
``docs/conventions.md``: for rest mid-surface vertices ``M0, M1, M2``,
``t1 = unit(M1 - M0)``, ``n = unit((M1 - M0) x (M2 - M0))``, ``t2 = n x t1``.
A growth frame is then ``[d_PAR, d_PER, d_NOR]`` in those components, with
``d_NOR = (0, 0, 1)`` and ``d_PER = d_NOR x d_PAR``.

Differences from the thesis, on purpose
---------------------------------------
* The thesis rotates a 3x3 "element growth tensor" (``E' = Z E Z^T``) and
  keeps only diagonal entries as the plastic strain, dropping the shear
  terms that growth along a direction oblique to the strain axes needs.
  Here each direction contributes the full tensor ``d (x) d`` in the
  element frame, so PAR growth is exactly uniaxial along d_PAR.
* The thesis code uses the polarity unprojected, so the frame degenerates
  where it is parallel to the normal; here it is projected and a
  deterministic fallback is used (see :func:`growth_frames`).
* The bend subtype defaults to the code's antisymmetric profile, not the
  text's back-layer-only profile (see :func:`thickness_profile`).

Sign of curvature
-----------------
``z = zeta h / 2`` is the through-thickness coordinate, positive towards the
front (the normal side).  The curvature implied by a plastic strain profile
is its through-thickness gradient, ``kappa = (12 / h^3) int eps z dz``, i.e.
the stress-free state has fibre strain ``eps(z) = eps_mid + kappa z``.
Geometrically ``kappa = t . dn/ds``: **positive when the front is convex**
(the normal fans out, like the outward normal of a sphere: the sheet bends
towards the back).  A bend species with positive growth (+g on the back,
-g on the front) therefore gives ``kappa < 0``: the sheet bends towards its
front, which is the thesis's "upward bending".
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .checks import is_count, is_real
from .shell.quadrature import ShellQuadrature, shell_quadrature
from .shell.metric import element_frame

__all__ = ["Species", "GROWTH_TYPES", "SUBTYPES", "BEND_PROFILES",
           "absorb", "growth_frames", "thickness_profile", "plastic_increment",
           "bend_curvature", "finite_bend_curvature"]

#: Growth directions: PAR, PER (in-plane), NOR (thickness), ISO = PAR + PER.
GROWTH_TYPES = ("PAR", "PER", "NOR", "ISO")
#: How growth is distributed through the thickness.
SUBTYPES = ("stretch", "bend")
#: Through-thickness profiles of the bend subtype.
BEND_PROFILES = ("antisymmetric", "back")

#: Default polarity (the thesis code's global y axis).
DEFAULT_POLARITY = (0.0, 1.0, 0.0)


def _finite_number(value, name, cls):
    if not is_real(value):
        raise ValueError(f"{cls}: {name} must be a real number, got {value!r}")
    if not np.isfinite(value):
        raise ValueError(f"{cls}: {name} must be finite, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Species:
    """One morphogen species.

    Attributes
    ----------
    name : str
        Non-empty label (used in output files); unique within a simulation.
    diffusion : float
        Diffusion coefficient D >= 0 [length^2 / time] on the front surface.
    growth : str
        Growth direction: ``"PAR"`` (along the polarity d_PAR), ``"PER"``
        (in-plane, perpendicular to it), ``"NOR"`` (thickness direction) or
        ``"ISO"`` = PAR + PER, in-plane isotropic (it never includes NOR).
        Default ``"ISO"``: the thesis code's demos convert each unit of their
        single morphogen into equal PAR and PER growth.  NOR is off unless a
        species asks for it by name (thesis: thickness growth is disabled for
        solid shells unless the thickness must grow).
    subtype : str
        ``"stretch"`` (same growth at all thickness levels) or ``"bend"``
        (a through-thickness gradient, see :func:`thickness_profile`).  A bend
        species must have an in-plane growth type: a thickness strain that
        varies through the thickness does not bend the sheet.
    absorption : float
        Fraction in [0, 1] of the node's morphogen converted into growth per
        step [-]. Default 0.001, the thesis code's value (with its 0.01 s step).
        It is a fraction per step of 0.01 s: a :class:`skfgrow.scene.Scene`
        converts it to its own ``dt`` as ``1 - (1 - a)**(dt / 0.01)``
        (``Scene.step_species``), so the same value means the same rate at any
        step; called directly, :func:`absorb` takes it per call as given.
    gain : float
        Plastic strain per unit of absorbed morphogen [-/concentration];
        default 1 (the thesis).  Negative values shrink.
    """

    name: str
    diffusion: float
    growth: str = "ISO"
    subtype: str = "stretch"
    absorption: float = 0.001
    gain: float = 1.0

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"Species: name must be a non-empty string, got {self.name!r}")
        cls = f"Species {self.name!r}"
        d = _finite_number(self.diffusion, "diffusion", cls)
        if d < 0:
            raise ValueError(f"{cls}: diffusion must be >= 0, got {self.diffusion!r}")
        if self.growth not in GROWTH_TYPES:
            raise ValueError(f"{cls}: growth must be one of {GROWTH_TYPES}, got {self.growth!r}")
        if self.subtype not in SUBTYPES:
            raise ValueError(f"{cls}: subtype must be one of {SUBTYPES}, got {self.subtype!r}")
        if self.subtype == "bend" and self.growth == "NOR":
            raise ValueError(f"{cls}: growth 'NOR' cannot have subtype 'bend' "
                             "(a through-thickness gradient of thickness strain does not bend)")
        a = _finite_number(self.absorption, "absorption", cls)
        if not 0.0 <= a <= 1.0:
            raise ValueError(f"{cls}: absorption must lie in [0, 1], got {self.absorption!r}")
        g = _finite_number(self.gain, "gain", cls)
        # Store plain floats so that equality and hashing do not depend on the input type.
        object.__setattr__(self, "diffusion", d)
        object.__setattr__(self, "absorption", a)
        object.__setattr__(self, "gain", g)


def _check_species(species) -> tuple[Species, ...]:
    species = tuple(species)
    for i, s in enumerate(species):
        if not isinstance(s, Species):
            raise ValueError(f"species[{i}] must be a Species, got {type(s).__name__}")
    names = [s.name for s in species]
    for i, nm in enumerate(names):
        if nm in names[:i]:
            raise ValueError(f"species[{i}]: duplicate name {nm!r}")
    return species


def _check_field(u, species, name):
    u = np.asarray(u, dtype=float)
    if u.ndim != 2 or u.shape[1] != len(species):
        raise ValueError(f"{name} must have shape (n, {len(species)}) (one column per species), "
                         f"got {u.shape}")
    bad = ~np.isfinite(u)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ValueError(f"{name} has a non-finite value at node {i}, species {j}")
    return u


# --------------------------------------------------------------------------
# absorption
# --------------------------------------------------------------------------

def absorb(u, species: Sequence[Species]):
    """Convert a fraction of each node's morphogen into growth (one step).

    Parameters
    ----------
    u : (n, k) concentrations, one column per species.
    species : k :class:`Species`; column j uses ``species[j].absorption``.

    Returns
    -------
    u_new : (n, k) remaining concentrations, ``(1 - a) u``.
    absorbed : (n, k) converted amounts, ``a u``.

    ``u_new + absorbed == u`` holds exactly in floating point: ``u_new`` is
    rounded once and ``absorbed`` is then ``u - u_new``, a subtraction that is
    exact by Sterbenz's lemma (either ``u_new`` or ``a u`` lies within a factor
    2 of ``u``), so the sum rounds back to ``u``.  Morphogen is neither lost
    nor created by the conversion.

    Negative concentrations are converted like positive ones (the absorbed
    amount follows the sign), so a node held at a negative value shrinks
    instead of growing (the thesis's way to shrink).  The thesis code converts
    only where the concentration is positive; a diffusion step that clamps
    negatives to zero reproduces that.
    """
    species = _check_species(species)
    u = _check_field(u, species, "u")
    a = np.array([s.absorption for s in species], dtype=float)
    u_new = u - a * u
    absorbed = u - u_new
    return u_new, absorbed


# --------------------------------------------------------------------------
# growth frames
# --------------------------------------------------------------------------

def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _check_M(M):
    M = np.asarray(M, dtype=float)
    if M.ndim != 3 or M.shape[1:] != (3, 3):
        raise ValueError(f"M must have shape (m, 3, 3) (element, vertex, xyz), got {M.shape}")
    if not np.isfinite(M).all():
        e = np.nonzero(~np.isfinite(M).all(axis=(1, 2)))[0][0]
        raise ValueError(f"M has a non-finite coordinate in element {e}")
    return M


def _polarity_field(M, polarity):
    m = M.shape[0]
    if callable(polarity):
        p = np.asarray(polarity(M.mean(axis=1)), dtype=float)
        what = "polarity(centroids)"
        if p.shape != (m, 3):
            raise ValueError(f"{what} must return shape ({m}, 3), got {p.shape}")
    else:
        p = np.asarray(polarity, dtype=float)
        what = "polarity"
        if p.shape == (3,):
            if not np.isfinite(p).all() or not np.linalg.norm(p) > 0:
                raise ValueError(f"polarity must be a finite non-zero 3-vector, got {p.tolist()}")
            p = np.broadcast_to(p, (m, 3))
        elif p.shape != (m, 3):
            raise ValueError(f"polarity must be a 3-vector, an (m, 3) = ({m}, 3) array or a "
                             f"callable, got shape {p.shape}")
    bad = ~np.isfinite(p).all(axis=1)
    if bad.any():
        raise ValueError(f"{what} is non-finite at element {np.nonzero(bad)[0][0]}")
    return p


def growth_frames(M, polarity=DEFAULT_POLARITY, *, tol: float = 1e-6):
    """Growth frames ``[d_PAR, d_PER, d_NOR]`` per element, in element-frame components.

    Parameters
    ----------
    M : (m, 3, 3) rest mid-surface vertex positions [length].
    polarity : global 3-vector (default the thesis's (0, 1, 0)), an (m, 3)
        array (one vector per element), or a callable
        ``polarity(centroids (m, 3)) -> (m, 3)``.  Only its direction matters.
    tol : relative length below which the in-plane projection of the
        polarity counts as degenerate [-].

    Returns
    -------
    (m, 3, 3) rows d_PAR, d_PER, d_NOR on the element frame (t1, t2, n):
    ``d_PAR`` is the normalised projection of the polarity onto the element
    plane, ``d_NOR = (0, 0, 1)``, ``d_PER = d_NOR x d_PAR``.

    Where the projection is shorter than ``tol |p|`` (polarity parallel to the
    normal, e.g. at the poles of a sphere with polarity along its axis, or a
    zero per-element vector), d_PAR is the projection of the global x axis
    instead, or of the global z axis where the normal lies within 30 degrees
    of x (there the z projection has length > 0.86, so the fallback is always
    well conditioned).  No tangent field on a sphere is continuous everywhere,
    so some discontinuity at such points is unavoidable; this one is
    deterministic and never NaN.
    """
    M = _check_M(M)
    if not (np.isfinite(tol) and 0 < tol < 1):
        raise ValueError(f"tol must lie in (0, 1), got {tol!r}")
    frame = element_frame(M)                                   # (m, 3, 3)
    p = _polarity_field(M, polarity)
    c = np.einsum("eij,ej->ei", frame, p)[:, :2]               # in-plane components
    length = np.linalg.norm(c, axis=1)
    degenerate = ~(length > tol * np.linalg.norm(p, axis=1))
    if degenerate.any():
        fx = frame[degenerate, :2, 0]                          # components of global x
        fz = frame[degenerate, :2, 2]                          # components of global z
        use_x = np.linalg.norm(fx, axis=1) >= 0.5
        c[degenerate] = np.where(use_x[:, None], fx, fz)
        length = np.linalg.norm(c, axis=1)
    d = c / length[:, None]
    Z = np.zeros(M.shape)
    Z[:, 0, :2] = d
    Z[:, 1, 0], Z[:, 1, 1] = -d[:, 1], d[:, 0]                 # (0, 0, 1) x d_PAR
    Z[:, 2, 2] = 1.0
    return Z


# --------------------------------------------------------------------------
# growth tensor at the integration points
# --------------------------------------------------------------------------

def _get_rule(rule) -> ShellQuadrature:
    if rule is None:
        return shell_quadrature()
    if isinstance(rule, str):
        return shell_quadrature(rule)
    if not isinstance(rule, ShellQuadrature):
        raise ValueError(f"rule must be a ShellQuadrature, 'gauss', 'thesis' or None, got {rule!r}")
    return rule


def thickness_profile(subtype: str, bend_profile: str = "antisymmetric", rule=None):
    """Through-thickness multiplier of a species' growth at the 9 points, (9,).

    ``"stretch"``: 1 at every level.  ``"bend"``:

    * ``"antisymmetric"`` (default; the thesis *code*): +1 on the back level,
      0 mid, -1 front.  Its Gauss-weighted mean through the thickness is zero,
      so it is a pure bending with no mid-plane growth, and on the Gauss rule
      it is exactly the linear profile ``-zeta / sqrt(3/5)``.  Stretch and bend
      species then stay independent controls (area vs. curvature).
    * ``"back"`` (the thesis *text*): 1 on the back level only.  It is half
      the antisymmetric profile plus the symmetric (1/2, 0, 1/2), whose mean
      is a mid-plane growth of 5/18 g (see :func:`bend_curvature`): it gives
      half the curvature and also enlarges the sheet, so bending and area
      growth can no longer be set independently.

    Parameters
    ----------
    subtype : ``"stretch"`` or ``"bend"``.
    bend_profile : ``"antisymmetric"`` or ``"back"`` (used for ``"bend"``).
    rule : :class:`ShellQuadrature` (levels come from ``rule.level``), a rule
        name, or None for the Gauss rule.
    """
    rule = _get_rule(rule)
    if bend_profile not in BEND_PROFILES:
        raise ValueError(f"bend_profile must be one of {BEND_PROFILES}, got {bend_profile!r}")
    if subtype == "stretch":
        per_level = np.ones(3)
    elif subtype == "bend":
        per_level = (np.array([1.0, 0.0, -1.0]) if bend_profile == "antisymmetric"
                     else np.array([1.0, 0.0, 0.0]))
    else:
        raise ValueError(f"subtype must be one of {SUBTYPES}, got {subtype!r}")
    return per_level[rule.level]


def _check_triangles(triangles, n):
    t = np.asarray(triangles)
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError(f"triangles must have shape (m, 3), got {t.shape}")
    if t.size and not np.issubdtype(t.dtype, np.integer):
        raise ValueError(f"triangles must be integers, got dtype {t.dtype}")
    bad = (t < 0) | (t >= n)
    if bad.any():
        e = np.nonzero(bad.any(axis=1))[0][0]
        raise ValueError(f"triangles[{e}] = {t[e].tolist()} refers to a node outside 0..{n - 1}")
    return t


def _check_frames(frames, m):
    Z = np.asarray(frames, dtype=float)
    if Z.shape != (m, 3, 3):
        raise ValueError(f"frames must have shape (m, 3, 3) = ({m}, 3, 3), got {Z.shape}")
    err = np.abs(Z @ np.swapaxes(Z, 1, 2) - np.eye(3)).max(axis=(1, 2), initial=0.0)
    err = np.maximum(err, np.abs(Z[:, 2] - [0.0, 0.0, 1.0]).max(axis=1, initial=0.0))
    bad = ~(err <= 1e-8)
    if bad.any():
        e = np.nonzero(bad)[0][0]
        raise ValueError(f"frames[{e}] is not an orthonormal growth frame with d_NOR = (0, 0, 1) "
                         "in element components (use growth_frames)")
    return Z


def _direction_tensors(species, Z):
    """(m, k, 3, 3) growth-direction tensor of each species in each element."""
    par = Z[:, 0, :, None] * Z[:, 0, None, :]
    per = Z[:, 1, :, None] * Z[:, 1, None, :]
    nor = Z[:, 2, :, None] * Z[:, 2, None, :]
    # I - n n is exactly diag(1, 1, 0) in element components (no round-off of PAR + PER).
    table = {"PAR": par, "PER": per, "NOR": nor, "ISO": np.eye(3) - nor}
    return np.stack([table[s.growth] for s in species], axis=1) if species else \
        np.zeros((Z.shape[0], 0, 3, 3))


def plastic_increment(absorbed, triangles, species: Sequence[Species], frames, *,
                      rule=None, bend_profile: str = "antisymmetric"):
    """Plastic-strain increment at the integration points from one step's absorbed morphogen.

    Parameters
    ----------
    absorbed : (n, k) absorbed morphogen per node and species (from :func:`absorb`).
    triangles : (m, 3) vertex indices of the elements.
    species : k :class:`Species` (growth type, subtype, gain).
    frames : (m, 3, 3) growth frames from :func:`growth_frames` (element components).
    rule : :class:`ShellQuadrature` (default the Gauss rule), or a rule name.
    bend_profile : through-thickness profile of bend species, ``"antisymmetric"``
        (default) or ``"back"``; see :func:`thickness_profile` for why.

    Returns
    -------
    (m, 9, 3, 3) symmetric strain [-] per element and point ``q = 3 level + inplane``,
    in the element frame (t1, t2, n)::

        eps[e, q] = sum_s gain_s * (sum_a N_a(xi_q) absorbed[tri[e, a], s])
                              * profile_s(level_q) * T_s[e]

    with ``T = d_PAR d_PAR`` (PAR), ``d_PER d_PER`` (PER), ``n n`` (NOR) or
    ``I - n n`` (ISO).  The nodal amounts are interpolated with the in-plane
    shape functions (the thesis's matrix M), so a field linear over the
    element is reproduced exactly at the points.
    """
    species = _check_species(species)
    rule = _get_rule(rule)
    A = _check_field(absorbed, species, "absorbed")
    t = _check_triangles(triangles, A.shape[0])
    Z = _check_frames(frames, t.shape[0])
    gain = np.array([s.gain for s in species], dtype=float)
    prof = np.stack([thickness_profile(s.subtype, bend_profile, rule) for s in species], axis=1) \
        if species else np.zeros((rule.zeta.size, 0))           # (9, k)
    g_nodes = (A * gain)[t]                                      # (m, 3 vertices, k)
    g_points = np.einsum("qa,eak->eqk", rule.N, g_nodes) * prof  # (m, 9, k)
    T = _direction_tensors(species, Z).reshape(t.shape[0], len(species), 9)
    return (g_points @ T).reshape(t.shape[0], rule.zeta.size, 3, 3)   # matmul: ~6x einsum


def _bend_levels(g, thickness, profile, rule, caller):
    """(g, h, W, zeta, profile) per level of a bend growth, checked: the rule's three levels,
    their weights normalised to 1, their zeta and the profile's multiplier there."""
    rule = _get_rule(rule)
    h = _finite_number(thickness, "thickness", caller)
    if not h > 0:
        raise ValueError(f"{caller}: thickness must be > 0, got {thickness!r}")
    g = np.asarray(g, dtype=float)
    if not np.isfinite(g).all():
        raise ValueError(f"{caller}: g must be finite")
    prof = thickness_profile("bend", profile, rule)
    W = np.bincount(rule.level, weights=rule.weight, minlength=3)
    zeta = np.array([rule.zeta[rule.level == lvl][0] for lvl in range(3)])
    per_level = np.array([prof[rule.level == lvl][0] for lvl in range(3)])
    return g, h, W / W.sum(), zeta, per_level


def bend_curvature(g, thickness, profile: str = "antisymmetric", rule=None):
    """Mid-plane strain and curvature implied by a bend growth amplitude, element quadrature.

    With ``z = zeta h / 2`` and the level weights of ``rule`` normalised to 1
    (5/18, 8/18, 5/18 for the Gauss rule)::

        eps_mid = (1/h)      int eps dz   = sum_l W_l eps_l
        kappa   = (12/h^3)   int eps z dz = (6/h) sum_l W_l zeta_l eps_l

    where ``eps_l = g * profile(level l)``.  These are the stress-free mid-plane
    strain and curvature of a free plate whose element integrates the plastic
    strain with this rule.  Sign: kappa > 0 means the front is convex (see the
    module docstring); for g > 0

    * ``"antisymmetric"``: eps_mid = 0, kappa = -(10/3) sqrt(3/5) g / h
      (= -2 sqrt(5/3) g / h, exactly the linear profile through +-g at the
      Gauss levels);
    * ``"back"``: eps_mid = (5/18) g, kappa = -(5/3) sqrt(3/5) g / h.

    Parameters
    ----------
    g : float or array, growth amplitude (absorbed morphogen x gain) [-].
    thickness : h > 0 [length].
    profile : ``"antisymmetric"`` or ``"back"``.
    rule : :class:`ShellQuadrature`, a rule name, or None (Gauss).

    Returns
    -------
    (eps_mid, kappa): same shape as ``g``; kappa in [1/length].
    """
    g, h, W, zeta, per_level = _bend_levels(g, thickness, profile, rule, "bend_curvature")
    eps_mid = g * np.dot(W, per_level)
    kappa = g * (6.0 / h) * np.dot(W, zeta * per_level)
    return eps_mid, kappa


def finite_bend_curvature(g, thickness, profile: str = "antisymmetric", rule=None, *,
                          steps: int | None = None, tolerance: float = 1e-13,
                          max_iterations: int = 50):
    """Mid-plane stretch and curvature of a bend growth accumulated multiplicatively.

    :func:`bend_curvature` is the small-growth limit.  Growth given step by
    step stretches the target at level l by ``exp(g * profile_l)``, not
    ``1 + g * profile_l``, and a wedge (linear through the thickness) cannot
    meet three such stretches: at level ``zeta_l`` its stretch along the bend
    is ``s_l = s0 (1 + c zeta_l)``.  This is the through-thickness column the
    element balances, in one direction (uniaxial, no Poisson coupling): the
    residual strain of each level in its own metric, ``e_l = (exp(2 g p_l) /
    s_l^2 - 1) / 2``, against the forces of the element (frozen frames and
    volume weights), ``sum_l W_l e_l ds_l/dq = 0`` for ``q = s0, c``, solved by
    Newton's method.  The curvature per unit rest length is ``2 c s0 / h``.

    Parameters
    ----------
    g, thickness, profile, rule : as for :func:`bend_curvature`.
    steps : None (default) for the limit of many small steps, the stretches
        ``exp(g p_l)``; or the number n >= 1 of equal increments the growth
        came in, each stretching the target by ``1 + g p_l / n``
        (:func:`skfgrow.embedding.add_growth` on a fixed rest geometry), so
        ``(1 + g p_l / n)^n``: the stretch squared is ``exp(2 g p_l)`` times
        ``exp(-(g p_l)^2 / n + ...)``: a mid-plane stretch about (g^2 / 2n)
        sum_l W_l p_l^2 shorter (5.65e-5 at g = 0.2, n = 200, antisymmetric
        profile) and, the levels shifting alike, a curvature only 3e-7 larger.
    tolerance, max_iterations : Newton's stopping rule on the largest update.

    Returns
    -------
    (s0, kappa): mid-plane stretch [-] and the turn of the normal per unit rest
    length [1/length], same shape as ``g``, same sign convention as
    :func:`bend_curvature`, to which kappa tends as g -> 0.  With the
    antisymmetric profile (s0 = 1 + O(g^2)) kappa differs from it by O(g^2):
    -0.055 % at g = 0.1, -0.26 % at g = 0.2257; with ``"back"``, whose
    mid-plane grows, the curvature over the current length, kappa / s0, does.
    """
    g, h, W, zeta, per_level = _bend_levels(g, thickness, profile, rule, "finite_bend_curvature")
    if steps is None:
        target = np.exp(2.0 * g[..., None] * per_level)       # stretch^2 of the target
    else:
        if not is_count(steps) or steps < 1:
            raise ValueError(f"finite_bend_curvature: steps must be None or an integer >= 1, "
                             f"got {steps!r}")
        target = (1.0 + g[..., None] * per_level / steps) ** (2 * int(steps))
    s0 = np.ones(g.shape)
    c = 0.5 * h * bend_curvature(g, h, profile, rule)[1]      # the linear answer
    for _ in range(int(max_iterations)):
        a = 1.0 + c[..., None] * zeta                           # ds_l / ds0
        b = s0[..., None] * zeta                                # ds_l / dc
        s = s0[..., None] * a
        e = 0.5 * (target / s**2 - 1.0)
        de = -target / s**3
        f1, f2 = (W * e * a).sum(-1), (W * e * b).sum(-1)
        j11, j22 = (W * de * a * a).sum(-1), (W * de * b * b).sum(-1)
        j12 = (W * (de * a * b + e * zeta)).sum(-1)
        det = j11 * j22 - j12**2
        d0, dc = (j22 * f1 - j12 * f2) / det, (j11 * f2 - j12 * f1) / det
        s0, c = s0 - d0, c - dc
        if max(np.abs(d0).max(initial=0.0), np.abs(dc).max(initial=0.0)) <= tolerance:
            return s0, 2.0 * c * s0 / h
    raise RuntimeError(f"finite_bend_curvature: Newton did not converge in {max_iterations} "
                       "iterations")
