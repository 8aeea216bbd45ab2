"""The expression graph: a straight-line program of small sympy expressions with exact forward-mode
derivatives (the symbolic core of the ``lagrange`` reference; sympy is imported only when a graph is built)."""

from __future__ import annotations

from typing import Any

import numpy as np

#: The pseudo-coordinate of the graph's time derivative along the motion (d/dt = sum_k qd_k d/dq_k).
TIME = -1

# --------------------------------------------------------------------------------------------------
# The expression graph: small sympy expressions of earlier nodes, with exact derivatives
# --------------------------------------------------------------------------------------------------

class _Graph:
    """A straight-line program of sympy expressions with forward-mode symbolic derivatives.

    ``let(e)`` names a small expression (sharing identical ones); ``d(e, k)`` is the exact
    derivative of an expression of nodes with respect to coordinate k, by the chain rule over the
    nodes (each node's derivative is itself a node, computed once).
    """

    def __init__(self) -> None:
        import sympy

        self.sp = sympy
        self.zero = sympy.Integer(0)
        self.defs: dict[Any, Any] = {}
        self.order: list[Any] = []
        self.memo: dict[Any, Any] = {}
        self.deps: dict[Any, frozenset[int]] = {}
        self.base: dict[Any, dict[int, Any]] = {}
        self.dmemo: dict[tuple[Any, int], Any] = {}

    def input(self, name: str, deps: tuple[int, ...] = ()) -> Any:
        s = self.sp.Symbol(name)
        self.deps[s] = frozenset(deps)
        self.base[s] = {}
        return s

    def deps_of(self, e: Any) -> frozenset[int]:
        """The coordinates (and TIME) an expression depends on."""
        out: set[int] = set()
        for y in e.free_symbols:
            out |= self.deps[y]
        return frozenset(out)

    def let(self, e: Any) -> Any:
        e = self.sp.sympify(e)
        if e.is_Number or e.is_Symbol:
            return e
        hit = self.memo.get(e)
        if hit is not None:
            return hit
        s = self.sp.Symbol(f"v{len(self.order)}")
        self.defs[s] = e
        self.order.append(s)
        self.memo[e] = s
        self.deps[s] = self.deps_of(e)
        return s

    def _derive(self, e: Any, leaf: Any) -> Any:
        """Sum, product and integer-power rules over an expression; ``leaf(symbol)`` differentiates a symbol."""
        sp = self.sp
        if e.is_Symbol:
            return leaf(e)
        if e.is_Number:
            return self.zero
        if e.is_Add:
            return sp.Add(*[self._derive(t, leaf) for t in e.args])
        if e.is_Mul:
            args = e.args
            terms = []
            for i, a in enumerate(args):
                if a.is_Number:
                    continue
                da = self._derive(a, leaf)
                if da != 0:
                    terms.append(sp.Mul(*args[:i], da, *args[i + 1:]))
            return sp.Add(*terms)
        if e.is_Pow and e.exp.is_Integer and e.exp > 0:
            db = self._derive(e.base, leaf)
            return e.exp * e.base ** (e.exp - 1) * db if db != 0 else self.zero
        raise TypeError(f"lagrange: cannot differentiate {type(e).__name__}")  # a generator bug

    def d(self, e: Any, k: int) -> Any:
        """d e / d q_k by the chain rule through the nodes."""
        return self._derive(e, lambda y: self.dsym(y, k))

    def dsym(self, y: Any, k: int) -> Any:
        """d y / d q_k for a node or an input (a node, or a number)."""
        if k not in self.deps[y]:
            return self.zero
        if y in self.base:
            return self.base[y].get(k, self.zero)
        key = (y, k)
        if key not in self.dmemo:
            self.dmemo[key] = self.let(self.d(self.defs[y], k))
        return self.dmemo[key]

    def partial(self, e: Any, z: Any) -> Any:
        """The partial derivative of one small expression with respect to one symbol (no chain rule)."""
        one = self.sp.Integer(1)
        return self._derive(e, lambda y: one if y == z else self.zero)

    def gradient(self, y: Any) -> dict[Any, Any]:
        """Reverse mode: d y / d (every input y depends on), one sweep over the nodes y needs.

        Each node's adjoint ``dy/dnode = sum over its consumers c of dy/dc * d c/d node`` is a node itself;
        the consumers of a node all come after it in the program, so one backward sweep completes them.
        """
        if y.is_Number:
            return {}
        need = self.needed([y])
        nodes = [v for v in self.order if v in need]
        terms: dict[Any, list[Any]] = {y: [self.sp.Integer(1)]}
        adjoint: dict[Any, Any] = {}
        for v in reversed(nodes):
            if v not in terms:
                continue
            adjoint[v] = bar = self.let(self.sp.Add(*terms.pop(v)))
            if bar == 0:
                continue
            e = self.defs[v]
            for z in e.free_symbols:
                if not self.deps[z]:
                    continue  # does not depend on the coordinates
                dz = self.partial(e, z)
                if dz != 0:
                    terms.setdefault(z, []).append(bar * dz)
        return {z: self.let(self.sp.Add(*ts)) for z, ts in terms.items()}  # what is left: the inputs

    def needed(self, outputs: list[Any]) -> set[Any]:
        """The nodes the outputs depend on (dead-code elimination)."""
        need: set[Any] = set()
        stack = [e for e in outputs if not e.is_Number]
        while stack:
            e = stack.pop()
            for y in (e.free_symbols if not e.is_Symbol else (e,)):
                if y in need or y not in self.defs:
                    continue
                need.add(y)
                stack.extend(self.defs[y].free_symbols)
        return need


def _number(x: float, snap: float = 0.0) -> Any:
    import sympy

    x = float(x)
    if abs(x) <= snap:
        return sympy.Integer(0)
    if x == round(x) and abs(x) < 2**53:
        return sympy.Integer(int(round(x)))
    return sympy.Float(x)


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
