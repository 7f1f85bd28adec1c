"""P- and T-invariants: an integer basis of the null spaces of the incidence matrix C.

A P-invariant y (y^T C = 0) is a weighted token count no firing changes (A1 + A2 = 1 says
"subsystem A is active or ready, never both"); a T-invariant x (C x = 0) is a firing count
vector that reproduces a marking. The basis comes from fraction-free Gauss-Jordan elimination
in exact integer arithmetic (numpy int64 with a growth check, Python ints beyond), each vector
divided by its gcd and made non-negative where its sign allows.
"""

from __future__ import annotations

from math import gcd, lcm

import numpy as np

from mcaframe.petri.net import Net

_LIMIT = 1 << 60


def integer_nullspace(matrix: np.ndarray) -> list[dict[int, int]]:
    """Basis of {x : matrix @ x = 0} as sparse integer vectors {column: value}."""
    m = np.array(matrix, dtype=np.int64)
    try:
        reduced, pivots = _reduce(m)
    except OverflowError:
        reduced, pivots = _reduce(np.array(matrix, dtype=object))
    n_cols = m.shape[1]
    pivot_of_col = {c: r for r, c in pivots}
    basis = []
    free_cols = [c for c in range(n_cols) if c not in pivot_of_col]
    nonzero_rows: dict[int, list[int]] = {}
    if pivots and free_cols:
        sub = reduced[[r for r, _ in pivots]][:, free_cols]
        cols_nz, rows_nz = np.nonzero(sub.T)
        for c, k in zip(cols_nz.tolist(), rows_nz.tolist(), strict=True):
            nonzero_rows.setdefault(free_cols[c], []).append(k)
    pivot_values = [int(reduced[r, c]) for r, c in pivots]
    for f in free_cols:
        entries = nonzero_rows.get(f, [])
        values = [int(reduced[pivots[k][0], f]) for k in entries]
        scale = 1
        for k in entries:
            scale = lcm(scale, abs(pivot_values[k]))
        vector = {f: scale}
        for k, value in zip(entries, values, strict=True):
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


def p_invariants(net: Net) -> list[dict[str, int]]:
    """Integer basis of the P-invariants, each as {place name: weight}."""
    names = [p.name for p in net.places]
    return [{names[i]: w for i, w in v.items()} for v in integer_nullspace(net.incidence.T)]


def t_invariants(net: Net) -> list[dict[str, int]]:
    """Integer basis of the T-invariants, each as {transition name: count}."""
    names = [t.name for t in net.transitions]
    return [{names[j]: w for j, w in v.items()} for v in integer_nullspace(net.incidence)]
