"""Sparse assembly with a cached pattern, elimination of prescribed dofs and
direct solvers that reuse their symbolic analysis.

The solid-shell mesh changes its topology only when the remesher runs, so
everything that depends on the sparsity pattern alone is computed once:

- :class:`SparsePattern` holds the CSR structure of the assembled matrix and
  the map from every element-matrix entry to its slot in ``data``; assembling
  is then a single scatter-add, with no COO to CSR conversion per call.
- :class:`DirichletReduction` (built by :func:`reduce` or
  :meth:`SparsePattern.reduction`) holds the free-free and free-fixed
  sub-patterns, so eliminating prescribed dofs is a gather.
- :class:`LinearSolver` factors symmetric positive definite matrices and
  repeats only the numeric factorisation while the pattern is unchanged.

All matrices are assumed symmetric: CHOLMOD and PARDISO read one triangle
only and SuperLU is handed the transpose (a free view of a CSR matrix).

Backends (``LinearSolver(method=...)``):

- "cholmod": scikit-sparse, optional. On Debian 12:
  ``apt-get install -y libsuitesparse-dev libopenblas0-pthread`` then
  ``pip install "scikit-sparse<0.5"`` (0.5 does not build against
  SuiteSparse 5.12). Symbolic analysis reused; pivots checked.
- "cholmod-simplicial": the same library forced to its simplicial LDL^T
  factorisation, which does not go through BLAS: its bits do not depend on
  the thread count (the supernodal one's do), at up to 3.4 times the shell's
  solve time and 1.9 times the whole step in the scenes measured (the crater at 6k
  elements; the 34k-element ripple cascade 1.24 times, the 800-element bulge
  0.9: docs/benchmarks.md, "Bit-for-bit runs under any thread count",
  benchmarks/reproducible_solver.py).  Never
  chosen by "auto"; for runs that must repeat bit for bit under any thread
  setting (docs/method.md, "Reproducing a run bit for bit").
- "pardiso": pypardiso (MKL, ~0.9 GB), optional. Symbolic analysis reused;
  failures reported by PARDISO's error codes (no pivot access).
- "splu": SuperLU, symmetric mode; ordering reused (optionally after a
  reverse Cuthill-McKee pre-ordering, ``SolverOptions.preorder``); pivots
  checked; always available.
- "spsolve": plain scipy LU with partial pivoting; always available, no
  reuse, detects only exact singularity and non-finite solutions (it
  accepts indefinite matrices).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee

from .checks import is_real

__all__ = [
    "SolverError",
    "SparsePattern",
    "DirichletReduction",
    "reduce",
    "SolverOptions",
    "LinearSolver",
    "available_methods",
    "PREFERENCE",
    "METHODS",
    "THREAD_INDEPENDENT",
    "PREORDERS",
]

_I32_MAX = np.iinfo(np.int32).max

#: Backends tried by ``method="auto"``, fastest first by the per-step cost
#: (refactorisation with a reused analysis + one solve) at 60k-150k dofs,
#: measured by benchmarks/solvers.py (docs/benchmarks_solvers.md).
#: splu and spsolve (scipy) always work.
PREFERENCE = ("pardiso", "cholmod", "splu", "spsolve")

#: Every backend name: :data:`PREFERENCE` and those only chosen by name.
METHODS = PREFERENCE + ("cholmod-simplicial",)

#: Backends whose results are the same bits under any BLAS thread count
#: (tests/test_runner.py measures it on a case against "cholmod").
THREAD_INDEPENDENT = ("cholmod-simplicial",)

#: Pre-orderings splu can apply before SuperLU's own MMD ordering (SolverOptions.preorder).
PREORDERS = ("none", "rcm")


class SolverError(RuntimeError):
    """A factorisation failed or produced an unusable result.

    The message names the backend; the backend name is also in ``method``.
    """

    def __init__(self, method: str, message: str):
        super().__init__(f"{method}: {message}")
        self.method = method


def _index_dtype(max_value: int):
    """int32 where every value fits, else int64 (halves index memory)."""
    return np.int32 if max_value <= _I32_MAX else np.int64


def _readonly(a: np.ndarray) -> np.ndarray:
    # Pattern arrays are shared by every matrix built from the pattern:
    # in-place edits through one matrix would corrupt all others.
    a.flags.writeable = False
    return a


def _unique_inverse(keys: np.ndarray):
    """Sorted unique values of ``keys`` (int64) and the inverse map (int32/64).

    An argsort followed by a run-length flag is about twice as fast as
    ``np.unique(..., return_inverse=True)`` on 10^7 keys (measured). The
    result does not depend on how equal keys are ordered, so the default
    (introsort) kind serves: 2.6x faster than the stable radix/timsort on the
    786k node-pair keys of a 22k-element wedge mesh (measured).
    """
    order = np.argsort(keys)
    sorted_keys = keys[order]
    first = np.empty(sorted_keys.size, dtype=bool)
    first[:1] = True
    np.not_equal(sorted_keys[1:], sorted_keys[:-1], out=first[1:])
    unique = sorted_keys[first]
    dtype = _index_dtype(unique.size)
    rank = np.cumsum(first, dtype=dtype)
    rank -= 1
    inverse = np.empty(keys.size, dtype=dtype)
    inverse[order] = rank
    return unique, inverse


def _detect_block_size(element_dofs: np.ndarray, n_dofs: int) -> int:
    """Largest bs in (3, 2) such that the element dofs come in node blocks
    ``bs*node + (0..bs-1)``; 1 if none. Solid-shell dofs have bs = 3."""
    m, k = element_dofs.shape
    for bs in (3, 2):
        if k % bs or n_dofs % bs:
            continue
        blocks = element_dofs.reshape(m, k // bs, bs)
        base = blocks[:, :, :1]
        if np.all(base % bs == 0) and np.array_equal(blocks, base + np.arange(bs)):
            return bs
    return 1


def _element_pairs(nodes, n):
    """Sorted unique (row, col) pairs of the nodes of each element ``(m, k)``
    in ``[0, n)``, and the pair index of every element entry ``(m*k*k,)``."""
    keys = (nodes[:, :, None].astype(np.int64) * n + nodes[:, None, :]).reshape(-1)
    unique, inverse = _unique_inverse(keys)
    row = unique // n
    return row, unique - row * n, inverse


def _layered_node_blocks(nodes, nn):
    """Node blocks of a layered element graph from its vertex graph, or None.

    Solid-shell elements hold the same vertices in each of ``L`` layers:
    ``nodes[:, l*kv + i] == l*nv + nodes[:, i]`` with ``nv = nn / L``.  The
    node graph is then the vertex graph repeated L x L times, so the unique
    vertex pairs (``kv^2`` keys per element instead of ``(L kv)^2``) give the
    sorted blocks directly: row ``(la, v)`` lists ``(lb, w)`` for lb = 0..L-1,
    w over v's sorted neighbours.  Returns ``(brow, bcol, binv)`` exactly as
    the unique of all node pairs gives them.
    """
    m, kn = nodes.shape
    L = 2                                   # front and back
    if kn % L or nn % L:
        return None
    kv, nv = kn // L, nn // L
    base = nodes[:, :kv]
    if base.max() >= nv or not all(
            np.array_equal(nodes[:, l * kv:(l + 1) * kv], base + l * nv) for l in range(1, L)):
        return None
    vrow, vcol, vinv = _element_pairs(base, nv)
    deg = np.bincount(vrow, minlength=nv)
    vptr = np.zeros(nv + 1, dtype=np.int64)
    np.cumsum(deg, out=vptr[1:])
    # block start of node row (la, v): all rows before it hold L*deg blocks each
    row_start = np.zeros(nn + 1, dtype=np.int64)
    np.cumsum(np.tile(L * deg, L), out=row_start[1:])
    # block of vertex pair slot s (row v) in layers (la, lb)
    j = np.arange(vrow.size) - vptr[vrow]
    la = np.arange(L)[:, None, None]
    lb = np.arange(L)[None, :, None]
    p = row_start[la * nv + vrow] + lb * deg[vrow] + j                  # (L, L, pairs)
    nb = L * L * vrow.size
    brow = np.empty(nb, dtype=np.int64)
    bcol = np.empty(nb, dtype=np.int64)
    brow[p.ravel()] = np.broadcast_to(la * nv + vrow, p.shape).ravel()
    bcol[p.ravel()] = np.broadcast_to(lb * nv + vcol, p.shape).ravel()
    # element (na, nb) = ((la, i), (lb, j)) -> p[la, lb, vinv[e, i, j]]
    binv = p[:, :, vinv.reshape(m, kv, kv)]                           # (la, lb, m, i, j)
    binv = binv.transpose(2, 0, 3, 1, 4).reshape(-1)
    return brow, bcol, binv.astype(vinv.dtype)


class SparsePattern:
    """CSR structure of ``sum_e P_e^T Ke P_e`` and the scatter map into it.

    Parameters
    ----------
    element_dofs : (m, k) int
        Global dof of every local dof of every element (solid-shell: k = 18,
        ``dof = layer*3n + 3*node + comp``, see docs/conventions.md).
    n_dofs : int
        Number of global dofs; every row of the matrix, used or not.

    Attributes
    ----------
    indptr : (n_dofs + 1,) int32 or int64, read-only
    indices : (nnz,) int32 or int64, read-only, sorted within each row
    scatter : (m*k*k,) int32 or int64
        Slot in ``data`` of entry ``Ke[e, a, b]`` (flattened C order).
    block_size : int
        Node block size detected in ``element_dofs`` (3 for solid-shells);
        the pattern is then built from the node graph, 9x fewer keys.
    """

    def __init__(self, element_dofs, n_dofs: int):
        dofs = np.asarray(element_dofs)
        if dofs.ndim != 2 or dofs.shape[0] == 0 or dofs.shape[1] == 0:
            raise ValueError(f"element_dofs must be a non-empty (m, k) array, got shape {dofs.shape}")
        if not np.issubdtype(dofs.dtype, np.integer):
            raise ValueError(f"element_dofs must be integers, got dtype {dofs.dtype}")
        n_dofs = int(n_dofs)
        if n_dofs <= 0:
            raise ValueError(f"n_dofs must be positive, got {n_dofs}")
        bad = (dofs < 0) | (dofs >= n_dofs)
        if bad.any():
            e, a = np.argwhere(bad)[0]
            raise ValueError(
                f"element_dofs[{e}, {a}] = {dofs[e, a]} is outside [0, n_dofs={n_dofs})"
            )
        self.n_dofs = n_dofs
        self.element_dofs = _readonly(dofs.astype(_index_dtype(n_dofs)))
        self.block_size = _detect_block_size(self.element_dofs, n_dofs)
        if self.block_size > 1:
            self._build_blocked(self.block_size)
        else:
            self._build_scalar()
        _readonly(self.indptr)
        _readonly(self.indices)
        _readonly(self.scatter)
        self._reduction = None

    # -- construction -----------------------------------------------------
    def _build_scalar(self):
        d = self.element_dofs
        n = self.n_dofs
        keys = (d[:, :, None].astype(np.int64) * n + d[:, None, :]).reshape(-1)
        unique, self.scatter = _unique_inverse(keys)
        rows = unique // n
        dt = _index_dtype(max(n, unique.size))
        self.indices = (unique - rows * n).astype(dt)
        self.indptr = np.zeros(n + 1, dtype=dt)
        np.cumsum(np.bincount(rows, minlength=n), out=self.indptr[1:])

    def _build_blocked(self, bs: int):
        # Pattern of the node graph first (k/bs)^2 keys per element, then
        # every node block expands into bs x bs consecutive-column entries.
        m, k = self.element_dofs.shape
        kn = k // bs
        nn = self.n_dofs // bs
        nodes = self.element_dofs[:, ::bs] // bs
        layered = _layered_node_blocks(nodes, nn)
        if layered is not None:
            brow, bcol, binv = layered
        else:
            brow, bcol, binv = _element_pairs(nodes, nn)
        blocks_per_row = np.bincount(brow, minlength=nn)
        bptr = np.zeros(nn + 1, dtype=np.int64)
        np.cumsum(blocks_per_row, out=bptr[1:])
        nb = brow.size
        nnz = nb * bs * bs
        dt = _index_dtype(max(self.n_dofs, nnz))
        self.indptr = np.zeros(self.n_dofs + 1, dtype=dt)
        np.cumsum(np.repeat(bs * blocks_per_row, bs), out=self.indptr[1:])
        # slot of entry (block p, local row a, local col b)
        a = np.arange(bs)
        # Dof row bs*r + ca holds bs*blocks_per_row[r] entries, so block p's
        # entry (ca, cb) sits at base[p] + ca*row_len[p] + cb: an affine map
        # that is evaluated directly in the element's entry order (cheaper
        # than gathering a (nb, bs, bs) slot table and transposing).
        base = (self.indptr[:-1][bs * brow] + bs * (np.arange(nb) - bptr[brow])).astype(dt)
        row_len = (bs * blocks_per_row[brow]).astype(dt)
        # Columns in storage order (dof row, block of that row, component):
        # dof row bs*r + ca lists the blocks bptr[r] .. bptr[r+1]-1 in turn,
        # so the block of every (row, block) slot comes from contiguous
        # repeats, not from a random-access scatter (3x cheaper).
        counts = np.repeat(blocks_per_row, bs)
        first = np.zeros(counts.size, dtype=np.int64)
        np.cumsum(counts[:-1], out=first[1:])
        block = np.arange(nb * bs, dtype=np.int64) - np.repeat(first - np.repeat(bptr[:-1], bs), counts)
        self.indices = ((bs * bcol.astype(dt))[block][:, None] + a.astype(dt)).reshape(-1)
        # element entry (e, na*bs+ca, nb*bs+cb) -> base[p] + ca*row_len[p] + cb, p = binv[e, na, nb]
        binv = binv.reshape(m, kn, 1, kn, 1)
        rows = base[binv] + row_len[binv] * a.astype(dt).reshape(1, 1, bs, 1, 1)  # (m, kn, bs, kn, 1)
        self.scatter = (rows + a.astype(dt).reshape(1, 1, 1, 1, bs)).reshape(-1)

    # -- properties -------------------------------------------------------
    @property
    def shape(self):
        return (self.n_dofs, self.n_dofs)

    @property
    def nnz(self) -> int:
        return int(self.indices.size)

    @property
    def n_elements(self) -> int:
        return int(self.element_dofs.shape[0])

    # -- assembly ---------------------------------------------------------
    def matrix(self, data) -> sp.csr_matrix:
        """Wrap ``data`` (nnz,) float into a CSR matrix sharing this pattern."""
        data = np.asarray(data, dtype=np.float64)
        if data.shape != (self.nnz,):
            raise ValueError(f"data must have shape ({self.nnz},), got {data.shape}")
        A = sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape, copy=False)
        # rows are sorted and duplicate-free by construction; saying so keeps
        # scipy from re-checking (and from trying to sort read-only arrays)
        A.has_sorted_indices = True
        A.has_canonical_format = True
        return A

    def assemble(self, Ke) -> sp.csr_matrix:
        """Assemble element matrices ``Ke`` (m, k, k) into a CSR matrix (n_dofs, n_dofs).

        ``np.add.at`` on the int32 scatter map runs as fast as ``np.bincount``
        (about 1.1 µs per 18-dof element), which would need an intp copy of
        the map (twice the memory); scipy's COO -> CSR conversion is 5-10x
        slower (docs/benchmarks_solvers.md).
        """
        Ke = np.asarray(Ke, dtype=np.float64)
        m, k = self.element_dofs.shape
        if Ke.shape != (m, k, k):
            raise ValueError(f"Ke must have shape ({m}, {k}, {k}), got {Ke.shape}")
        data = np.zeros(self.nnz)
        np.add.at(data, self.scatter, Ke.reshape(-1))
        return self.matrix(data)

    def assemble_vector(self, fe) -> np.ndarray:
        """Assemble element vectors ``fe`` (m, k) into a global vector (n_dofs,)."""
        fe = np.asarray(fe, dtype=np.float64)
        if fe.shape != self.element_dofs.shape:
            raise ValueError(f"fe must have shape {self.element_dofs.shape}, got {fe.shape}")
        return np.bincount(
            self.element_dofs.reshape(-1), weights=fe.reshape(-1), minlength=self.n_dofs
        )

    # -- constraints ------------------------------------------------------
    def reduction(self, fixed_mask) -> "DirichletReduction":
        """:class:`DirichletReduction` for ``fixed_mask``, cached while the mask is unchanged."""
        fixed_mask = _check_mask(fixed_mask, self.n_dofs)
        cached = self._reduction
        if cached is None or not np.array_equal(cached.fixed_mask, fixed_mask):
            cached = DirichletReduction(self.indptr, self.indices, fixed_mask)
            self._reduction = cached
        return cached


def _check_mask(fixed_mask, n_dofs: int) -> np.ndarray:
    mask = np.asarray(fixed_mask)
    if mask.dtype != bool:
        raise ValueError(f"fixed_mask must be a boolean array, got dtype {mask.dtype}")
    if mask.shape != (n_dofs,):
        raise ValueError(f"fixed_mask must have shape ({n_dofs},), got {mask.shape}")
    return mask


class DirichletReduction:
    """Elimination of prescribed dofs from ``A u = b`` with a fixed pattern.

    With F the free and C the fixed dofs and ``u_C`` prescribed, the free
    system is ``A_FF u_F = b_F - A_FC u_C``. The row/column selections are
    precomputed as gathers into ``A.data``, so reducing a new matrix with the
    same pattern costs O(nnz) and the reduced matrices share one pattern
    (the :class:`LinearSolver` then reuses its symbolic analysis).

    Parameters
    ----------
    indptr, indices : CSR structure (n_dofs + 1,), (nnz,) of the full matrix
    fixed_mask : (n_dofs,) bool, True where the dof is prescribed
    """

    def __init__(self, indptr, indices, fixed_mask):
        indptr = np.asarray(indptr)
        indices = np.asarray(indices)
        n = indptr.size - 1
        self.n_dofs = n
        self.nnz_full = int(indices.size)
        self.fixed_mask = _readonly(_check_mask(fixed_mask, n).copy())
        free = ~self.fixed_mask
        self.free = _readonly(np.flatnonzero(free))
        self.fixed = _readonly(np.flatnonzero(self.fixed_mask))
        if self.free.size == 0:
            raise ValueError("fixed_mask fixes every dof: nothing left to solve for")
        row = np.repeat(np.arange(n), np.diff(indptr))
        row_free = free[row]
        col_free = free[indices]
        # new numbering of free and of fixed dofs
        renum = np.empty(n, dtype=np.int64)
        renum[self.free] = np.arange(self.free.size)
        renum[self.fixed] = np.arange(self.fixed.size)
        self._ff = self._sub_pattern(row_free & col_free, row, indices, renum, self.free.size, self.free.size)
        self._fc = self._sub_pattern(row_free & ~col_free, row, indices, renum, self.free.size, self.fixed.size)

    @staticmethod
    def _sub_pattern(keep, row, indices, renum, n_rows, n_cols):
        take = np.flatnonzero(keep).astype(_index_dtype(indices.size))
        dt = _index_dtype(max(n_rows, n_cols, take.size))
        sub_indices = renum[indices[take]].astype(dt)
        sub_indptr = np.zeros(n_rows + 1, dtype=dt)
        np.cumsum(np.bincount(renum[row[take]], minlength=n_rows), out=sub_indptr[1:])
        return _readonly(take), _readonly(sub_indptr), _readonly(sub_indices), (n_rows, n_cols)

    @staticmethod
    def _gather(sub, data):
        take, indptr, indices, shape = sub
        A = sp.csr_matrix((data[take], indices, indptr), shape=shape, copy=False)
        A.has_sorted_indices = True
        A.has_canonical_format = True
        return A

    def _check_matrix(self, A) -> np.ndarray:
        if not sp.issparse(A) or A.format != "csr":
            raise ValueError(f"A must be a scipy CSR matrix with the reduction's pattern, got {type(A).__name__}")
        if A.shape != (self.n_dofs, self.n_dofs) or A.nnz != self.nnz_full:
            raise ValueError(
                f"A (shape {A.shape}, nnz {A.nnz}) does not have the reduction's pattern "
                f"(shape {(self.n_dofs, self.n_dofs)}, nnz {self.nnz_full})"
            )
        return A.data

    def _fixed_values(self, values) -> np.ndarray:
        if values is None:
            return np.zeros(self.fixed.size)
        values = np.asarray(values, dtype=np.float64)
        if values.ndim == 0:
            return np.full(self.fixed.size, float(values))
        if values.shape[0] != self.n_dofs:
            raise ValueError(
                f"prescribed values must be a full-length vector (n_dofs={self.n_dofs}, ...), "
                f"got shape {values.shape}"
            )
        return values[self.fixed]

    def matrix(self, A) -> sp.csr_matrix:
        """Free-free block ``A_FF`` (n_free, n_free) of a matrix with this pattern."""
        return self._gather(self._ff, self._check_matrix(A))

    def rhs(self, A, b, values=None) -> np.ndarray:
        """``b_F - A_FC u_C`` (n_free, ...).

        ``b`` is (n_dofs,) or (n_dofs, r); ``values`` the prescribed values as a
        full-length (n_dofs,) / (n_dofs, r) array (read at the fixed dofs only),
        a scalar, or None for zero.
        """
        data = self._check_matrix(A)
        b = np.asarray(b, dtype=np.float64)
        if b.shape[:1] != (self.n_dofs,):
            raise ValueError(f"b must have leading dimension n_dofs={self.n_dofs}, got shape {b.shape}")
        bf = b[self.free]
        uc = self._fixed_values(values)
        if self.fixed.size and np.any(uc):
            bf = bf - self._gather(self._fc, data) @ uc
        return bf

    def reduce(self, A, b, values=None):
        """(A_FF, b_F - A_FC u_C): the free-dof system of ``A u = b``."""
        return self.matrix(A), self.rhs(A, b, values)

    def expand(self, u_free, values=None) -> np.ndarray:
        """Full solution (n_dofs, ...) from the free part and the prescribed values."""
        u_free = np.asarray(u_free, dtype=np.float64)
        if u_free.shape[:1] != (self.free.size,):
            raise ValueError(f"u_free must have leading dimension n_free={self.free.size}, got {u_free.shape}")
        u = np.zeros((self.n_dofs,) + u_free.shape[1:])
        u[self.free] = u_free
        u[self.fixed] = self._fixed_values(values)
        return u


def reduce(pattern_or_matrix, fixed_mask) -> DirichletReduction:
    """Build the :class:`DirichletReduction` of a :class:`SparsePattern` or a sparse matrix.

    For a pattern the result is cached on the pattern (see
    :meth:`SparsePattern.reduction`); for a matrix, keep the returned object
    and pass matrices with the same CSR structure (canonical format) to it.
    """
    if isinstance(pattern_or_matrix, SparsePattern):
        return pattern_or_matrix.reduction(fixed_mask)
    if sp.issparse(pattern_or_matrix):
        A = sp.csr_matrix(pattern_or_matrix)
        if A.shape[0] != A.shape[1]:
            raise ValueError(f"matrix must be square, got shape {A.shape}")
        if not A.has_canonical_format:
            A = A.copy()
            A.sum_duplicates()
        return DirichletReduction(A.indptr, A.indices, fixed_mask)
    raise ValueError(
        f"pattern_or_matrix must be a SparsePattern or a scipy sparse matrix, got {type(pattern_or_matrix).__name__}"
    )


# ---------------------------------------------------------------------------
# direct solvers
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SolverOptions:
    """Settings of :class:`LinearSolver`.

    Attributes
    ----------
    method : str
        "auto" (first available of :data:`PREFERENCE`), "pardiso", "cholmod",
        "splu", "spsolve" or "cholmod-simplicial" (:data:`METHODS`).
    reuse_symbolic : bool
        Repeat only the numeric factorisation while the CSR pattern is
        unchanged (cholmod, pardiso; splu keeps its fill-reducing ordering).
        Default True.
    singular_tol : float
        A factorisation with a pivot <= singular_tol times the matrix's
        diagonal entry at its place is reported as numerically singular
        (dimensionless, in [0, 1); independent of how the unknowns are
        scaled: before 2026-12-25 the smallest pivot was compared with the
        largest, which refused a coarse clamped plate at L/t >= 2e4 that
        spsolve solves to the thickness-independent answer). Checked for
        cholmod and splu, whose pivots are cheap to read; 0 disables.
        Default 1e-14.
    residual_tol : float or None
        If set, every solve also checks ``|A x - b| <= residual_tol |b|``
        (one extra sparse product). Default None (off).
    preorder : "none" or "rcm"
        splu only: permute the matrix by reverse Cuthill-McKee before
        SuperLU's MMD ordering ("rcm") or order it as numbered ("none",
        default). The diffusion's scalar systems use "rcm": on a uniformly
        refined mesh's numbering MMD took 37-63 s where it takes 0.7-1.2 s
        after RCM. The shell's systems keep "none": on the delicate wrinkle's
        remeshed 47k-element mesh RCM first made the first factorisation 1.4
        times slower (docs/benchmarks_solvers.md).
    """

    method: str = "auto"
    reuse_symbolic: bool = True
    singular_tol: float = 1e-14
    residual_tol: float | None = None
    preorder: str = "none"

    def __post_init__(self):
        if self.method not in ("auto",) + METHODS:
            raise ValueError(f"method must be one of {('auto',) + METHODS}, got {self.method!r}")
        if self.preorder not in PREORDERS:
            raise ValueError(f"preorder must be one of {PREORDERS}, got {self.preorder!r}")
        if not (is_real(self.singular_tol) and 0 <= self.singular_tol < 1):
            raise ValueError(f"singular_tol must be a number in [0, 1), got {self.singular_tol!r}")
        if self.residual_tol is not None and not self.residual_tol > 0:
            raise ValueError(f"residual_tol must be positive or None, got {self.residual_tol}")


def _check_pivots(method: str, pivots: np.ndarray, tol: float, diagonal: np.ndarray):
    """Refuse an LDL^T factorisation whose pivots (n,) are not all positive, or one
    of which is <= ``tol`` times the matrix's own diagonal entry at its place
    (``diagonal`` (n,), in the factor's order).  ``d_i / A_ii`` lies in (0, 1] for
    an SPD matrix and does not change with the scaling of the unknowns (a ratio of
    the smallest to the largest pivot does: the thin sheet's thickness stretch
    and bending sit 1e16 apart on the diagonal at L/t = 1e5); a singular matrix
    leaves a pivot at round-off of its diagonal."""
    if not np.all(np.isfinite(pivots)):
        raise SolverError(method, "factorisation produced non-finite pivots")
    dmin = pivots.min()
    if dmin <= 0:
        raise SolverError(method, f"matrix is not positive definite (pivot {dmin:.3e})")
    ratio = pivots / np.where(diagonal > 0, diagonal, np.inf)
    worst = int(np.argmin(ratio))
    if ratio[worst] <= tol:
        raise SolverError(
            method, f"matrix is numerically singular (pivot {pivots[worst]:.3e} is {ratio[worst]:.3e} of its "
                    f"diagonal entry {diagonal[worst]:.3e}, <= singular_tol {tol:.1e})"
        )


class _Backend:
    """One factorisation library. ``analyze`` sees only the pattern, ``factor``
    the values; the driver calls analyze again when the pattern changes."""

    name = ""
    reuses_symbolic = False

    def __init__(self, options: SolverOptions):
        self.options = options

    def analyze(self, A: sp.csr_matrix):
        pass

    def factor(self, A: sp.csr_matrix):
        raise NotImplementedError

    def solve(self, b: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class _SpsolveBackend(_Backend):
    """scipy.sparse.linalg.spsolve: no factor reuse, always available."""

    name = "spsolve"

    def factor(self, A):
        self._A = A.T  # CSC view of the (symmetric) matrix

    def solve(self, b):
        with warnings.catch_warnings():
            warnings.simplefilter("error", spla.MatrixRankWarning)
            try:
                return spla.spsolve(self._A, b, permc_spec="MMD_AT_PLUS_A")
            except spla.MatrixRankWarning as exc:
                raise SolverError(self.name, f"matrix is singular ({exc})") from exc


class _SpluBackend(_Backend):
    """SuperLU in symmetric mode: diagonal pivots, MMD ordering of A^T + A,
    optionally after a reverse Cuthill-McKee pre-ordering (``preorder``).

    The first factorisation of a pattern finds the ordering: SuperLU orders
    the matrix (permuted symmetrically by reverse Cuthill-McKee first where
    ``preorder="rcm"``) with MMD_AT_PLUS_A. The permutation is kept, and
    every matrix of the pattern -- the first one included, factored a second
    time -- is permuted symmetrically (a precomputed gather) and factored with
    permc_spec="NATURAL": all factorisations of a pattern run the same
    arithmetic (needed for bit-identical resume), and skipping the ordering
    saved 11-17 % CPU time per refactorisation at 15k-60k dofs
    (docs/benchmarks_solvers.md). The pre-ordering is there because SuperLU's
    MMD is slow on some vertex numberings: on the diffusion system of a
    16 x 8 sheet refined uniformly five times (132k vertices, numbered as
    :func:`skfgrow.mesh.uniform_prolongation` numbers them) MMD_AT_PLUS_A
    took 37-63 s, and 0.7-1.2 s after reverse Cuthill-McKee, with 8 % less
    fill, and the source-dose check of the ablation's run A, refined to its
    finest level, went from 81 s to 6 s. It is not the default: on a grid
    numbered row by row it changed the shell's refactorisation time by -15 %
    and +4 % in two runs, and on the delicate wrinkle's remeshed last mesh it
    made the shell's first factorisation 1.4 times slower (same page).
    """

    name = "splu"
    reuses_symbolic = True

    def analyze(self, A):
        self._perm = None  # symmetric permutation, found by the first factor
        self._Ap = self._gather = None

    @staticmethod
    def _splu(M, permc_spec):
        try:
            return spla.splu(M, permc_spec=permc_spec, diag_pivot_thresh=0.0,
                             options=dict(SymmetricMode=True))
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise SolverError("splu", f"factorisation failed: {exc}") from exc

    def _ordering(self, A):
        """Symmetric permutation p (A[p][:, p] is factored): SuperLU's MMD, after RCM
        where ``preorder="rcm"``."""
        if self.options.preorder == "rcm":
            q = reverse_cuthill_mckee(A, symmetric_mode=True)
            lu = self._splu(A[q][:, q].T.tocsc(), "MMD_AT_PLUS_A")
            # column j of B Pc is column argsort(perm_c)[j] of B = A[q][:, q]
            return q[np.argsort(lu.perm_c)]
        lu = self._splu(A.T.tocsc(), "MMD_AT_PLUS_A")
        return np.argsort(lu.perm_c)       # column j of A Pc is column argsort(perm_c)[j]

    def _keep_ordering(self, A, p):
        # entry slots of A[p][:, p] found by permuting a matrix that holds its
        # own slot numbers
        marker = sp.csr_matrix(
            (np.arange(1, A.nnz + 1, dtype=np.float64), A.indices, A.indptr), shape=A.shape
        )
        Ap = marker[p][:, p].tocsc()
        Ap.sort_indices()
        self._gather = (Ap.data - 1).astype(_index_dtype(A.nnz))
        self._Ap = Ap
        self._perm = p

    def factor(self, A):
        if self._perm is None:
            self._keep_ordering(A, self._ordering(A))
        # a symmetric matrix: CSR rows of A[p][:, p] are its CSC columns
        self._Ap.data = A.data[self._gather]
        lu = self._splu(self._Ap, "NATURAL")
        # symmetric pivoting keeps U = D L^T, so diag(U) are the LDL^T pivots
        # (reading them costs ~1 % of the factorisation)
        if not np.array_equal(lu.perm_r, lu.perm_c):
            raise SolverError(self.name, "SuperLU left the diagonal: matrix is not positive definite")
        _check_pivots(self.name, lu.U.diagonal(), self.options.singular_tol, self._Ap.diagonal())
        self._lu = lu

    def solve(self, b):
        x = np.empty_like(b)
        x[self._perm] = self._lu.solve(np.ascontiguousarray(b[self._perm]))
        return x


class _CholmodBackend(_Backend):
    """CHOLMOD (scikit-sparse): symbolic analysis once per pattern,
    ``cholesky_inplace`` for new values."""

    name = "cholmod"
    reuses_symbolic = True

    def __init__(self, options):
        super().__init__(options)
        from sksparse import cholmod  # ImportError when not installed

        self._cholmod = cholmod
        self._factor = None

    def _csc(self, A):
        # a symmetric CSR matrix is its own CSC transpose: no copy
        return A.T

    #: CHOLMOD's choice between its factorisations ("auto": its own, supernodal
    #: where the factor's work per nonzero is large enough)
    mode = "auto"

    def analyze(self, A):
        self._factor = self._cholmod.analyze(self._csc(A), mode=self.mode)
        # the fill-reducing permutation, fixed with the pattern (the pivot check's order)
        self._order = self._factor.P()

    def factor(self, A):
        err = self._cholmod.CholmodError
        with warnings.catch_warnings():
            # simplicial CHOLMOD reports a non-positive pivot as a warning
            warnings.simplefilter("error", self._cholmod.CholmodWarning)
            try:
                self._factor.cholesky_inplace(self._csc(A))
            except (err, self._cholmod.CholmodWarning) as exc:
                raise SolverError(self.name, f"factorisation failed: {exc}") from exc
        # D() holds the LDL^T pivots of P A P^T (squared diagonal of L); cheap to extract
        _check_pivots(self.name, self._factor.D(), self.options.singular_tol, A.diagonal()[self._order])

    def solve(self, b):
        return self._factor(b)


class _CholmodSimplicialBackend(_CholmodBackend):
    """CHOLMOD's simplicial LDL^T: no BLAS, so the same bits under any thread count."""

    name = "cholmod-simplicial"
    mode = "simplicial"


class _PardisoBackend(_Backend):
    """MKL PARDISO through pypardiso, matrix type 2 (real SPD).

    PARDISO reads the upper triangle, whose slots in ``A.data`` are
    precomputed per pattern. Phase 11 (ordering and symbolic factorisation)
    runs once per pattern, phase 22 (numeric factorisation) per matrix.
    Uses pypardiso's low-level ``_call_pardiso``: its public ``factorize``
    always re-runs the analysis.
    """

    name = "pardiso"
    reuses_symbolic = True

    def __init__(self, options):
        super().__init__(options)
        import pypardiso

        self._solver = pypardiso.PyPardisoSolver(mtype=2)  # ImportError if mkl_rt is missing
        self._error = pypardiso.pardiso_wrapper.PyPardisoError
        self._U = None

    def _call(self, phase, b):
        self._solver.set_phase(phase)
        try:
            return self._solver._call_pardiso(self._U, b)
        except self._error as exc:
            reason = {-4: "zero or negative pivot: matrix is not positive definite"}.get(exc.value, "")
            raise SolverError(self.name, f"phase {phase} failed with error {exc.value} {reason}") from exc

    def analyze(self, A):
        n = A.shape[0]
        if self._U is not None:
            self.release()
        row = np.repeat(np.arange(n, dtype=A.indices.dtype), np.diff(A.indptr))
        upper = A.indices >= row
        self._take = np.flatnonzero(upper)
        indptr = np.zeros(n + 1, dtype=np.int32)
        np.cumsum(np.bincount(row[upper], minlength=n), out=indptr[1:])
        indices = A.indices[self._take].astype(np.int32)
        # PARDISO needs every diagonal entry stored (it segfaults otherwise);
        # a structurally zero diagonal cannot belong to an SPD matrix anyway
        has_diag = np.zeros(n, dtype=bool)
        nonempty = np.diff(indptr) > 0
        has_diag[nonempty] = indices[indptr[:-1][nonempty]] == np.flatnonzero(nonempty)
        if not has_diag.all():
            i = int(np.flatnonzero(~has_diag)[0])
            raise SolverError(self.name, f"diagonal entry A[{i}, {i}] is not stored (zero): matrix is not positive definite")
        self._U = sp.csr_matrix((A.data[self._take], indices, indptr), shape=A.shape)
        self._solver.iparm[:] = 0  # iparm[0] = 0: let phase 11 fill in MKL's defaults
        self._call(11, np.zeros((n, 1)))
        # Phase 11 wrote the defaults and set iparm[0] = 1, so edits now count.
        # The default two iterative-refinement steps (iparm[7] = 2) tripled the
        # solve time at 150k dofs for no gain on SPD matrices (relative residual
        # 4e-16 without, 3e-16 with); 0 refines only after perturbed pivots.
        if self._solver.iparm[0] == 1:
            self._solver.iparm[7] = 0

    def factor(self, A):
        self._U.data[:] = A.data[self._take]
        self._call(22, np.zeros((A.shape[0], 1)))

    def solve(self, b):
        return self._call(33, np.asfortranarray(b, dtype=np.float64))

    def release(self, phase=0):
        """Free PARDISO's factor (phase 0) or all its memory (phase -1)."""
        self._call(phase, np.zeros((self._U.shape[0], 1)))

    def __del__(self):
        try:
            if self._U is not None:
                self.release(-1)
        except Exception:  # interpreter shutdown: nothing sensible to do
            pass


_BACKENDS = {
    "pardiso": _PardisoBackend,
    "cholmod": _CholmodBackend,
    "splu": _SpluBackend,
    "spsolve": _SpsolveBackend,
    "cholmod-simplicial": _CholmodSimplicialBackend,
}


def available_methods() -> tuple[str, ...]:
    """Backends that can be used on this machine, in :data:`METHODS` order
    (those of :data:`PREFERENCE` first, so the first one is what "auto" uses)."""
    found = []
    for name in METHODS:
        try:
            _BACKENDS[name](SolverOptions(method=name))
        except (ImportError, OSError):
            continue
        found.append(name)
    return tuple(found)


def _same_readonly(a: np.ndarray, b: np.ndarray) -> bool:
    """True if a and b are read-only views of the same memory (scipy wraps the
    pattern's arrays in new views, so ``is`` does not survive)."""
    return (
        not a.flags.writeable
        and not b.flags.writeable
        and a.shape == b.shape
        and a.dtype == b.dtype
        and a.strides == b.strides
        and a.ctypes.data == b.ctypes.data
    )


class LinearSolver:
    """Direct solver for symmetric positive definite sparse systems.

    ``factorize(A)`` then any number of ``solve(b)``; a later ``factorize``
    with a matrix of the same CSR pattern repeats only the numeric phase
    (for backends that separate the two). Patterns are compared by identity
    of the read-only index arrays first (matrices from one
    :class:`SparsePattern` or :class:`DirichletReduction` share them), then
    by value.

    Parameters
    ----------
    method : str or SolverOptions
        Backend name (see :class:`SolverOptions`) or a full options object.
    **kwargs
        Further :class:`SolverOptions` fields when ``method`` is a string.

    Attributes
    ----------
    method : str
        The backend actually in use.
    n_analyses, n_factorizations : int
        How often the symbolic and the numeric phase ran (for diagnostics).
    """

    def __init__(self, method: str | SolverOptions = "auto", **kwargs):
        options = method if isinstance(method, SolverOptions) else SolverOptions(method=method, **kwargs)
        self.options = options
        names = PREFERENCE if options.method == "auto" else (options.method,)
        errors = []
        for name in names:
            try:
                self._backend = _BACKENDS[name](options)
                break
            except (ImportError, OSError) as exc:
                errors.append(f"{name}: {exc}")
        else:
            raise ImportError(f"solver backend {options.method!r} is not available ({'; '.join(errors)})")
        self.method = self._backend.name
        self.n_analyses = 0
        self.n_factorizations = 0
        self._indptr = self._indices = None
        self._A = None

    def _same_pattern(self, A) -> bool:
        if self._indptr is None or A.shape != self._A.shape or A.nnz != self._A.nnz:
            return False
        if _same_readonly(A.indices, self._indices) and _same_readonly(A.indptr, self._indptr):
            return True
        return np.array_equal(A.indptr, self._indptr) and np.array_equal(A.indices, self._indices)

    def _remember_pattern(self, A):
        # keep read-only (pattern-owned) arrays by reference, copy others
        def keep(a):
            return a if not a.flags.writeable else a.copy()

        self._indptr = keep(A.indptr)
        self._indices = keep(A.indices)

    def factorize(self, A) -> "LinearSolver":
        """Factor the symmetric positive definite sparse matrix ``A`` (n, n).

        Raises :class:`SolverError` if the matrix is singular or indefinite.
        """
        if not sp.issparse(A):
            raise ValueError(f"A must be a scipy sparse matrix, got {type(A).__name__}")
        if A.shape[0] != A.shape[1] or A.shape[0] == 0:
            raise ValueError(f"A must be square and non-empty, got shape {A.shape}")
        A = sp.csr_matrix(A)
        if not A.has_canonical_format:
            A = A.copy()
            A.sum_duplicates()
        if A.dtype != np.float64:
            A = A.astype(np.float64)
        if not np.all(np.isfinite(A.data)):
            raise SolverError(self.method, "matrix has non-finite entries")
        self._factored = False
        same = self._same_pattern(A)
        if not (same and self.options.reuse_symbolic and self._backend.reuses_symbolic):
            self._backend.analyze(A)
            self.n_analyses += 1
            self._remember_pattern(A)
        self._A = A
        self._backend.factor(A)
        self.n_factorizations += 1
        self._factored = True
        return self

    def solve(self, b) -> np.ndarray:
        """Solve ``A x = b`` for b (n,) or (n, r) with the last factorisation."""
        if self._A is None or not self._factored:
            raise SolverError(self.method, "solve() called before a successful factorize()")
        b = np.asarray(b, dtype=np.float64)
        n = self._A.shape[0]
        if b.ndim not in (1, 2) or b.shape[0] != n:
            raise ValueError(f"b must have shape ({n},) or ({n}, r), got {b.shape}")
        x = np.asarray(self._backend.solve(b)).reshape(b.shape)
        if not np.all(np.isfinite(x)):
            raise SolverError(self.method, "solution is not finite: matrix is singular")
        tol = self.options.residual_tol
        if tol is not None:
            r = np.linalg.norm(self._A @ x - b)
            if r > tol * np.linalg.norm(b):
                raise SolverError(
                    self.method, f"relative residual {r / max(np.linalg.norm(b), 1e-300):.3e} > residual_tol {tol:.1e}"
                )
        return x
