"""P- and T-invariants: an integer basis of the null spaces of the incidence matrix C.

A P-invariant y (y^T C = 0) is a weighted token count no firing changes (A1 + A2 = 1 says
"subsystem A is active or ready, never both"); a T-invariant x (C x = 0) is a firing count
vector that reproduces a marking. The basis comes from fraction-free Gauss-Jordan elimination
in exact integer arithmetic (numpy int64 with a growth check, Python ints beyond; sparse rows
for large nets, see `sparse_elimination`), each vector divided by its gcd. Because a mixed-sign
vector ("lock1 - p_idle - q_idle ...") says little to a reader, the basis is built from the
minimal semi-positive invariants (Farkas' algorithm, over an independent subset of C's columns)
as far as they span the null space, and only completed with elimination vectors; Farkas is
skipped when the net is too large for it.
"""

from __future__ import annotations

from math import gcd, lcm

import numpy as np

from mcaframe.petri.net import Net
from mcaframe.petri.sparse_elimination import reduce_sparse

_LIMIT = 1 << 60
_DENSE_WORK = 1 << 25
"""Dense elimination costs about rank x rows x columns cell operations; beyond this many the
sparse elimination (same result) is used."""


def integer_nullspace(matrix: np.ndarray, *, method: str = "auto") -> list[dict[int, int]]:
    """Basis of {x : matrix @ x = 0} as sparse integer vectors {column: value}.

    ``method`` "dense" or "sparse" picks the elimination (both give the same basis); "auto"
    takes the sparse one for large matrices."""
    if method not in ("auto", "dense", "sparse"):
        raise ValueError(f"method must be 'auto', 'dense' or 'sparse', got {method!r}")
    m = np.array(matrix, dtype=np.int64)
    n_rows, n_cols = m.shape
    if method == "sparse" or (method == "auto"
                              and min(n_rows, n_cols) * n_rows * n_cols > _DENSE_WORK):
        rows, pivots = reduce_sparse(m)
        pivot_of_col = {c: r for r, c in pivots}
        free_cols = [c for c in range(n_cols) if c not in pivot_of_col]
        pivot_values = [rows[r][c] for r, c in pivots]
        wanted: dict[int, list[tuple[int, int]]] = {c: [] for c in free_cols}
        for k, (r, _) in enumerate(pivots):
            for c, v in rows[r].items():
                if c in wanted:
                    wanted[c].append((k, v))
        entry_lists = [sorted(wanted[c]) for c in free_cols]
    else:
        try:
            reduced, pivots = _reduce(m)
        except OverflowError:
            reduced, pivots = _reduce(np.array(matrix, dtype=object))
        pivot_of_col = {c: r for r, c in pivots}
        free_cols = [c for c in range(n_cols) if c not in pivot_of_col]
        pivot_values = [int(reduced[r, c]) for r, c in pivots]
        if pivots and free_cols:
            columns = reduced[[r for r, _ in pivots]][:, free_cols].T.tolist()
        else:
            columns = [[] for _ in free_cols]
        entry_lists = [[(k, int(v)) for k, v in enumerate(column) if v] for column in columns]
    basis = []
    for f, entries in zip(free_cols, entry_lists, strict=True):
        scale = 1
        for k, _ in entries:
            scale = lcm(scale, abs(pivot_values[k]))
        vector = {f: scale}
        for k, value in entries:
            vector[pivots[k][1]] = -value * scale // pivot_values[k]
        divisor = 0
        for value in vector.values():
            divisor = gcd(divisor, value)
        vector = {k: v // divisor for k, v in sorted(vector.items())}
        if all(v <= 0 for v in vector.values()):
            vector = {k: -v for k, v in vector.items()}
        basis.append(vector)
    return basis


def _reduce(m: np.ndarray) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """In-place fraction-free Gauss-Jordan: every pivot column zero outside its pivot row."""
    n_rows, n_cols = m.shape
    pivots: list[tuple[int, int]] = []
    r = 0
    c = 0
    checked = m.dtype != object
    while r < n_rows and c < n_cols:
        remaining = np.flatnonzero((m[r:, c:] != 0).any(axis=0))
        if remaining.size == 0:
            break
        c += int(remaining[0])
        column = m[r:, c]
        nz = np.nonzero(column)[0]
        k = r + int(nz[np.argmin(np.abs(column[nz]))])
        if k != r:
            m[[r, k]] = m[[k, r]]
        p = m[r, c]
        factors = m[:, c].copy()
        factors[r] = 0
        rows = np.nonzero(factors)[0]
        if rows.size:
            if checked:
                bound = int(np.abs(m[rows]).max()) * abs(int(p)) + \
                    int(np.abs(factors[rows]).max()) * int(np.abs(m[r]).max())
                if bound >= _LIMIT:
                    raise OverflowError
            block = m[rows] * p - np.outer(factors[rows], m[r])
            divisors = np.gcd.reduce(block, axis=1) if checked else np.array(
                [_row_gcd(row) for row in block], dtype=object)
            divisors[divisors == 0] = 1
            m[rows] = block // divisors[:, None]
        pivots.append((r, c))
        r += 1
        c += 1
    return m, pivots


def _row_gcd(row) -> int:
    g = 0
    for value in row:
        g = gcd(g, int(value))
    return g


_FARKAS_MAX_ROWS = 400
_FARKAS_MAX_SIZE = 64


def semipositive_invariants(matrix: np.ndarray, *, max_rows: int = _FARKAS_MAX_ROWS
                            ) -> list[dict[int, int]] | None:
    """Minimal-support y >= 0 with y^T matrix = 0 (Farkas' algorithm), or None if the
    intermediate rows exceed ``max_rows``."""
    a = np.array(matrix, dtype=np.int64)
    n = a.shape[0]
    if n == 0:
        return []
    try:
        columns = _independent(a)  # the same null space, from at most n columns
    except OverflowError:
        return None
    rows = np.hstack([a[:, columns], np.eye(n, dtype=np.int64)])
    width = len(columns)
    for j in range(width):
        col = rows[:, j]
        pos, neg = np.nonzero(col > 0)[0], np.nonzero(col < 0)[0]
        keep = rows[col == 0]
        if pos.size and neg.size:
            p_rows, q_rows = rows[pos], rows[neg]
            combined = ((-col[neg])[None, :, None] * p_rows[:, None, :]
                        + col[pos][:, None, None] * q_rows[None, :, :]).reshape(-1, rows.shape[1])
            if np.abs(combined).max(initial=0) >= _LIMIT:
                return None
            divisors = np.gcd.reduce(combined, axis=1)
            divisors[divisors == 0] = 1
            keep = np.vstack([keep, combined // divisors[:, None]])
        rows = _minimal(keep, width)
        if rows.shape[0] > max_rows:
            return None
    result = []
    for row in rows:
        result.append({i: int(v) for i, v in enumerate(row[width:].tolist()) if v})
    return result


def _independent(a: np.ndarray) -> list[int]:
    """Indices of linearly independent columns of ``a`` spanning its column space."""
    _, pivots = _reduce(a.copy())
    return [c for _, c in pivots]


def _minimal(rows: np.ndarray, width: int) -> np.ndarray:
    """Drop rows whose support (identity part) contains another row's support."""
    supports = []
    for row in rows[:, width:]:
        supports.append(sum(1 << i for i in np.flatnonzero(row).tolist()))
    keep = []
    for k, s in enumerate(supports):
        if s == 0:
            continue
        dominated = False
        for m, other in enumerate(supports):
            if m != k and other and other & ~s == 0 and (other != s or m < k):
                dominated = True
                break
        if not dominated:
            keep.append(k)
    return rows[keep] if keep else rows[:0]


def _readable_basis(matrix_t: np.ndarray) -> list[dict[int, int]]:
    """Basis of {y : y^T M = 0} (``matrix_t`` is M), preferring semi-positive vectors."""
    elimination = integer_nullspace(matrix_t.T)
    dim = len(elimination)
    n = matrix_t.shape[0]
    if dim == 0 or n > _FARKAS_MAX_SIZE:
        return elimination
    positive = semipositive_invariants(matrix_t) or []
    positive.sort(key=lambda v: (len(v), sorted(v)))
    chosen: list[dict[int, int]] = []
    dense = np.zeros((0, n))
    for vector in positive + elimination:
        row = np.zeros(n)
        for i, w in vector.items():
            row[i] = w
        candidate = np.vstack([dense, row])
        if np.linalg.matrix_rank(candidate) > len(chosen):
            chosen.append(vector)
            dense = candidate
            if len(chosen) == dim:
                break
    return chosen


def p_invariants(net: Net) -> list[dict[str, int]]:
    """Integer basis of the P-invariants, each as {place name: weight}."""
    names = [p.name for p in net.places]
    return [{names[i]: w for i, w in sorted(v.items())}
            for v in _readable_basis(net.incidence)]


def t_invariants(net: Net) -> list[dict[str, int]]:
    """Integer basis of the T-invariants, each as {transition name: count}."""
    names = [t.name for t in net.transitions]
    return [{names[j]: w for j, w in sorted(v.items())}
            for v in _readable_basis(net.incidence.T)]
