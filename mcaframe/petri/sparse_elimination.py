"""Fraction-free elimination on sparse integer rows, for large incidence matrices.

The dense elimination in `invariants` scans the whole remaining matrix per pivot, which is
cubic: a ring of 2,000 places took minutes. Incidence matrices of real nets have a handful of
entries per row, so rows are kept as {column: value} dicts with an index of the rows holding
each column. Elimination runs forward (below the pivots) and then backward (above them, last
pivot first): done in one sweep, every earlier pivot row of a ring would carry the current
column along, which is quadratic again. The result is a reduced row echelon form up to row
scaling, so the null space basis read off it is the same as the dense one.
"""

from __future__ import annotations

from math import gcd

import numpy as np


def reduce_sparse(matrix: np.ndarray) -> tuple[list[dict[int, int]], list[tuple[int, int]]]:
    """Rows of the reduced matrix (pivot rows first, in pivot order; each pivot column zero
    outside its pivot row) and the (row, column) of every pivot. Exact Python ints."""
    n_rows, n_cols = matrix.shape
    rows: list[dict[int, int]] = [{} for _ in range(n_rows)]
    holders: list[set[int]] = [set() for _ in range(n_cols)]  # rows with a nonzero in a column
    r_idx, c_idx = np.nonzero(matrix)
    for i, j, v in zip(r_idx.tolist(), c_idx.tolist(), matrix[r_idx, c_idx].tolist(),
                       strict=True):
        rows[i][j] = int(v)
        holders[j].add(i)
    pivoted = [False] * n_rows
    pivot_rows: list[tuple[int, int]] = []  # (row id, column)
    for c in range(n_cols):
        if len(pivot_rows) == n_rows:
            break
        candidates = [i for i in holders[c] if not pivoted[i]]
        if not candidates:
            continue
        k = min(candidates, key=lambda i: (abs(rows[i][c]), i))
        pivoted[k] = True
        for i in candidates:
            if i != k:
                _eliminate(rows, holders, i, rows[k], c)
        pivot_rows.append((k, c))
    for k, c in reversed(pivot_rows):
        for i in list(holders[c]):
            if i != k:
                _eliminate(rows, holders, i, rows[k], c)
    order = [k for k, _ in pivot_rows] + [i for i in range(n_rows) if not pivoted[i]]
    return [rows[i] for i in order], [(r, c) for r, (_, c) in enumerate(pivot_rows)]


def _eliminate(rows, holders, i, pivot_row, c) -> None:
    """row_i := (p * row_i - row_i[c] * pivot_row) / gcd, keeping the column index current."""
    old = rows[i]
    p, factor = pivot_row[c], old[c]
    new = {j: v * p for j, v in old.items()}
    for j, v in pivot_row.items():
        new[j] = new.get(j, 0) - factor * v
    new = {j: v for j, v in new.items() if v}
    divisor = 0
    for v in new.values():
        divisor = gcd(divisor, v)
    if divisor > 1:
        new = {j: v // divisor for j, v in new.items()}
    for j in old.keys() - new.keys():
        holders[j].discard(i)
    for j in new.keys() - old.keys():
        holders[j].add(i)
    rows[i] = new
