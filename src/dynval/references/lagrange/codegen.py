"""The derivation: the links' energies -> Euler-Lagrange equations -> numpy source, vectorized over samples
(M (kg*m^2 / kg*m / kg), C(q, qd) qd and g(q) in N*m or N; the pinned frames' kinematics in m, m/s^2)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .symbolic import TIME, _Graph, _number, _skew
from .tree import SNAP, Tree

# --------------------------------------------------------------------------------------------------
# The derivation: energies -> Euler-Lagrange -> numpy source
# --------------------------------------------------------------------------------------------------

def generate_source(tree: Tree, *, key: str = "", points: tuple[str, ...] = ()) -> str:
    """Derive M(q), C(q, qd) qd, g(q) and the links' kinematics; return them as Python source.

    The source defines ``dynamics(c, s, x, qd, g, M, Cqd, G, W)`` (M (n, n, N), C qd and g(q) (n, N)) and
    ``kinematics(c, s, x, P, Z, O, W)`` (world link origins P (links, 3, N), coordinate axes Z and joint
    origins O (n, 3, N); ``LINKS``, and ``CHAINS``: link -> its moving ancestor coordinates). Every array holds
    the samples last (its rows contiguous, as :class:`_Printer` computes): inputs (n, N) in
    ``tree.coordinates`` order, ``c``, ``s`` the cosine and sine of revolute and continuous coordinates,
    ``x`` the prismatic displacements (m), ``qd`` the speeds; ``g`` the gravity vector (m/s^2, world).
    Unused rows of c, s, x are ignored. The outputs are written into the arrays given, which must hold
    zeros (entries that are zero for every state are not written); ``W`` is scratch, ``ROWS[function]``
    rows of N; ``SHAPES[function]``: the outputs' shapes without the samples.

    ``points`` (link names; a closed loop's pinned frames): also ``points(c, s, x, qd, P, R, J, A, W)``
    for those links' origins, in ``POINTS`` order: position P (np, 3, N; m), rotation R (np, 3, 3, N;
    link axes -> world), Jacobian J = dP/dq (np, 3, n, N; m/rad or m/m) and the convective acceleration
    A = d^2 P/dt^2 at qdd = 0 (np, 3, N; m/s^2; the point's acceleration is ``J qdd + A``), all exact
    derivatives of the graph (d/dq_k node by node, d/dt twice along the motion), no cross products.
    """
    G = _Graph()
    sp = G.sp
    n = len(tree.coordinates)
    index = {name: i for i, name in enumerate(tree.coordinates)}
    gvec = [G.input(name) for name in ("gx", "gy", "gz")]
    qd = [G.input(f"qd{i}") for i in range(n)]
    one, zero = sp.Integer(1), sp.Integer(0)
    eye = [[one if a == b else zero for b in range(3)] for a in range(3)]

    def rot_num(m: np.ndarray) -> list[list[Any]]:
        return [[_number(m[a, b], SNAP) for b in range(3)] for a in range(3)]

    def matmul(A: list[list[Any]], B: list[list[Any]]) -> list[list[Any]]:
        return [[G.let(sum((A[a][m] * B[m][b] for m in range(3)), zero)) for b in range(3)] for a in range(3)]

    def matvec(A: list[list[Any]], v: list[Any]) -> list[Any]:
        return [G.let(sum((A[a][m] * v[m] for m in range(3)), zero)) for a in range(3)]

    # kinematics: link -> (R, p, chain of moving ancestor joints (k, kind, world axis, world origin))
    frames: dict[str, tuple[list[list[Any]], list[Any], list[tuple[int, str, list[Any], list[Any]]]]] = {
        tree.root: (eye, [zero, zero, zero], [])}
    inputs: dict[str, tuple[Any, Any, Any]] = {}
    for j in tree.joints:
        R, p, chain = frames[j.parent]
        t_o = [_number(v) for v in j.origin[:3, 3]]
        r_o = j.origin[:3, :3]
        pj = [G.let(p[a] + sum((R[a][m] * t_o[m] for m in range(3)), zero)) for a in range(3)]
        if j.kind == "fixed":
            frames[j.child] = (matmul(R, rot_num(r_o)), pj, chain)
            continue
        k = index[j.name]
        a_vec = j.axis
        z = matvec(R, [_number(v, SNAP) for v in r_o @ a_vec])  # world axis (turning about it keeps it)
        if j.kind == "prismatic":
            x = G.input(f"x{k}", (k, TIME))
            G.base[x] = {k: one, TIME: qd[k]}
            inputs[j.name] = (None, None, x)
            Rc = matmul(R, rot_num(r_o))
            pc = [G.let(pj[a] + z[a] * x) for a in range(3)]
        else:
            c = G.input(f"c{k}", (k, TIME))
            s = G.input(f"s{k}", (k, TIME))
            G.base[c] = {k: -s, TIME: -s * qd[k]}
            G.base[s] = {k: c, TIME: c * qd[k]}
            inputs[j.name] = (c, s, None)
            K = _skew(a_vec)
            A, B, C = r_o @ (np.eye(3) + K @ K), -r_o @ (K @ K), r_o @ K  # R_o Rot(a) = A + c B + s C
            local = [[_number(A[m, b], SNAP) + c * _number(B[m, b], SNAP) + s * _number(C[m, b], SNAP)
                      for b in range(3)] for m in range(3)]
            Rc = matmul(R, local)
            pc = pj
        frames[j.child] = (Rc, pc, chain + [(k, j.kind, z, pj)])

    # energies: M from the Jacobians' bilinear form, V from the centres of mass
    m_terms: dict[tuple[int, int], list[Any]] = {}
    V = zero
    for link in tree.links:
        ine = tree.inertials.get(link)
        R, p, chain = frames[link]
        if ine is None or ine.mass == 0.0 or not chain:
            continue  # massless, or fixed to the ground (constant energy)
        mass = _number(ine.mass)
        com = [G.let(p[a] + sum((R[a][m] * _number(ine.com[m]) for m in range(3)), zero)) for a in range(3)]
        scale = float(np.max(np.abs(ine.inertia))) if ine.inertia.size else 0.0
        inertia = [[_number(ine.inertia[a, b], SNAP * scale) for b in range(3)] for a in range(3)]
        U = [[G.let(sum((inertia[a][m] * R[b][m] for m in range(3)), zero)) for b in range(3)] for a in range(3)]
        Iw = [[zero] * 3 for _ in range(3)]
        for a in range(3):
            for b in range(a, 3):
                Iw[a][b] = Iw[b][a] = G.let(sum((R[a][m] * U[m][b] for m in range(3)), zero))
        cols: list[tuple[int, list[Any], list[Any] | None, list[Any] | None]] = []
        for k, kind, z, o in chain:
            if kind == "prismatic":
                cols.append((k, z, None, None))
                continue
            dd = [G.let(com[a] - o[a]) for a in range(3)]
            jv = [G.let(z[1] * dd[2] - z[2] * dd[1]), G.let(z[2] * dd[0] - z[0] * dd[2]),
                  G.let(z[0] * dd[1] - z[1] * dd[0])]
            w = [G.let(sum((Iw[a][b] * z[b] for b in range(3)), zero)) for a in range(3)]
            cols.append((k, jv, z, w))
        for i1, (ka, jva, za, wa) in enumerate(cols):
            for kb, jvb, zb, wb in cols[i1:]:
                term = mass * sum((jva[a] * jvb[a] for a in range(3)), zero)
                if za is not None and wb is not None:
                    term = term + sum((za[a] * wb[a] for a in range(3)), zero)
                m_terms.setdefault((min(ka, kb), max(ka, kb)), []).append(G.let(term))
        V = V - mass * sum((gvec[a] * com[a] for a in range(3)), zero)
    Mnode = {key_: G.let(sp.Add(*terms)) for key_, terms in m_terms.items()}

    def M(a: int, b: int) -> Any:
        return Mnode.get((min(a, b), max(a, b)), zero)

    # Euler-Lagrange: p = dT/dqd = M qd; d/dt p - dT/dq + dV/dq = tau  (at qdd = 0: Mdot qd - dT/dq + g)
    # Mdot qd = d/dt (M qd) at fixed qd: one forward sweep along the motion (the pseudo-coordinate TIME,
    # with d c_k/dt = -s_k qd_k, d s_k/dt = c_k qd_k, d x_k/dt = qd_k); dT/dq and dV/dq: one reverse sweep each.
    momentum = [G.let(sum((M(a, b) * qd[b] for b in range(n)), zero)) for a in range(n)]
    T = G.let(sum((momentum[a] * qd[a] for a in range(n)), zero) / 2)
    Vn = G.let(V)
    mdot_qd = [G.dsym(momentum[a], TIME) if not momentum[a].is_Number else zero for a in range(n)]

    def by_coordinate(grad: dict[Any, Any]) -> list[Any]:
        out = []
        for i, name in enumerate(tree.coordinates):
            c, s, x = inputs[name]
            if x is not None:
                out.append(grad.get(x, zero))
            else:  # theta enters through (cos, sin): d/dtheta = -sin d/dcos + cos d/dsin
                out.append(G.let(-s * grad.get(c, zero) + c * grad.get(s, zero)))
        return out

    dT_dq = by_coordinate(G.gradient(T))
    grav = by_coordinate(G.gradient(Vn))
    cqd = [G.let(mdot_qd[a] - dT_dq[a]) for a in range(n)]

    # the frames: every link origin, every moving joint's world axis and origin (for point Jacobians)
    axes = {k: (z, o) for link in tree.links for k, _, z, o in frames[link][2]}
    chains = {link: [k for k, _, _, _ in frames[link][2]] for link in tree.links}

    lines = ["# generated by dynval.references.lagrange: do not edit", "import numpy as np", "",
             f"KEY = {key!r}", f"COORDINATES = {list(tree.coordinates)!r}", f"KINDS = {list(tree.kinds)!r}", ""]

    rows: dict[str, int] = {}
    shapes: dict[str, tuple[tuple[int, ...], ...]] = {}

    def function(name: str, inputs: str, doc: str, outputs: list[tuple[str, Any]],
                 arrays: dict[str, tuple[int, ...]], mirrors: dict[str, list[str]] | None = None) -> list[str]:
        """The source of one function: its inputs, then ``arrays`` (name -> shape without the samples), W."""
        code, used, rows[name] = _Printer(G).program(outputs, mirrors)
        shapes[name] = tuple(arrays.values())
        out = [f"def {name}({inputs}, {', '.join(arrays)}, W):", f'    """{doc}"""']
        for i in range(n):
            out += [f"    {arr}{i} = {arr}[{i}]" for arr in ("c", "s", "x", "qd") if f"{arr}{i}" in used]
        out += [f"    {v} = float(g[{a}])" for a, v in enumerate(("gx", "gy", "gz")) if v in used]
        return out + code

    outs, mirrors = [], {}
    for a in range(n):
        for b in range(a, n):
            outs.append((f"M[{a}, {b}]", M(a, b)))
            if a != b:
                mirrors[f"M[{a}, {b}]"] = [f"M[{b}, {a}]"]
        outs += [(f"Cqd[{a}]", cqd[a]), (f"G[{a}]", grav[a])]
    lines += function("dynamics", "c, s, x, qd, g", "M (n, n, N), C qd (n, N), g(q) (n, N) (see generate_source).",
                      outs, {"M": (n, n), "Cqd": (n,), "G": (n,)}, mirrors) + [""]
    kin = [(f"P[{i}, {a}]", frames[link][1][a]) for i, link in enumerate(tree.links) for a in range(3)]
    kin += [(f"{arr}[{k}, {a}]", vec[a]) for k in range(n) for a in range(3)
            for arr, vec in (("Z", axes[k][0]), ("O", axes[k][1]))]
    lines += function("kinematics", "c, s, x",
                      "Link origins P (links, 3, N), coordinate axes Z and joint origins O (n, 3, N), world, m.",
                      kin, {"P": (len(tree.links), 3), "Z": (n, 3), "O": (n, 3)})
    lines += ["", f"LINKS = {list(tree.links)!r}", f"CHAINS = {chains!r}", f"POINTS = {list(points)!r}"]
    if points:
        lines += [""] + _points_source(G, frames, points, n, function)
    lines += ["", f"ROWS = {rows!r}", f"SHAPES = {shapes!r}"]
    return "\n".join(lines) + "\n"


def _points_source(G: _Graph, frames: dict, points: tuple[str, ...], n: int, function) -> list[str]:
    """The ``points`` function of :func:`generate_source` (position, rotation, Jacobian, convective
    acceleration of each point link's origin)."""
    outputs: list[tuple[str, Any]] = []
    for i, link in enumerate(points):
        R, p, _ = frames[link]
        for a in range(3):
            pa = p[a]
            outputs.append((f"P[{i}, {a}]", pa))
            for b in range(3):
                outputs.append((f"R[{i}, {a}, {b}]", R[a][b]))
            for k in range(n):
                outputs.append((f"J[{i}, {a}, {k}]", G.let(G.d(pa, k))))
            velocity = G.let(G.d(pa, TIME))  # J qd: d/dt along the motion at fixed qd
            outputs.append((f"A[{i}, {a}]", G.let(G.d(velocity, TIME))))  # qd^T (d J/dq) qd
    m = len(points)
    return function("points", "c, s, x, qd", "Point links' origins: P (np, 3, N), R (np, 3, 3, N), J (np, 3, n, N), "
                    "A (np, 3, N); world, SI.", outputs, {"P": (m, 3), "R": (m, 3, 3), "J": (m, 3, n), "A": (m, 3)})


# --------------------------------------------------------------------------------------------------
# Printing: the graph as a straight-line program of single floating-point operations
# --------------------------------------------------------------------------------------------------

#: The numpy functions the printed program calls (each with its result array as last argument; ``**k``, k > 2, is
#: ``_pow(x, k, out)``, what numpy's ``x**k`` calls).
_UFUNCS = {"+": "_add", "-": "_sub", "*": "_mul", "neg": "_neg", "**2": "_sq", "**": "_pow"}
#: ... bound to local names at the start of the program (a local's lookup is the cheapest).
_UFUNC_LINE = "    _add, _sub, _mul, _neg, _sq, _pow = np.add, np.subtract, np.multiply, np.negative, np.square, np.power"


class _Printer:
    """The graph's nodes as numpy code that performs exactly the floating-point operations their sympy
    expressions did when printed one node per line (each Add and Mul evaluated left to right, as Python
    evaluates ``a + b + c`` and ``c*a*b``), so every output has the same bits, with fewer operations:

    * signs are carried, not computed: a value is an operand and a sign, ``(-1)*x`` costs nothing and
      ``a + (-c)*x`` is printed ``a - c*x`` (IEEE negation is exact and rounding is symmetric, so
      ``(-u)*v == -(u*v)``, ``a + (-u) == a - u`` and ``-a + u == u - a`` bit for bit, signed zeros
      included; a sum is never carried negative: ``-a - u`` is ``(-a) - u``, since ``-(a + u)`` would
      be -0 where the sum is +0);
    * every binary operation is computed once: the same operation on the same operands (either order for
      ``+`` and ``*``, which commute exactly) anywhere in the program is shared;
    * every operation is one numpy call writing into a preallocated array (``_mul(a, b, w3)``, numpy's ``out``):
      a row of one scratch array ``_W`` (rows reused once their value is dead, the most recently freed first, so
      that they are still in the CPU cache), or the output row it is the value of. No temporaries are allocated,
      and a block of samples touches only the rows live at once (``x**2`` is ``np.square``, what numpy's
      ``x**2`` calls; an operation whose result array is one of its operands is elementwise in place, exact).

    Operands are ``(ref, negative)``: ref an input name, a number's repr, or an operation's index.
    """

    def __init__(self, G: _Graph) -> None:
        self.G = G
        self.env: dict[Any, tuple[Any, bool]] = {}
        self.ops: list[tuple[str, Any, Any]] = []
        self.index: dict[tuple[str, Any, Any], int] = {}

    def _op(self, op: str, a: Any, b: Any) -> int:
        key = (op, *sorted((a, b), key=repr)) if op in ("+", "*") else (op, a, b)
        hit = self.index.get(key)
        if hit is None:
            hit = self.index[key] = len(self.ops)
            self.ops.append((op, a, b))
        return hit

    def operand(self, e: Any) -> tuple[Any, bool]:
        """The operand of an expression of nodes and inputs (its operations recorded)."""
        if e.is_Symbol:
            if e not in self.env:
                self.env[e] = self.operand(self.G.defs[e]) if e in self.G.defs else (e.name, False)
            return self.env[e]
        if e.is_Number:
            v = int(e) if e.is_Integer else float(e)
            return (repr(abs(v)), v < 0)
        if e.is_Mul:
            ref, neg = self.operand(e.args[0])
            for factor in e.args[1:]:
                r, n = self.operand(factor)
                neg ^= n
                if ref == "1":
                    ref = r
                elif r != "1":
                    ref = self._op("*", ref, r)
            return ref, neg
        if e.is_Add:
            ref, neg = self.operand(e.args[0])
            for term in e.args[1:]:
                r, n = self.operand(term)
                if not neg:
                    ref = self._op("-" if n else "+", ref, r)  # a - u, a + u
                elif not n:
                    ref = self._op("-", r, ref)  # -a + u = u - a
                else:  # -a - u: (-a) - u, not -(a + u), which has the other sign where a + u is exactly 0
                    ref = self._op("-", self._op("neg", ref, None), r)
                neg = False
            return ref, neg
        if e.is_Pow and e.exp.is_Integer and e.exp > 0:
            ref, neg = self.operand(e.base)
            if neg and int(e.exp) % 2:
                ref = self._op("neg", ref, None)
            return self._op(f"**{int(e.exp)}", ref, None), False
        raise TypeError(f"lagrange: cannot print {type(e).__name__}")  # a generator bug

    def program(self, outputs: list[tuple[str, Any]], mirrors: dict[str, list[str]] | None = None
                ) -> tuple[list[str], set[str], int]:
        """Code computing the outputs ``(target, expression)``, targets being rows (contiguous 1-d arrays of the
        samples, e.g. ``M[0, 1]``) that the code writes (zero outputs are skipped); ``mirrors[target]``: rows
        that get a copy of ``target``'s value. Returns the lines (they use ``np``, and ``W``: scratch rows of
        the samples), the input names they read and the scratch rows they need."""
        finals = [(target, self.operand(e)) for target, e in outputs if e != 0]
        need: set[int] = set()
        stack = [ref for _, (ref, _) in finals if isinstance(ref, int)]
        while stack:
            i = stack.pop()
            if i not in need:
                need.add(i)
                stack += [r for r in self.ops[i][1:] if isinstance(r, int)]
        order = sorted(need)  # operations are recorded after their operands: this order computes them first
        last: dict[int, int] = {}  # operation -> the position of its last user
        for at, i in enumerate(order):
            for r in self.ops[i][1:]:
                if isinstance(r, int):
                    last[r] = at
        home: dict[int, str] = {}  # operation -> the output row it is computed into
        after: dict[int, list[str]] = {}  # operation -> lines assigning outputs its value, once computed
        tail: list[str] = []  # outputs that are inputs or numbers
        inputs: set[str] = set()

        def text(ref: Any) -> str:
            if isinstance(ref, int):
                return home.get(ref) or f"w{slot[ref]}"
            if ref[0].isalpha():
                inputs.add(ref)
            return ref

        for target, (ref, neg) in finals:
            if not isinstance(ref, int):
                tail.append(f"    {target}[...] = {'-' if neg else ''}{text(ref)}")
            elif not neg and ref not in home:
                home[ref] = target
            else:
                after.setdefault(ref, []).append((target, neg))
        slot: dict[int, int] = {}
        free: list[int] = []
        rows = 0
        lines: list[str] = []
        for at, i in enumerate(order):
            op, a, b = self.ops[i]
            args = [text(r) for r in (a, b) if r is not None]
            power = op.startswith("**") and op != "**2"  # np.power: never in place (its loops are not exact)
            if power:
                args.append(op[2:])
            dead = [slot[r] for r in dict.fromkeys((a, b)) if isinstance(r, int) and r in slot and last[r] == at]
            if not power:
                free += dead  # operands dead after this operation: their rows may hold its result
            if i not in home:
                if free:
                    slot[i] = free.pop()
                else:
                    slot[i], rows = rows, rows + 1
            if power:
                free += dead
            lines.append(f"    {_UFUNCS['**' if power else op]}({', '.join(args)}, {text(i)})")
            for target, neg in after.pop(i, []):
                lines.append(f"    _neg({text(i)}, {target})" if neg else f"    np.copyto({target}, {text(i)})")
            if i in slot and last.get(i, -1) <= at:
                free.append(slot[i])  # used by outputs only (copied now)
        lines += tail
        for target, _ in finals:
            lines += [f"    np.copyto({m}, {target})" for m in (mirrors or {}).get(target, [])]
        head = [_UFUNC_LINE] + (["    " + ", ".join(f"w{k}" for k in range(rows)) + ", = W"] if rows else [])
        return head + lines, inputs, rows
