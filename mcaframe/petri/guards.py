"""Guards: boolean conditions over named input levels that a transition also needs.

A guard is either a Python callable taking a mapping of input names to floats, or a small
expression string (``"grasp_ok > 0.5 and not collision"``) as it is stored in PNML. Strings are
compiled from the Python AST with a whitelist (names, numbers, comparisons, and/or/not,
arithmetic), never ``eval``-ed, so a net file cannot run code.
"""

from __future__ import annotations

import ast
import operator
from collections.abc import Callable, Mapping

from mcaframe.petri.errors import GuardError

GuardFunction = Callable[[Mapping[str, float]], bool]

_BINARY = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
    ast.Div: operator.truediv, ast.Mod: operator.mod,
}
_COMPARE = {
    ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
    ast.Eq: operator.eq, ast.NotEq: operator.ne,
}


class Guard:
    """A compiled guard: callable on a mapping of condition levels; ``names`` lists its inputs."""

    __slots__ = ("source", "names", "is_expression", "_function")

    def __init__(self, source: str | GuardFunction, names: tuple[str, ...] = ()):
        if callable(source):
            self.source = getattr(source, "__name__", "<callable>")
            self.names = tuple(names)
            self.is_expression = False
            self._function = source
            return
        if not isinstance(source, str) or not source.strip():
            raise GuardError(f"guard must be a non-empty expression or a callable, got {source!r}")
        self.source = source.strip()
        self.is_expression = True
        try:
            tree = ast.parse(self.source, mode="eval")
        except SyntaxError as error:
            raise GuardError(f"guard '{self.source}' is not an expression: {error.msg}") from None
        found: list[str] = []
        self._function = _compile(tree.body, self.source, found)
        self.names = tuple(dict.fromkeys(found))

    def __call__(self, values: Mapping[str, float]) -> bool:
        return bool(self._function(values))

    def __repr__(self) -> str:
        return f"Guard({self.source!r})"


def _compile(node: ast.AST, source: str, names: list[str]) -> Callable:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, bool)):
        value = node.value
        return lambda values: value
    if isinstance(node, ast.Name):
        name = node.id
        if name in ("True", "False"):
            constant = name == "True"
            return lambda values: constant
        names.append(name)
        return lambda values: values[name]
    if isinstance(node, ast.BoolOp):
        parts = [_compile(v, source, names) for v in node.values]
        if isinstance(node.op, ast.And):
            return lambda values: all(p(values) for p in parts)
        return lambda values: any(p(values) for p in parts)
    if isinstance(node, ast.UnaryOp):
        operand = _compile(node.operand, source, names)
        if isinstance(node.op, ast.Not):
            return lambda values: not operand(values)
        if isinstance(node.op, ast.USub):
            return lambda values: -operand(values)
        if isinstance(node.op, ast.UAdd):
            return operand
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        op = _BINARY[type(node.op)]
        left, right = _compile(node.left, source, names), _compile(node.right, source, names)
        return lambda values: op(left(values), right(values))
    if isinstance(node, ast.Compare) and all(type(o) in _COMPARE for o in node.ops):
        first = _compile(node.left, source, names)
        ops = [_COMPARE[type(o)] for o in node.ops]
        rest = [_compile(c, source, names) for c in node.comparators]

        def compare(values):
            left = first(values)
            for op, right_part in zip(ops, rest, strict=True):
                right = right_part(values)
                if not op(left, right):
                    return False
                left = right
            return True

        return compare
    raise GuardError(
        f"guard '{source}': '{ast.unparse(node)}' is not allowed "
        "(use names, numbers, comparisons, and/or/not, + - * / %)"
    )
