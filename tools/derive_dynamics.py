"""Derive the 3R arm's closed-form dynamics with SymPy and write ``pitchbot/arm/closed_form.py``.

Run from the repository root (a few seconds); the output is deterministic, and
``tests/test_closed_form_generated.py`` regenerates it and compares byte for byte::

    python tools/derive_dynamics.py                      # rewrites src/pitchbot/arm/closed_form.py
    python tools/derive_dynamics.py --output /tmp/cf.py  # writes elsewhere (the test does this)
    python tools/derive_dynamics.py --fit-sincos         # prints the sincos coefficients (a minute)

Derivation (Siciliano et al., *Robotics: Modelling, Planning and Control*, 2009, §2.8, §7.3):

* DH frames A_i = Rz(θ_i)·Tx(a_i)·Rx(α_i) with α = (π/2, 0, 0), a = (0, a2, a3), d = 0.
* Body i: centre of mass ``com[i]`` and inertia ``inertia[i]`` about it, in frame i
  (conventions of :mod:`pitchbot.arm.params`).
* B(q) = Σ_i m_i J_Pᵀ J_P + J_Oᵀ R_i I_i R_iᵀ J_O (eq. 7.32), plus the rotors:
  T_rotor,i = ½ I_mi (z_{i-1}·ω_{i-1} + k_ri q̇_i)² (eq. 7.27 restricted to the spin axis).
* U(q) = −Σ_i m_i g0ᵀ p_Ci with g0 = (0, 0, −g); g(q) = ∂U/∂q (eq. 7.39).
* Christoffel symbols c_ijk = ½(∂b_ij/∂q_k + ∂b_ik/∂q_j − ∂b_jk/∂q_i) (eq. 7.45).

The trigonometric functions are first kept as polynomial variables, c_i = cos q_i and
s_i = sin q_i, and every polynomial is reduced modulo s_i² + c_i² − 1. The result is then
rewritten as a Fourier sum Σ coeff·cos/sin(a·q2 + b·q3) (product-to-sum, ``TR8``). Both forms
are canonical, so the coefficients can be read off.

Each distinct coefficient (a polynomial in the design parameters, up to a rational factor)
becomes one *lumped parameter* p[k], computed once per design by ``lumped_parameters``. q1
drops out, because z0 is both joint axis 1 and the direction of gravity. The per-state
expressions then involve only p, the harmonics (built from sin and cos of q2 and q3 by
angle-sum formulas) and the joint rates. ∂B/∂q_k comes from differentiating the Fourier
form. ``sympy.cse`` then simplifies B, ∂B/∂q and g. The outputs (C, C·q̇, τ) are written in
terms of these and get a second CSE pass without expansion, which keeps Ḃ·q̇ factored.

The output module also holds the numba kernels (loops over a batch), written here as a
template, so that numba's on-disk cache, which is keyed on the source file, is invalidated
whenever this generator rewrites the file.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import textwrap
from collections.abc import Callable

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

OUT = pathlib.Path(__file__).resolve().parent.parent / "src" / "pitchbot" / "arm" / "closed_form.py"

c1, s1, c2, s2, c3, s3 = sp.symbols("c1 s1 c2 s2 c3 s3")
TRIG = (c1, s1, c2, s2, c3, s3)
PAIRS = ((s1, c1), (s2, c2), (s3, c3))
a2, a3, grav = sp.symbols("a2 a3 gravity")
m = sp.symbols("m0:3")
cx = [sp.symbols(f"r{i}_0:3") for i in range(3)]  # com[i]
Iname = ("xx", "xy", "xz", "yy", "yz", "zz")
Isym = [{n: sp.Symbol(f"I{i}_{n}") for n in Iname} for i in range(3)]
Im = sp.symbols("Im0:3")
kr = sp.symbols("kr0:3")

# how each design symbol is read from ArmParams arrays in the generated numpy code
SOURCE = {a2: "a2", a3: "a3", grav: "gravity"}
for i in range(3):
    SOURCE[m[i]] = f"mass[..., {i}]"
    SOURCE[Im[i]] = f"rotor_inertia[..., {i}]"
    SOURCE[kr[i]] = f"gear_ratio[..., {i}]"
    for j in range(3):
        SOURCE[cx[i][j]] = f"com[..., {i}, {j}]"
    for n in Iname:
        r, c = "xyz".index(n[0]), "xyz".index(n[1])
        SOURCE[Isym[i][n]] = f"inertia[..., {i}, {r}, {c}]"
DESIGN = tuple(SOURCE)


def reduce_trig(e: sp.Expr) -> sp.Expr:
    """Canonical form of a polynomial in c_i, s_i modulo s_i² + c_i² = 1."""
    poly = sp.Poly(sp.expand(e), *TRIG)
    out = sp.Integer(0)
    for monom, coeff in poly.terms():
        term = coeff
        for (s, c), (es, ec) in zip(PAIRS, ((monom[1], monom[0]), (monom[3], monom[2]), (monom[5], monom[4]))):
            term = term * s ** (es % 2) * c ** ec * (1 - c**2) ** (es // 2)
        out += term
    return sp.expand(out)


def d_dq(e: sp.Expr, k: int) -> sp.Expr:
    """∂e/∂q_k for e a polynomial in c_i, s_i (dc/dq = −s, ds/dq = c)."""
    s, c = PAIRS[k]
    return reduce_trig(sp.diff(e, c) * (-s) + sp.diff(e, s) * c)


x2, x3 = sp.symbols("x2 x3", real=True)  # q2, q3 in the Fourier form


def to_fourier(e: sp.Expr) -> sp.Expr:
    """Rewrite a reduced polynomial in c2, s2, c3, s3 as Σ coeff·cos/sin(a·q2 + b·q3).

    Products of sines and cosines become sums (sympy's TR8); this basis has the fewest terms
    (B11, for instance, needs only 2q2, 2q2 + q3, 2q2 + 2q3 and q3), and its derivatives stay in it.
    """
    from sympy.simplify.fu import TR8

    e = sp.expand(e).subs({c2: sp.cos(x2), s2: sp.sin(x2), c3: sp.cos(x3), s3: sp.sin(x3)})
    terms = sp.Add.make_args(sp.expand(e))
    out = sp.Integer(0)
    for t in terms:  # term by term: TR8 on one monomial is quick
        out += sp.expand(TR8(t))
    return sp.expand(out)


def harmonic(atom: sp.Expr) -> tuple[str, int, int, int]:
    """('cos' | 'sin', a, b, sign) with atom = sign·trig(a·q2 + b·q3), a > 0 or (a = 0, b > 0)."""
    arg = sp.expand(atom.args[0])
    a, b = int(arg.coeff(x2)), int(arg.coeff(x3))
    assert sp.expand(arg - a * x2 - b * x3) == 0, atom
    sign = 1
    if a < 0 or (a == 0 and b < 0):
        a, b = -a, -b
        sign = -1 if isinstance(atom, sp.sin) else 1
    return ("cos" if isinstance(atom, sp.cos) else "sin"), a, b, sign


def basis_name(kind: str, a: int, b: int) -> str:
    return f"{kind[0]}{a}{'m' if b < 0 else ''}{abs(b)}"


def basis_definitions() -> dict[str, tuple[str, list[str]]]:
    """Source line and dependencies of every harmonic cos/sin(a·q2 + b·q3), a ≤ 2, |b| ≤ 2,
    from c2, s2, c3, s3 by double-angle and angle-sum formulas."""
    defs: dict[str, tuple[str, list[str]]] = {
        "c10": ("c2", []), "s10": ("s2", []), "c01": ("c3", []), "s01": ("s3", []),
        "c20": ("c2 * c2 - s2 * s2", []), "s20": ("2.0 * s2 * c2", []),
        "c02": ("c3 * c3 - s3 * s3", []), "s02": ("2.0 * s3 * c3", []),
    }
    for a in (1, 2):
        for b in (-2, -1, 1, 2):
            ca, sa = basis_name("cos", a, 0), basis_name("sin", a, 0)
            cb, sb = basis_name("cos", 0, abs(b)), basis_name("sin", 0, abs(b))
            # cos(A ± B) = cA cB ∓ sA sB, sin(A ± B) = sA cB ± cA sB
            op1, op2 = ("-", "+") if b > 0 else ("+", "-")
            ref = [ca, sa, cb, sb]
            defs[basis_name("cos", a, b)] = (f"{ca} * {cb} {op1} {sa} * {sb}", ref)
            defs[basis_name("sin", a, b)] = (f"{sa} * {cb} {op2} {ca} * {sb}", ref)
    return defs


BASIS = basis_definitions()


def basis_symbols(e: sp.Expr) -> sp.Expr:
    """Replace each cos/sin atom by its basis symbol (with the sign of the normalisation)."""
    rep = {}
    for atom in e.atoms(sp.cos, sp.sin):
        kind, a, b, sign = harmonic(atom)
        rep[atom] = sign * sp.Symbol(basis_name(kind, a, b))
    return e.xreplace(rep)


def rz(c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def derive() -> tuple[sp.Matrix, sp.Expr]:
    """B(q) and U(q) as reduced polynomials in the trig variables."""
    rx = [sp.Matrix([[1, 0, 0], [0, 0, -1], [0, 1, 0]]), sp.eye(3), sp.eye(3)]
    a = [0, a2, a3]
    cs = [(c1, s1), (c2, s2), (c3, s3)]
    R = [sp.eye(3)]
    o = [sp.zeros(3, 1)]
    for i in range(3):
        Rz = rz(*cs[i])
        o.append(o[i] + R[i] * Rz * sp.Matrix([a[i], 0, 0]))
        R.append(R[i] * Rz * rx[i])
    z = [Ri[:, 2] for Ri in R]
    B = sp.zeros(3, 3)
    U = sp.Integer(0)
    for i in range(3):
        p = o[i + 1] + R[i + 1] * sp.Matrix(cx[i])
        JP = sp.zeros(3, 3)
        JO = sp.zeros(3, 3)
        for j in range(i + 1):
            JP[:, j] = z[j].cross(p - o[j])
            JO[:, j] = z[j]
        I_i = sp.Matrix(3, 3, lambda r, c, i=i: Isym[i]["".join(sorted("xyz"[r] + "xyz"[c], key="xyz".index))])
        B += m[i] * JP.T * JP + JO.T * (R[i + 1] * I_i * R[i + 1].T) * JO
        JR = sp.zeros(3, 3)  # rotor of motor i+1, on link i
        for j in range(i):
            JR[:, j] = z[j]
        JR[:, i] = kr[i] * z[i]
        spin = z[i].T * JR
        B += Im[i] * spin.T * spin
        U += grav * m[i] * p[2]
    B = B.applyfunc(reduce_trig)
    U = reduce_trig(U)
    for e in list(B) + [U]:
        if e.has(c1) or e.has(s1):
            raise AssertionError("q1 should drop out of B and U for this arm")
    return B, U


class Lumper:
    """Map each distinct coefficient (up to a rational factor) to a lumped parameter p[k]."""

    def __init__(self) -> None:
        self.exprs: list[sp.Expr] = []
        self.index: dict[sp.Expr, int] = {}
        self.P = sp.symbols("P0:200")

    def lump(self, e: sp.Expr) -> sp.Expr:
        """e in Fourier form → Σ rational·p_k·harmonic."""
        atoms = sorted(e.atoms(sp.cos, sp.sin), key=sp.default_sort_key)
        parts = sp.collect(sp.expand(e), atoms, evaluate=False)
        out = sp.Integer(0)
        for monom, coeff in parts.items():
            coeff = sp.expand(coeff)
            if coeff == 0:
                continue
            assert not coeff.has(x2) and not coeff.has(x3), (monom, coeff)
            content, prim = sp.Poly(coeff, *DESIGN).primitive()
            if prim.LC() < 0:
                content, prim = -content, -prim
            key = prim.as_expr()
            if key not in self.index:
                self.index[key] = len(self.exprs)
                self.exprs.append(key)
            out += content * self.P[self.index[key]] * monom
        return out


class Printer(PythonCodePrinter):
    """Python source that numba and numpy both accept: no ``**`` for small powers, floats."""

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        b, e = expr.as_base_exp()
        if e.is_Integer and 2 <= int(e) <= 4:
            return "*".join([self.parenthesize(b, sp.printing.precedence.PRECEDENCE["Mul"])] * int(e))
        return super()._print_Pow(expr, rational=rational)

    def _print_Rational(self, expr: sp.Rational) -> str:
        return repr(float(expr))

    def _print_Integer(self, expr: sp.Integer) -> str:
        return repr(float(expr))  # a bare 0 in a returned tuple must be a float for numba

    _print_Zero = _print_One = _print_NegativeOne = _print_Integer

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        name = expr.name
        if name.startswith("P") and name[1:].isdigit():
            return f"p[{name[1:]}]"
        return name


def emit_function(name: str, args: str, pre: list[tuple[sp.Symbol, sp.Expr]], outputs: list[sp.Expr],
                  doc: str) -> tuple[str, int]:
    """A function computing ``outputs``; returns (source, operation count).

    ``pre`` are named polynomial intermediates (entries of B, ∂B/∂q_k, g): they are expanded
    and share one CSE pass. ``outputs`` are written in terms of them and get a second CSE
    pass without expansion, which keeps products such as Ḃ·q̇ factored.
    """
    pr = Printer()
    lines = [f"def {name}({args}):", f'    """{doc}"""']
    ops = 0
    used = set()
    for e in [v for _, v in pre] + list(outputs):
        used |= {str(x) for x in sp.sympify(e).free_symbols if str(x) in BASIS}
    needed: list[str] = []

    def need(n: str) -> None:
        for d in BASIS[n][1]:
            need(d)
        if n not in needed:
            needed.append(n)

    for n in sorted(used):
        need(n)
    for n in needed:
        src = BASIS[n][0]
        if src != n and n not in ("c10", "s10", "c01", "s01"):
            lines.append(f"    {n} = {src}")
            ops += 2 if "*" in src else 0
        elif n in ("c10", "s10", "c01", "s01"):
            lines.append(f"    {n} = {src}")
    if pre:
        subs, red = sp.cse([sp.expand(e) for _, e in pre], symbols=sp.numbered_symbols("x"),
                           optimizations="basic")
        for s, v in subs:
            lines.append(f"    {s} = {pr.doprint(v)}")
        for (sym, _), v in zip(pre, red):
            lines.append(f"    {sym} = {pr.doprint(v)}")
        ops += sum(sp.count_ops(v) for _, v in subs) + sum(sp.count_ops(v) for v in red)
    subs, red = sp.cse(outputs, symbols=sp.numbered_symbols("w"), optimizations="basic")
    for s, v in subs:
        lines.append(f"    {s} = {pr.doprint(v)}")
    lines.append("    return (" + ", ".join(pr.doprint(v) for v in red) + ",)")
    ops += sum(sp.count_ops(v) for _, v in subs) + sum(sp.count_ops(v) for v in red)
    return "\n".join(lines) + "\n", int(ops)


def fit_sincos(nodes: int = 200, iterations: int = 60) -> tuple[list[float], list[float]]:
    """Minimax coefficients S1…S6, C1…C6 of the generated ``sincos`` (about a minute, mpmath).

    sin r = r + r·u·S(u) and cos r = 1 − u/2 + u²·C(u), u = r² ∈ [0, (π/4)²], S and C of
    degree 5. Each is a weighted least-squares fit on ``nodes`` Chebyshev nodes (weight u for
    S, the error of sin relative to r; u² for C, the absolute error of cos) at 200 bits, then
    Lawson's iteration (reweighting every node by its error) towards the equal-ripple minimax
    fit. Returns the coefficients rounded to float64, lowest power first.
    """
    import mpmath as mp

    mp.mp.prec = 200
    top = (mp.pi / 4) ** 2
    xs = [top / 2 * (1 - mp.cos(mp.pi * (i + mp.mpf(1) / 2) / nodes)) for i in range(nodes)]

    def fit(f: Callable[[mp.mpf], mp.mpf], w: Callable[[mp.mpf], mp.mpf]) -> list[float]:
        ys, ws = [f(x) for x in xs], [w(x) ** 2 for x in xs]
        lawson = [mp.mpf(1)] * nodes
        for _ in range(iterations):
            a, b = mp.matrix(6, 6), mp.matrix(6, 1)
            for x, y, wt, lw in zip(xs, ys, ws, lawson):
                pw = [x**j for j in range(6)]
                for i in range(6):
                    b[i] += wt * lw * pw[i] * y
                    for j in range(6):
                        a[i, j] += wt * lw * pw[i] * pw[j]
            c = mp.lu_solve(a, b)
            err = [abs(w(x) * (sum(c[j] * x**j for j in range(6)) - y)) for x, y in zip(xs, ys)]
            total = sum(lw * e for lw, e in zip(lawson, err))
            lawson = [lw * e / total for lw, e in zip(lawson, err)]
        return [float(c[j]) for j in range(6)]

    def sin_part(u: mp.mpf) -> mp.mpf:
        return (mp.sin(mp.sqrt(u)) / mp.sqrt(u) - 1) / u

    def cos_part(u: mp.mpf) -> mp.mpf:
        return (mp.cos(mp.sqrt(u)) - 1 + u / 2) / u**2

    return fit(sin_part, lambda u: u), fit(cos_part, lambda u: u * u)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", type=pathlib.Path, default=OUT,
                    help=f"where to write the module (default: {OUT.relative_to(OUT.parents[3])})")
    ap.add_argument("--fit-sincos", action="store_true",
                    help="print the minimax coefficients of the generated sincos (fit_sincos) and exit")
    args = ap.parse_args(argv)
    if args.fit_sincos:
        s, c = fit_sincos()
        for name, coeffs in (("S", s), ("C", c)):
            for i, v in enumerate(coeffs):
                print(f'{name}{i + 1} = float.fromhex("{v.hex()}")')
        return
    out = args.output
    B, U = derive()
    g = [d_dq(U, k) for k in range(3)]
    L = Lumper()
    BP = B.applyfunc(lambda e: L.lump(to_fourier(e)))
    UP = L.lump(to_fourier(U))
    X = (None, x2, x3)

    def dF(e: sp.Expr, k: int) -> sp.Expr:  # ∂/∂q_k of a Fourier-form expression (q1 absent)
        return sp.Integer(0) if k == 0 else sp.expand(sp.diff(e, X[k]))

    gP = [dF(UP, k) for k in range(3)]
    assert all(sp.expand(gP[k] - L.lump(to_fourier(g[k]))) == 0 for k in range(3))
    dB = [BP.applyfunc(lambda e, k=k: dF(e, k)) for k in range(3)]
    BP, UP = BP.applyfunc(basis_symbols), basis_symbols(UP)
    gP = [basis_symbols(e) for e in gP]
    dB = [m.applyfunc(basis_symbols) for m in dB]
    assert dB[0] == sp.zeros(3, 3)
    dq = sp.symbols("dq1 dq2 dq3")
    ddq = sp.symbols("ddq1 ddq2 ddq3")
    # named intermediates: b_ij = B_ij, d{k}_ij = ∂B_ij/∂q_k (k = 2, 3), g_i
    up = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
    sym_b = {ij: sp.Symbol(f"b{ij[0] + 1}{ij[1] + 1}") for ij in up}
    sym_d = {(k, ij): sp.Symbol(f"d{k + 1}_{ij[0] + 1}{ij[1] + 1}") for k in (1, 2) for ij in up}
    sym_g = [sp.Symbol(f"g{i + 1}") for i in range(3)]

    def S(table: dict, i: int, j: int, *k: int) -> sp.Expr:
        key = (i, j) if i <= j else (j, i)
        return table[(*k, key)] if k else table[key]

    def Bs(i: int, j: int) -> sp.Expr:
        return S(sym_b, i, j)

    def Ds(k: int, i: int, j: int) -> sp.Expr:
        return sp.Integer(0) if k == 0 else S(sym_d, i, j, k)

    pre_b = [(sym_b[ij], BP[ij]) for ij in up]
    pre_d = [(sym_d[(k, ij)], dB[k][ij]) for k in (1, 2) for ij in up if dB[k][ij] != 0]
    zero_d = {sym_d[(k, ij)]: 0 for k in (1, 2) for ij in up if dB[k][ij] == 0}
    pre_g = [(sym_g[i], gP[i]) for i in range(3) if gP[i] != 0]
    zero_g = {sym_g[i]: 0 for i in range(3) if gP[i] == 0}
    # Christoffel form, eq. 7.45: C_ij = Σ_k ½(∂b_ij/∂q_k + ∂b_ik/∂q_j − ∂b_jk/∂q_i) q̇_k
    C = sp.Matrix(3, 3, lambda i, j: sum(sp.Rational(1, 2) * (Ds(k, i, j) + Ds(j, i, k) - Ds(i, j, k)) * dq[k]
                                         for k in range(3)))
    # C·q̇ = Ḃ q̇ − ½ ∂(q̇ᵀ B q̇)/∂q, the same sum regrouped
    h = [sum(Ds(k, i, j) * dq[k] * dq[j] for j in range(3) for k in range(3))
         - sp.Rational(1, 2) * sum(Ds(i, j, k) * dq[j] * dq[k] for j in range(3) for k in range(3))
         for i in range(3)]
    zero = {**zero_d, **zero_g}
    C = C.subs(zero)
    h = [sp.sympify(e).subs(zero) for e in h]
    Bddq = [sum(Bs(i, j) * ddq[j] for j in range(3)) for i in range(3)]
    tau = [Bddq[i] + h[i] + sym_g[i].subs(zero) for i in range(3)]
    bias = [h[i] + sym_g[i].subs(zero) for i in range(3)]
    Bu = [Bs(i, j) for i, j in up]
    K = len(L.exprs)

    trig = "p, c2, s2, c3, s3"
    vel = ", dq1, dq2, dq3"
    funcs = [
        emit_function("mass_matrix_terms", trig, pre_b, Bu, "Upper triangle of B: b11, b12, b13, b22, b23, b33."),
        emit_function("coriolis_matrix_terms", trig + vel, pre_d, list(C),
                      "C(q, dq) by Christoffel symbols, row-major c11 … c33."),
        emit_function("coriolis_vector_terms", trig + vel, pre_d, h, "C(q, dq)·dq."),
        emit_function("gravity_terms", trig, pre_g, [sym_g[i].subs(zero) for i in range(3)], "g(q) = dU/dq."),
        emit_function("potential_terms", trig, [], [UP], "U(q)."),
        emit_function("inverse_dynamics_terms", trig + vel + ", ddq1, ddq2, ddq3", pre_b + pre_d + pre_g, tau,
                      "B·ddq + C·dq + g (no friction)."),
        emit_function("forward_terms", trig + vel, pre_b + pre_d + pre_g, Bu + bias,
                      "Upper triangle of B, then C·dq + g."),
    ]

    # lumped parameters: numpy over design batches, with CSE
    pr = Printer()
    used = sorted({s for e in L.exprs for s in e.free_symbols}, key=lambda s: DESIGN.index(s))
    subs, red = sp.cse(L.exprs, symbols=sp.numbered_symbols("y"), optimizations="basic")
    lump_lines = [
        "def lumped_parameters(a2, a3, mass, com, inertia, rotor_inertia, gear_ratio, gravity):",
        '    """Lumped parameters p, shape (..., N_LUMPED), from ArmParams arrays (numpy, batched)."""',
    ]
    for s in used:
        lump_lines.append(f"    {s.name} = {SOURCE[s]}")
    for s, v in subs:
        lump_lines.append(f"    {s} = {pr.doprint(v)}")
    lump_lines.append("    cols = [" + ", ".join(pr.doprint(v) for v in red) + "]")
    lump_lines.append("    shape = np.broadcast_shapes(*(np.shape(c) for c in cols))")
    lump_lines.append("    return np.stack([np.broadcast_to(c, shape) for c in cols], axis=-1).astype(float)")
    lump_src = "\n".join(lump_lines) + "\n"

    header = f'''\
"""Closed-form dynamics of the 3R arm — GENERATED by ``tools/derive_dynamics.py``; do not edit.

Regenerate with ``python tools/derive_dynamics.py``. See that script for the derivation
(Siciliano et al. 2009, eqs. 7.27, 7.32, 7.39, 7.45) and :mod:`pitchbot.arm.dynamics` for
the public, documented API. {K} lumped parameters; operation counts after CSE:
{chr(10).join(f"{f[0].split('(')[0][4:]}: {f[1]}" for f in funcs)}.

Public names, for code that composes its own compiled loops (e.g.
:mod:`pitchbot.throwing.sim`): ``lumped_parameters``; the per-state expressions
``*_terms`` (plain Python, any scalar type) and, with numba, their compiled twins
``*_terms_jit``; ``sincos``, ``sign``, ``ldl_solve`` (compiled with numba); the one-state
kernels ``*_one`` and ``*_into``, ``single_state_kernel`` and the batch kernels ``*_kernel``
(numba only); ``N_LUMPED``, ``MAX_ANGLE``, ``HAVE_NUMBA``.
"""
# ruff: noqa

from __future__ import annotations

import math

import numpy as np

N_LUMPED = {K}
'''
    body = "\n\n".join([lump_src] + [f[0] for f in funcs])
    kernels = "\n".join(emit_kernel(*spec) for spec in KERNEL_SPECS)
    src = header + "\n\n" + body + "\n\n" + KERNELS + "\n" + textwrap.indent(kernels, "    ")
    out.write_text(src, encoding="utf-8")
    print(f"wrote {out} ({K} lumped parameters)")
    for f in funcs:
        print(f"  {f[0].split('(')[0][4:]}: {f[1]} ops")


def emit_kernel(name: str, args: str, doc: str, body: str, friction: bool, hoist: bool) -> str:
    """Source of one batch kernel: blocks of states, trig first, then ``body`` per state.

    With ``hoist`` the loop is written twice, for one shared parameter row (hoisted out of the
    loop) and for one row per state: numba does not unswitch it by itself, and for the long
    expressions of τ and q̈ reloading the row each state costs about a fifth more time. The
    short ones (B, g, U) run as fast with one loop that indexes the row (p[n·0] when shared),
    which numba compiles in half the time.
    """
    fr = "    fs = 0 if viscous.shape[0] == 1 else 1\n" if friction else ""
    head = (f"@_jit\n"
            f"def {name}(p, q, {args}out):\n"
            f'    """{doc}"""\n'
            f"    t = np.empty((6, BLOCK))\n"
            f"    worst = 0.0\n"
            f"    N = q.shape[0]\n")
    if not hoist:
        body = textwrap.indent(textwrap.dedent(body).strip("\n"), " " * 12)
        return (head + fr +
                f"    ps = 0 if p.shape[0] == 1 else 1\n"
                f"    for n0 in range(0, N, BLOCK):\n"
                f"        n1 = min(N, n0 + BLOCK)\n"
                f"        worst = max(worst, trig_block(q, n0, n1, t))\n"
                f"        for n in range(n0, n1):\n"
                f"            i = n - n0\n"
                f"            pn = p[n * ps]\n"
                f"{body}\n"
                f"    return worst\n")
    body = textwrap.indent(textwrap.dedent(body).strip("\n"), " " * 16)
    return (head +
            f"    shared = p.shape[0] == 1\n"
            f"{fr}"
            f"    pn = p[0]\n"
            f"    for n0 in range(0, N, BLOCK):\n"
            f"        n1 = min(N, n0 + BLOCK)\n"
            f"        worst = max(worst, trig_block(q, n0, n1, t))\n"
            f"        if shared:\n"
            f"            for n in range(n0, n1):\n"
            f"                i = n - n0\n"
            f"{body}\n"
            f"        else:\n"
            f"            for n in range(n0, n1):\n"
            f"                i = n - n0\n"
            f"                pn = p[n]\n"
            f"{body}\n"
            f"    return worst\n")


TRIG_ARGS = "pn, t[0, i], t[1, i], t[2, i], t[3, i]"
KERNEL_SPECS = [
    ("mass_matrix_kernel", "", "B for each row of q (N, 3) into out (N, 3, 3); p is (1 or N, N_LUMPED).", f"""
        b11, b12, b13, b22, b23, b33 = mass_matrix_terms_jit({TRIG_ARGS})
        out[n, 0, 0] = b11
        out[n, 0, 1] = b12
        out[n, 0, 2] = b13
        out[n, 1, 0] = b12
        out[n, 1, 1] = b22
        out[n, 1, 2] = b23
        out[n, 2, 0] = b13
        out[n, 2, 1] = b23
        out[n, 2, 2] = b33
    """, False, False),
    ("coriolis_matrix_kernel", "dq, ", "C for each row into out (N, 3, 3).", f"""
        c11, c12, c13, c21, c22, c23, c31, c32, c33 = coriolis_matrix_terms_jit(
            {TRIG_ARGS}, dq[n, 0], dq[n, 1], dq[n, 2])
        out[n, 0, 0] = c11
        out[n, 0, 1] = c12
        out[n, 0, 2] = c13
        out[n, 1, 0] = c21
        out[n, 1, 1] = c22
        out[n, 1, 2] = c23
        out[n, 2, 0] = c31
        out[n, 2, 1] = c32
        out[n, 2, 2] = c33
    """, False, True),
    ("coriolis_vector_kernel", "dq, ", "C·dq for each row into out (N, 3).", f"""
        h1, h2, h3 = coriolis_vector_terms_jit({TRIG_ARGS}, dq[n, 0], dq[n, 1], dq[n, 2])
        out[n, 0] = h1
        out[n, 1] = h2
        out[n, 2] = h3
    """, False, True),
    ("gravity_kernel", "", "g for each row into out (N, 3).", f"""
        g1, g2, g3 = gravity_terms_jit({TRIG_ARGS})
        out[n, 0] = g1
        out[n, 1] = g2
        out[n, 2] = g3
    """, False, False),
    ("potential_kernel", "", "U for each row into out (N,).", f"""
        out[n] = potential_terms_jit({TRIG_ARGS})[0]
    """, False, False),
    ("inverse_dynamics_kernel", "dq, ddq, viscous, coulomb, ",
     "τ for each row into out (N, 3); viscous, coulomb are (1 or N, 3) (zeros: no friction).", f"""
        v1 = dq[n, 0]
        v2 = dq[n, 1]
        v3 = dq[n, 2]
        t1, t2, t3 = inverse_dynamics_terms_jit({TRIG_ARGS}, v1, v2, v3, ddq[n, 0], ddq[n, 1], ddq[n, 2])
        f = n * fs
        out[n, 0] = t1 + viscous[f, 0] * v1 + coulomb[f, 0] * sign(v1)
        out[n, 1] = t2 + viscous[f, 1] * v2 + coulomb[f, 1] * sign(v2)
        out[n, 2] = t3 + viscous[f, 2] * v3 + coulomb[f, 2] * sign(v3)
    """, True, True),
    ("forward_dynamics_kernel", "dq, tau, viscous, coulomb, ",
     "ddq = B⁻¹(τ − C·dq − F − g) for each row, by an L·D·Lᵀ factorisation of the 3×3 B.", f"""
        v1 = dq[n, 0]
        v2 = dq[n, 1]
        v3 = dq[n, 2]
        b11, b12, b13, b22, b23, b33, h1, h2, h3 = forward_terms_jit({TRIG_ARGS}, v1, v2, v3)
        f = n * fs
        r1 = tau[n, 0] - h1 - viscous[f, 0] * v1 - coulomb[f, 0] * sign(v1)
        r2 = tau[n, 1] - h2 - viscous[f, 1] * v2 - coulomb[f, 1] * sign(v2)
        r3 = tau[n, 2] - h3 - viscous[f, 2] * v3 - coulomb[f, 2] * sign(v3)
        x1, x2, x3 = ldl_solve(b11, b12, b13, b22, b23, b33, r1, r2, r3)
        out[n, 0] = x1
        out[n, 1] = x2
        out[n, 2] = x3
    """, True, True),
]


# The batch loops. Plain text, copied verbatim into the output; kept here (not in
# dynamics.py) so numba's cache is invalidated together with the expressions.
KERNELS = textwrap.dedent('''\
    # ---------------------------------------------------------------- numba kernels
    try:
        import numba as _numba
    except ImportError:  # numba is optional: pitchbot.arm.dynamics falls back to numpy
        _numba = None  # type: ignore[assignment]
    HAVE_NUMBA = _numba is not None

    # π/2 split for Cody–Waite range reduction (Cody & Waite, *Software Manual for the
    # Elementary Functions*, 1980): PIO2_A and PIO2_B have 32 significant bits so k·PIO2_A and
    # k·PIO2_B are exact for |k| < 2**21; PIO2_C is the rest. Checked against mpmath in the tests.
    PIO2_A = float.fromhex("0x1.921fb544p+0")
    PIO2_B = float.fromhex("0x1.0b4611a6p-34")
    PIO2_C = float.fromhex("0x1.3198a2e037073p-69")
    TWO_OVER_PI = 0.6366197723675814
    # |angle| above which the reduction is no longer exact to machine precision [rad]
    MAX_ANGLE = 1.0e5


    # Minimax polynomials on |r| ≤ π/4, u = r²: sin r = r + r·u·(S1 + u·S2 + … + u⁵·S6) (degree
    # 13) and cos r = 1 − u/2 + u²·(C1 + u·C2 + … + u⁵·C6) (degree 14), fitted by
    # ``python tools/derive_dynamics.py --fit-sincos`` (mpmath, 200 bits: weighted least squares
    # on 200 Chebyshev nodes, Lawson-iterated towards equal ripple). Worst error of the
    # polynomials on the interval: 6.5e-18 relative (sin) and 9.0e-19 absolute (cos), where the
    # Taylor polynomials they replace (to r¹⁵ and r¹⁶) had 5.9e-17 and 1.1e-18, with one
    # multiply-add more each. Checked against mpmath in the tests.
    S1 = float.fromhex("-0x1.5555555555549p-3")
    S2 = float.fromhex("0x1.111111110f880p-7")
    S3 = float.fromhex("-0x1.a01a019c12697p-13")
    S4 = float.fromhex("0x1.71de35787348bp-19")
    S5 = float.fromhex("-0x1.ae5e66d435d65p-26")
    S6 = float.fromhex("0x1.5d932f2039111p-33")
    C1 = float.fromhex("0x1.555555555554cp-5")
    C2 = float.fromhex("-0x1.6c16c16c15184p-10")
    C3 = float.fromhex("0x1.a01a019cb26bcp-16")
    C4 = float.fromhex("-0x1.27e4f80a74562p-22")
    C5 = float.fromhex("0x1.1ee9ec467dbdcp-29")
    C6 = float.fromhex("-0x1.8faecea10b886p-37")


    def sincos(x):
        """(sin x, cos x) to about 1 ulp for |x| ≤ MAX_ANGLE, branch-free so loops vectorise.

        Range reduction to r ∈ [−π/4, π/4], then the minimax polynomials S, C above, then the
        quadrant.
        """
        k = math.floor(x * TWO_OVER_PI + 0.5)
        r = ((x - k * PIO2_A) - k * PIO2_B) - k * PIO2_C
        r2 = r * r
        sp = r + r * r2 * (S1 + r2 * (S2 + r2 * (S3 + r2 * (S4 + r2 * (S5 + r2 * S6)))))
        cp = 1.0 + r2 * (-0.5 + r2 * (C1 + r2 * (C2 + r2 * (C3 + r2 * (C4 + r2 * (C5 + r2 * C6))))))
        quadrant = int(k) & 3
        s = cp if quadrant & 1 else sp
        c = sp if quadrant & 1 else cp
        s = -s if quadrant & 2 else s
        c = -c if (quadrant + 1) & 2 else c
        return s, c


    def sign(v):
        """sign(v) ∈ {−1, 0, 1} without branches (random-signed rates mispredict np.sign's)."""
        return (v > 0.0) * 1.0 - (v < 0.0) * 1.0


    def ldl_solve(b11, b12, b13, b22, b23, b33, r1, r2, r3):
        """x = B⁻¹ r for symmetric positive-definite B by B = L·D·Lᵀ (Golub & Van Loan §4.1)."""
        l21 = b12 / b11
        l31 = b13 / b11
        d2 = b22 - l21 * b12
        e23 = b23 - l31 * b12
        l32 = e23 / d2
        d3 = b33 - l31 * b13 - l32 * e23
        y2 = r2 - l21 * r1
        y3 = r3 - l31 * r1 - l32 * y2
        x3 = y3 / d3
        x2 = y2 / d2 - l32 * x3
        return r1 / b11 - l21 * x2 - l31 * x3, x2, x3


    BLOCK = 256  # states per block: the block's scratch arrays stay in L1 cache
    # states per block of mass_matrix_flat_kernel (147 kB of B, in L2 cache for its second pass):
    # at 1e5 states 90-118x crba's loop in four runs against 79-85x in three without blocks
    # (bench_dynamics.py --cpu-time, load average 5.6-7.4)
    MASS_BLOCK = 2048


    if HAVE_NUMBA:
        # reassociation lets LLVM reorder the long sums of the closed form (measured ≈ 10 % faster);
        # no 'nnan'/'ninf', so NaN and inf still propagate. sincos gets only FMA contraction: its
        # Cody–Waite reduction must be evaluated in the order written.
        _FASTMATH = {"contract", "reassoc", "nsz", "arcp"}
        _jit = _numba.njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
        sincos = _numba.njit(cache=True, error_model="numpy", fastmath={"contract"})(sincos)
        sign = _jit(sign)
        ldl_solve = _jit(ldl_solve)
        mass_matrix_terms_jit = _jit(mass_matrix_terms)
        coriolis_matrix_terms_jit = _jit(coriolis_matrix_terms)
        coriolis_vector_terms_jit = _jit(coriolis_vector_terms)
        gravity_terms_jit = _jit(gravity_terms)
        potential_terms_jit = _jit(potential_terms)
        inverse_dynamics_terms_jit = _jit(inverse_dynamics_terms)
        forward_terms_jit = _jit(forward_terms)

        # One state: (3,) arrays in. ``*_into`` write into a caller's array (for calls from
        # Python: boxing a new array costs more than the caller's np.empty), ``*_one`` return a
        # new one (for compiled callers such as pitchbot.throwing.sim).
        @_jit
        def _trig_one(q):
            if abs(q[1]) > MAX_ANGLE or abs(q[2]) > MAX_ANGLE:
                raise ValueError("joint angles q2, q3 beyond ±1e5 rad: the fast sincos loses accuracy; "
                                 "wrap the angles (e.g. np.remainder(q, 2π))")
            s2, c2 = sincos(q[1])
            s3, c3 = sincos(q[2])
            return c2, s2, c3, s3

        @_jit
        def mass_matrix_into(pn, q, out):
            """B of one state into out (3, 3); pn holds at least the N_LUMPED lumped parameters.

            Returns False, touching nothing, unless q has length 3.
            """
            if q.shape[0] != 3:
                return False
            c2, s2, c3, s3 = _trig_one(q)
            b11, b12, b13, b22, b23, b33 = mass_matrix_terms_jit(pn, c2, s2, c3, s3)
            out[0, 0] = b11
            out[0, 1] = b12
            out[0, 2] = b13
            out[1, 0] = b12
            out[1, 1] = b22
            out[1, 2] = b23
            out[2, 0] = b13
            out[2, 1] = b23
            out[2, 2] = b33
            return True

        @_jit
        def mass_matrix_one(pn, q):
            out = np.empty((3, 3))
            mass_matrix_into(pn, q, out)
            return out

        @_jit
        def gravity_into(pn, q, out):
            """g of one state into out (3,); False unless q has length 3."""
            if q.shape[0] != 3:
                return False
            c2, s2, c3, s3 = _trig_one(q)
            g1, g2, g3 = gravity_terms_jit(pn, c2, s2, c3, s3)
            out[0] = g1
            out[1] = g2
            out[2] = g3
            return True

        @_jit
        def gravity_one(pn, q):
            out = np.empty(3)
            gravity_into(pn, q, out)
            return out

        @_jit
        def _inverse_dynamics_write(pn, q, dq, ddq, viscous, coulomb, out):
            c2, s2, c3, s3 = _trig_one(q)
            t1, t2, t3 = inverse_dynamics_terms_jit(pn, c2, s2, c3, s3, dq[0], dq[1], dq[2], ddq[0], ddq[1], ddq[2])
            out[0] = t1 + viscous[0] * dq[0] + coulomb[0] * sign(dq[0])
            out[1] = t2 + viscous[1] * dq[1] + coulomb[1] * sign(dq[1])
            out[2] = t3 + viscous[2] * dq[2] + coulomb[2] * sign(dq[2])

        @_jit
        def inverse_dynamics_into(pf, q, dq, ddq, out):
            """τ of one state into out (3,); pf = lumped ‖ viscous ‖ coulomb, shape (N_LUMPED + 6,).

            Returns False, touching nothing, unless q, dq and ddq have length 3.
            """
            if q.shape[0] != 3 or dq.shape[0] != 3 or ddq.shape[0] != 3:
                return False
            _inverse_dynamics_write(pf, q, dq, ddq, pf[N_LUMPED:N_LUMPED + 3], pf[N_LUMPED + 3:], out)
            return True

        @_jit
        def inverse_dynamics_one(pn, q, dq, ddq, viscous, coulomb):
            out = np.empty(3)
            _inverse_dynamics_write(pn, q, dq, ddq, viscous, coulomb, out)
            return out

        @_jit
        def _forward_dynamics_write(pn, q, dq, tau, viscous, coulomb, out):
            c2, s2, c3, s3 = _trig_one(q)
            b11, b12, b13, b22, b23, b33, h1, h2, h3 = forward_terms_jit(pn, c2, s2, c3, s3, dq[0], dq[1], dq[2])
            r1 = tau[0] - h1 - viscous[0] * dq[0] - coulomb[0] * sign(dq[0])
            r2 = tau[1] - h2 - viscous[1] * dq[1] - coulomb[1] * sign(dq[1])
            r3 = tau[2] - h3 - viscous[2] * dq[2] - coulomb[2] * sign(dq[2])
            x1, x2, x3 = ldl_solve(b11, b12, b13, b22, b23, b33, r1, r2, r3)
            out[0] = x1
            out[1] = x2
            out[2] = x3

        @_jit
        def forward_dynamics_into(pf, q, dq, tau, out):
            """q̈ of one state into out (3,); pf and the return value as in inverse_dynamics_into."""
            if q.shape[0] != 3 or dq.shape[0] != 3 or tau.shape[0] != 3:
                return False
            _forward_dynamics_write(pf, q, dq, tau, pf[N_LUMPED:N_LUMPED + 3], pf[N_LUMPED + 3:], out)
            return True

        @_jit
        def forward_dynamics_one(pn, q, dq, tau, viscous, coulomb):
            out = np.empty(3)
            _forward_dynamics_write(pn, q, dq, tau, viscous, coulomb, out)
            return out

        _CLOSED: dict[str, object] = {}  # name -> its closed one-state dispatcher, see single_state_kernel

        def single_state_kernel(name):
            """The kernel ``<name>_into``, compiled for one signature and closed to any other.

            ``name`` is "mass_matrix", "gravity", "inverse_dynamics" or "forward_dynamics". The
            one signature: a read-only C-contiguous float64 parameter vector, 1-D float64 states
            of any layout (writable ones convert), a C-contiguous float64 output. Any other
            argument (another dtype or byte order, a list, a 2-D array) raises TypeError in
            numba's dispatcher, so a caller can try the fast call and fall back to its general
            path; a wrong length returns False. Compiles on the first call (or loads numba's
            disk cache), only the kernel asked for; later calls return it at once.

            It is a dispatcher of its own over ``<name>_into``'s Python function, not the one
            compiled callers (pitchbot.throwing.sim) use: closing that one would refuse their
            specialisations, and once they had compiled it first it stayed open to any argument
            (a big-endian array then failed in numba's typing instead of raising TypeError).
            """
            closed = _CLOSED.get(name)
            if closed is not None:
                return closed
            f8 = _numba.types.float64
            par = _numba.types.Array(f8, 1, "C", readonly=True)
            state = _numba.types.Array(f8, 1, "A", readonly=True)
            vec = _numba.types.Array(f8, 1, "C")
            kernel, sig = {"mass_matrix": (mass_matrix_into, (par, state, _numba.types.Array(f8, 2, "C"))),
                           "gravity": (gravity_into, (par, state, vec)),
                           "inverse_dynamics": (inverse_dynamics_into, (par, state, state, state, vec)),
                           "forward_dynamics": (forward_dynamics_into, (par, state, state, state, vec))}[name]
            # explicit signatures: numba compiles them and disables compiling any other
            closed = _CLOSED[name] = _numba.njit([sig], cache=True, error_model="numpy",
                                                    fastmath=_FASTMATH)(kernel.py_func)
            return closed

        @_jit
        def trig_block(q, n0, n1, t):
            """t[0:4, :m] = cos q2, sin q2, cos q3, sin q3 of rows n0:n1; returns max |q2|, |q3|.

            The angles are first copied to contiguous scratch rows so the sincos loops vectorise.
            """
            m = n1 - n0
            x2 = t[4]
            x3 = t[5]
            worst = 0.0
            for i in range(m):
                x2[i] = q[n0 + i, 1]
                x3[i] = q[n0 + i, 2]
            for i in range(m):
                worst = max(worst, abs(x2[i]), abs(x3[i]))
            c2 = t[0]
            s2 = t[1]
            c3 = t[2]
            s3 = t[3]
            for i in range(m):
                s, c = sincos(x2[i])
                s2[i] = s
                c2[i] = c
            for i in range(m):
                s, c = sincos(x3[i])
                s3[i] = s
                c3[i] = c
            return worst

        # τ's expressions inlined in numba's IR (LLVM alone leaves the call in place), so the loop
        # below is one straight-line body per state that LLVM vectorises across states. They take
        # the kernel's fast-math flags, the same as _jit's. sincos is NOT inlined this way: it would
        # take 'reassoc' too and lose its Cody–Waite order (measured: 5e-10 relative error in τ at
        # |q| ≈ 1e5 against 5e-15); LLVM inlines the compiled one and keeps its flags.
        inverse_dynamics_terms_inline = _numba.njit(
            inline="always", error_model="numpy", fastmath={"contract", "reassoc", "nsz", "arcp"})(
                inverse_dynamics_terms)

        @_jit
        def inverse_dynamics_flat_kernel(pf, q, dq, ddq, out):
            """τ of N states, one design: q, dq, ddq and out are the (N, 3) rows, flattened to (3N,).

            pf = lumped ‖ viscous ‖ coulomb, shape (N_LUMPED + 6,), as in inverse_dynamics_into
            (friction zeros: none). Returns 1 if some |q2| or |q3| exceeds MAX_ANGLE (the caller
            raises), else 0.

            Written for LLVM's loop vectoriser: constant stride 3, so the three values of each
            state load and store as one interleaved group (8 states in AVX-512 registers,
            separated by shuffles: the structure-of-arrays transposes happen in registers, with no
            scratch block); no branches (the angle check is an integer OR); q1, which τ does not
            depend on, is loaded too and enters as 0·q1 (a non-finite q1 gives NaN): with the group
            complete LLVM uses shuffles, not gathers (measured 12 → 9.7 ns a state).
            """
            n_all = q.shape[0] // 3
            bad = 0
            pn = pf[:N_LUMPED]
            f1 = pf[N_LUMPED]
            f2 = pf[N_LUMPED + 1]
            f3 = pf[N_LUMPED + 2]
            k1 = pf[N_LUMPED + 3]
            k2 = pf[N_LUMPED + 4]
            k3 = pf[N_LUMPED + 5]
            for n in range(n_all):
                x1 = q[3 * n]
                x2 = q[3 * n + 1]
                x3 = q[3 * n + 2]
                bad |= (abs(x2) > MAX_ANGLE) | (abs(x3) > MAX_ANGLE)
                s2, c2 = sincos(x2)
                s3, c3 = sincos(x3)
                v1 = dq[3 * n]
                v2 = dq[3 * n + 1]
                v3 = dq[3 * n + 2]
                t1, t2, t3 = inverse_dynamics_terms_inline(pn, c2, s2, c3, s3, v1, v2, v3,
                                                           ddq[3 * n], ddq[3 * n + 1], ddq[3 * n + 2])
                z = 0.0 * x1
                out[3 * n] = t1 + f1 * v1 + k1 * sign(v1) + z
                out[3 * n + 1] = t2 + f2 * v2 + k2 * sign(v2) + z
                out[3 * n + 2] = t3 + f3 * v3 + k3 * sign(v3) + z
            return bad

        mass_matrix_terms_inline = _numba.njit(
            inline="always", error_model="numpy", fastmath={"contract", "reassoc", "nsz", "arcp"})(
                mass_matrix_terms)

        @_jit
        def mass_matrix_flat_kernel(pn, q, out):
            """B of N states, one design: q is the (N, 3) rows flattened to (3N,); out (9N,) is the
            (3, 3, N) block of B's entries, entry (i, j) of state n at out[(3i + j)·N + n].

            pn: (N_LUMPED,) lumped parameters. Returns 1 if some |q2| or |q3| exceeds MAX_ANGLE.

            Structure of arrays on the way out, so LLVM stores whole vectors without transposing
            (pitchbot.arm.dynamics.mass_matrix returns the block as a (N, 3, 3) view). The (N, 3, 3)
            rows written in C order cost more than the arithmetic: stored with stride 9, LLVM
            scatters them (measured 22 ns a state at 1e5); in two stride-3 steps through a scratch
            block, with shuffles (the kernel before this one), 10.1-10.7 ns against this kernel's
            6.7-7.5, side by side in one process at 1e5 states (load average 3.5). The loop
            stores the six entries of the upper triangle; a second pass copies the three below the
            diagonal: nine output streams in one loop exceed LLVM's limit on run-time alias checks
            (eight pointers), and it then leaves the loop scalar (measured 30 ns a state). Both
            passes run per block of MASS_BLOCK states, so the second reads from cache; unsigned
            indices, as a signed one that numba cannot prove non-negative gets a wraparound
            select and LLVM then leaves the loop scalar (measured: 30 ns). q1 is read as in
            inverse_dynamics_flat_kernel (a non-finite q1 gives NaN).
            """
            n_all = q.shape[0] // 3
            bad = 0
            nu = _numba.uint64(n_all)
            one = _numba.uint64(1)
            two = _numba.uint64(2)
            three = _numba.uint64(3)
            for b0 in range(0, n_all, MASS_BLOCK):
                base = _numba.uint64(b0)
                m = _numba.uint64(min(MASS_BLOCK, n_all - b0))
                for i in range(m):
                    n = base + i
                    x1 = q[three * n]
                    x2 = q[three * n + one]
                    x3 = q[three * n + two]
                    bad |= (abs(x2) > MAX_ANGLE) | (abs(x3) > MAX_ANGLE)
                    s2, c2 = sincos(x2)
                    s3, c3 = sincos(x3)
                    b11, b12, b13, b22, b23, b33 = mass_matrix_terms_inline(pn, c2, s2, c3, s3)
                    z = 0.0 * x1
                    out[n] = b11 + z
                    out[nu + n] = b12 + z
                    out[two * nu + n] = b13 + z
                    out[_numba.uint64(4) * nu + n] = b22 + z
                    out[_numba.uint64(5) * nu + n] = b23 + z
                    out[_numba.uint64(8) * nu + n] = b33 + z
                for i in range(m):
                    n = base + i
                    out[three * nu + n] = out[nu + n]
                    out[_numba.uint64(6) * nu + n] = out[two * nu + n]
                    out[_numba.uint64(7) * nu + n] = out[_numba.uint64(5) * nu + n]
            return bad

''')


if __name__ == "__main__":
    sys.exit(main())
