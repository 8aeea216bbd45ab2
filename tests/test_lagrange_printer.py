"""The Lagrangian's printer (codegen._Printer) performs the floating-point operations of the expression
graph exactly as the graph's nodes printed one per line would (the previous printer, written out here as
``one_node_per_line``): the same bits, signed zeros included, with signs carried instead of computed and
repeated operations shared. Inputs include zeros, equal values and exact cancellations."""

from __future__ import annotations

import ast

import numpy as np
import sympy

from dynval.references.lagrange.codegen import _UFUNCS, _Printer
from dynval.references.lagrange.symbolic import _Graph


def code(e) -> str:
    """One sympy expression as Python, Add and Mul left to right (what the graph's nodes meant)."""
    if e.is_Symbol:
        return e.name
    if e.is_Integer:
        return str(int(e)) if e >= 0 else f"({int(e)})"
    if e.is_Number:
        v = float(e)
        return repr(v) if v >= 0 else f"({v!r})"
    if e.is_Add:
        return "(" + " + ".join(code(a) for a in e.args) + ")"
    if e.is_Mul:
        return "*".join(code(a) for a in e.args)
    return f"{code(e.base)}**{int(e.exp)}"


def one_node_per_line(G, outputs):
    need = G.needed(outputs)
    lines = [f"    {y.name} = {code(G.defs[y])}" for y in G.order if y in need]
    lines += [f"    out[{i}] = {code(e)}" for i, e in enumerate(outputs)]
    return "def f(a, b, c, d, out):\n" + "\n".join(lines) + "\n"


def printed(G, outputs):
    lines, used, rows = _Printer(G).program([(f"out[{i}]", e) for i, e in enumerate(outputs)])
    assert used <= {"a", "b", "c", "d"}
    return f"def f(a, b, c, d, out):\n    W = np.empty(({rows}, len(a)))\n" + "\n".join(lines) + "\n"


def operations(source: str) -> int:
    """Floating-point operations a program performs (binary and unary operators, calls of the printer's numpy
    functions)."""
    return sum(isinstance(n, (ast.BinOp, ast.UnaryOp)) or isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
               and n.func.id in _UFUNCS.values() for n in ast.walk(ast.parse(source)))


def random_graph(rng, n_nodes=60, n_out=25):
    G = _Graph()
    pool = [G.input(x, (0,)) for x in "abcd"]
    coefficients = [sympy.Integer(-1), sympy.Integer(2), sympy.Integer(-3), sympy.Float(0.5), sympy.Float(-0.25),
                    sympy.Float(1.7)]
    for _ in range(n_nodes):
        terms = []
        for _ in range(rng.integers(1, 5)):
            factors = [pool[i] for i in rng.integers(0, len(pool), rng.integers(1, 3))]
            if rng.random() < 0.6:
                factors.insert(0, coefficients[rng.integers(len(coefficients))])
            if rng.random() < 0.15:
                factors[-1] = factors[-1] ** 2
            terms.append(sympy.Mul(*factors))
        node = G.let(sympy.Add(*terms))
        if not node.is_Number:
            pool.append(node)
    outputs = [pool[i] for i in rng.integers(4, len(pool), n_out)]
    outputs += [sympy.Integer(-1) * pool[-1], pool[-2] - pool[-2 + 1]]
    return G, [G.let(e) if not e.is_Symbol else e for e in outputs]


def test_printed_program_has_the_bits_of_the_node_per_line_program():
    rng = np.random.default_rng(11)
    # zeros of both signs, equal values (a - b cancels exactly), halves (exact products)
    base = np.array([0.0, -0.0, 1.0, -1.0, 0.5, 2.0, -2.0, 3.0, 1e-300, 0.1])
    grid = np.array(np.meshgrid(base, base, base[:6], base[:6])).reshape(4, -1)
    inputs = np.concatenate([grid, rng.normal(size=(4, 500))], axis=1)
    before = after = 0
    for _ in range(12):
        G, outputs = random_graph(rng)
        ns_ref, ns_new = {}, {"np": np}
        exec(one_node_per_line(G, outputs), ns_ref)  # noqa: S102 - code printed here
        exec(printed(G, outputs), ns_new)  # noqa: S102
        want = np.zeros((len(outputs), inputs.shape[1]))
        got = np.zeros_like(want)
        with np.errstate(all="ignore"):
            ns_ref["f"](*inputs, want)
            ns_new["f"](*inputs, got)
        same = (want == got) | (np.isnan(want) & np.isnan(got))
        assert same.all()
        assert np.array_equal(np.signbit(want), np.signbit(got))
        before += operations(one_node_per_line(G, outputs))
        after += operations(printed(G, outputs))
    assert after < 0.9 * before  # the (-1) factors and the repeated products are gone
