#!/usr/bin/env python3
"""Generate dynamics kernels (Rust) for one kinematic structure.

Input: the JSON of `sacm model structure MODEL` on stdin (or --input). Output: a Rust module
for crates/core/src/dynamics/generated/ with

- `matches(&Model) -> bool`: whether a model has this structure;
- `forward_dynamics(&Model, q, qd, tau, qdd)`: the articulated-body algorithm (Featherstone
  2008, Table 7.1, the passes of crates/core/src/dynamics/aba.rs);
- `forward_dynamics_crba(...)`: the same accelerations from `M qdd = tau - h`, with `M` by the
  composite-rigid-body algorithm (Table 6.2), `h` by the RNEA at `qdd = 0`, and `M = L^T D L`
  factorised from the last joint back (Table 6.3), whose pivots are the ABA's `D_i`;
- `inverse_dynamics(&Model, q, qd, qdd, tau)`: the recursive Newton-Euler algorithm (Table
  5.1, crates/core/src/dynamics/rnea.rs), armature included;
- `forward_kinematics` (every body's pose) and `last_body_point` (one point of the last body);
- with --symmetric, `*_symmetric` variants of the three dynamics functions for bodies whose
  mass distribution is symmetric about their frame's x-y plane (`h_z = I_xz = I_yz = 0`);
- `constants(&Model, k)`: what the functions above need that depends on the parameters only.

What is fixed at generation time is the *structure*: the number of joints, their parents, their
axes (revolute joints about a signed coordinate axis of the joint frame) and the placements'
zero and unit entries. Every rotation entry within 1e-14 of 0, 1 or -1 is taken as exactly that
(the 6e-17 of cos(pi/2) in a DH table becomes 0); translation and gravity components within
1e-14 of 0 are taken as 0. Everything else comes from the model: the other placement entries,
gravity, the bodies' inertias (all ten parameters, whatever their value) and the armature. So
one kernel serves every model of the structure (the three parameter sets of the thesis arm
share one), and payload events, which change inertias only, keep it valid.

Each algorithm is traced symbolically with sympy: products with structural zeros and ones
vanish, and common subexpressions are computed once (sympy.cse). The intermediates that depend
on the parameters only are hoisted into `constants`, which the model runs on every parameter
change and whose results the kernels read from `model.kernel_constants`. The result is
straight-line code with no loops, no 3x3 temporaries and no branch except the forward dynamics'
check that each joint's articulated inertia D_i is positive (the generic ABA's `Singular`
error); the joint angles' sines and cosines are taken at once in SIMD lanes (`sin_cos_n`).

Usage:
    cargo run --release -q -p sacm -- model structure thesis-arm \\
      | python3 scripts/codegen_dynamics.py --module thesis_arm --symmetric \\
      > crates/core/src/dynamics/generated/thesis_arm.rs
The output is formatted with rustfmt when it is on the PATH.
"""

import argparse
import json
import shutil
import subprocess
import sys

import sympy as sp

sys.setrecursionlimit(100000)

FOLD = 1e-14


def fold(x, units):
    """0 (and 1, -1 when `units`) if x is within FOLD of it, else None."""
    for v in (0.0, 1.0, -1.0) if units else (0.0,):
        if abs(x - v) <= FOLD:
            return int(v)
    return None


def skew(v):
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def cross(a, b):
    return a.cross(b)


class Structure:
    """The symbolic model: structure folded, everything else a symbol read at run time."""

    def __init__(self, js):
        self.name = js["model"]
        joints = js["joints"]
        self.n = n = len(joints)
        self.reads = {}  # symbol name -> Rust expression
        self.defs = {}  # intermediate symbol name -> expression (in creation order)
        self.checks = []
        self.parents, self.rot, self.trans, self.axis, self.sign = [], [], [], [], []
        for i, j in enumerate(joints):
            if j["kind"] == "prismatic":
                sys.exit(f"joint {i} ('{j['name']}') is prismatic: this generator covers revolute joints only")
            k = [abs(a) for a in j["axis"]]
            if sorted(k) != [0.0, 0.0, 1.0]:
                sys.exit(f"joint {i} ('{j['name']}') has axis {j['axis']}: expected a signed coordinate axis")
            kidx = k.index(1.0)
            sign = 1 if j["axis"][kidx] > 0 else -1
            parent = j["parent"]
            self.checks.append(f"model.parents[{i}] == {'BASE' if parent < 0 else parent}")
            self.checks.append(f"!model.prismatic[{i}]")
            self.checks.append(f"model.axis_kind[{i}] == AxisKind::{'XYZ'[kidx]}({sign:.1f})")
            self.parents.append(parent)
            self.axis.append(kidx)
            self.sign.append(sign)
            r = sp.zeros(3, 3)
            for a in range(3):
                for b in range(3):
                    r[a, b] = self.entry(j["rot"][a][b], True, f"r{i}_{a}{b}",
                                         f"model.placements[{i}].rot[({a}, {b})]")
            t = sp.zeros(3, 1)
            for a in range(3):
                t[a] = self.entry(j["trans"][a], False, f"p{i}_{a}", f"model.placements[{i}].trans[{a}]")
            c, s = sp.Symbol(f"c{i}"), sp.Symbol(f"s{i}")
            self.rot.append(r * self.axis_rotation(kidx, c, s))
            self.trans.append(t)
        self.g = sp.Matrix([self.entry(js["gravity"][a], False, f"g{a}", f"gravity[{a}]") for a in range(3)])
        self.m, self.h, self.io, self.arm = [], [], [], []
        for i in range(n):
            self.m.append(self.symbol(f"m{i}", f"model.inertias[{i}].mass"))
            self.h.append(sp.Matrix([self.symbol(f"h{i}_{a}", f"model.inertias[{i}].h[{a}]") for a in range(3)]))
            e = {}
            for a, b in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]:
                e[(a, b)] = e[(b, a)] = self.symbol(f"i{i}_{a}{b}", f"model.inertias[{i}].i_o[({a}, {b})]")
            self.io.append(sp.Matrix(3, 3, lambda a, b: e[(a, b)]))
            self.arm.append(self.symbol(f"arm{i}", f"model.armature[{i}]"))
        self.e = [sp.Matrix([1 if a == self.axis[i] else 0 for a in range(3)]) for i in range(n)]

    def keep(self, m, prefix):
        """Names every compound entry of `m` (a fresh symbol defined in `defs`), so that the
        expressions of the next body stay small: the traces grow linearly with the joint
        count instead of nesting every body's terms into its parent's."""
        out = sp.Matrix(m)
        for k in range(len(out)):
            e = out[k]
            if not (e.is_Symbol or e.is_Number):
                name = f"{prefix}{len(self.defs)}"
                self.defs[name] = e
                out[k] = sp.Symbol(name)
        return out

    def symbol(self, name, rust):
        self.reads[name] = rust
        return sp.Symbol(name)

    def entry(self, x, units, name, rust):
        v = fold(x, units)
        if v is None:
            return self.symbol(name, rust)
        lhs = rust.replace("gravity[", "gravity[")
        self.checks.append(f"near({lhs}, {float(v):.1f})")
        return sp.Integer(v)

    @staticmethod
    def axis_rotation(k, c, s):
        if k == 2:
            return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        if k == 0:
            return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def inv_act(self, i, v, w):
        r = self.rot[i]
        return r.T * (v - cross(self.trans[i], w)), r.T * w

    def act_force(self, i, f, nn):
        f2 = self.rot[i] * f
        return f2, self.rot[i] * nn + cross(self.trans[i], f2)

    def inertia_times(self, i, v, w):
        """(f, n) = I (v, w): f = m v - h x w, n = h x v + I_O w."""
        return self.m[i] * v - cross(self.h[i], w), cross(self.h[i], v) + self.io[i] * w

    def velocities(self, qd):
        out = []
        for i in range(self.n):
            wj = self.e[i] * qd[i]
            if self.parents[i] < 0:
                v, w = sp.zeros(3, 1), wj
            else:
                v, w = self.inv_act(i, *out[self.parents[i]])
                w = w + wj
            out.append((self.keep(v, "v"), self.keep(w, "v")))
        return out


def trace_aba(st, qd, tau):
    """Divisors D_i and accelerations qdd_i (the D_i appear as symbols d_i)."""
    n = st.n
    V = st.velocities(qd)
    Cb, IA, PA = [], [], []
    for i in range(n):
        v, w = V[i]
        wj = st.e[i] * qd[i]
        Cb.append((st.keep(cross(v, wj), "c"), st.keep(cross(w, wj), "c")))
        IA.append([st.m[i] * sp.eye(3), -skew(st.h[i]), st.io[i]])
        f, nn = st.inertia_times(i, v, w)
        f, nn = st.keep(f, "f"), st.keep(nn, "f")
        PA.append([st.keep(cross(w, f), "p"), st.keep(cross(w, nn) + cross(v, f), "p")])
    U, u = [None] * n, [None] * n
    d = [sp.Symbol(f"d{i}") for i in range(n)]
    d_exprs = [None] * n
    for i in reversed(range(n)):
        A, B, C = IA[i]
        k = st.axis[i]
        ul, ua = B[:, k], C[:, k]
        d_exprs[i] = ua[k] + st.arm[i]
        u[i] = tau[i] - PA[i][1][k]
        U[i] = (ul, ua)
        p = st.parents[i]
        if p >= 0:
            A2 = st.keep(A - ul * ul.T / d[i], "a")
            B2 = st.keep(B - ul * ua.T / d[i], "a")
            C2 = st.keep(C - ua * ua.T / d[i], "a")
            cv, cw = Cb[i]
            f = PA[i][0] + A2 * cv + B2 * cw + ul * (u[i] / d[i])
            nn = PA[i][1] + B2.T * cv + C2 * cw + ua * (u[i] / d[i])
            r, t = st.rot[i], st.trans[i]
            Ar, Br, Cr = (st.keep(r * X * r.T, "r") for X in (A2, B2, C2))
            sk = skew(t)
            IA[p] = [
                st.keep(IA[p][0] + Ar, "i"),
                st.keep(IA[p][1] + Br - Ar * sk, "i"),
                st.keep(IA[p][2] + Cr + sk * Br - Br.T * sk - sk * Ar * sk, "i"),
            ]
            fp, np_ = st.act_force(i, st.keep(f, "f"), st.keep(nn, "f"))
            PA[p] = [st.keep(PA[p][0] + fp, "p"), st.keep(PA[p][1] + np_, "p")]
    acc, out = [None] * n, []
    for i in range(n):
        if st.parents[i] < 0:
            av, aw = st.inv_act(i, -st.g, sp.zeros(3, 1))
        else:
            av, aw = st.inv_act(i, *acc[st.parents[i]])
        av, aw = av + Cb[i][0], aw + Cb[i][1]
        qdd = (u[i] - (av.dot(U[i][0]) + aw.dot(U[i][1]))) / d[i]
        out.append(qdd)
        acc[i] = (st.keep(av, "b"), st.keep(aw + st.e[i] * st.keep(sp.Matrix([qdd]), "q")[0], "b"))
    return d_exprs, out


def trace_crba(st, qd, tau):
    """Forward dynamics by the composite-rigid-body algorithm and a factorisation: `M qdd =
    tau - h(q, qd)` with `h` the RNEA's torques at `qdd = 0`, `M` from the bodies' composite
    inertias (Featherstone 2008, Table 6.2) and `M = L^T D L` factorised from the last joint
    back (Table 6.3, "LTDL"), so that the pivots `D_i` are the ABA's articulated inertias
    (the same `Singular` check). Returns (pivots, accelerations) like `trace_aba`."""
    n = st.n
    h = trace_rnea(st, qd, [sp.Integer(0)] * n)
    m = list(st.m)
    hc = [sp.Matrix(x) for x in st.h]
    ic = [sp.Matrix(x) for x in st.io]
    for i in reversed(range(n)):
        p = st.parents[i]
        if p < 0:
            continue
        r, t = st.rot[i], st.trans[i]
        rh = st.keep(r * hc[i], "k")
        ri = st.keep(r * ic[i] * r.T, "k")
        sk, skh = skew(t), skew(rh)
        # The composite of body i in its parent's frame: first moment R h + m t, inertia about
        # the parent's origin R I R^T - [Rh][t] - [t][Rh] - m [t]^2.
        m[p] = m[p] + m[i]
        hc[p] = st.keep(hc[p] + rh + m[i] * t, "k")
        ic[p] = st.keep(ic[p] + ri - skh * sk - sk * skh - m[i] * sk * sk, "k")
    H = {}
    for i in range(n):
        e = st.e[i]
        f, nn = st.keep(cross(e, hc[i]), "k"), st.keep(ic[i] * e, "k")
        H[(i, i)] = nn[st.axis[i]] + st.arm[i]
        j = i
        while st.parents[j] >= 0:
            f, nn = st.act_force(j, f, nn)
            f, nn = st.keep(f, "k"), st.keep(nn, "k")
            j = st.parents[j]
            H[(i, j)] = nn[st.axis[j]]
    d = [sp.Symbol(f"d{i}") for i in range(n)]
    d_exprs = [None] * n
    for k in reversed(range(n)):
        d_exprs[k] = H[(k, k)]
        i = st.parents[k]
        while i >= 0:
            a = st.keep(sp.Matrix([H[(k, i)] / d[k]]), "l")[0]
            j = i
            while j >= 0:
                H[(i, j)] = st.keep(sp.Matrix([H[(i, j)] - H[(k, j)] * a]), "l")[0]
                j = st.parents[j]
            H[(k, i)] = a
            i = st.parents[i]
    # M x = b with M = L^T D L: b <- L^-T b, b <- D^-1 b, x <- L^-1 b.
    b = [tau[i] - h[i] for i in range(n)]
    for k in reversed(range(n)):
        b[k] = st.keep(sp.Matrix([b[k]]), "y")[0]
        i = st.parents[k]
        while i >= 0:
            b[i] = b[i] - H[(k, i)] * b[k]
            i = st.parents[i]
    x = [st.keep(sp.Matrix([b[i] / d[i]]), "y")[0] for i in range(n)]
    for i in range(n):
        j = st.parents[i]
        while j >= 0:
            x[i] = x[i] - H[(i, j)] * x[j]
            j = st.parents[j]
        x[i] = st.keep(sp.Matrix([x[i]]), "y")[0]
    return d_exprs, x


def trace_rnea(st, qd, qdd):
    """Joint torques tau_i = S_i^T f_i + armature_i qdd_i."""
    n = st.n
    V = st.velocities(qd)
    acc, F = [None] * n, [None] * n
    for i in range(n):
        v, w = V[i]
        wj = st.e[i] * qd[i]
        if st.parents[i] < 0:
            av, aw = st.inv_act(i, -st.g, sp.zeros(3, 1))
        else:
            av, aw = st.inv_act(i, *acc[st.parents[i]])
        av = av + cross(v, wj)
        aw = aw + cross(w, wj) + st.e[i] * qdd[i]
        av, aw = st.keep(av, "b"), st.keep(aw, "b")
        acc[i] = (av, aw)
        f, nn = st.inertia_times(i, av, aw)
        fv, nv = st.inertia_times(i, v, w)
        fv, nv = st.keep(fv, "f"), st.keep(nv, "f")
        F[i] = [st.keep(f + cross(w, fv), "w"), st.keep(nn + cross(w, nv) + cross(v, fv), "w")]
    tau = [None] * n
    for i in reversed(range(n)):
        tau[i] = F[i][1][st.axis[i]] + st.arm[i] * qdd[i]
        p = st.parents[i]
        if p >= 0:
            fp, np_ = st.act_force(i, *F[i])
            F[p] = [st.keep(F[p][0] + fp, "w"), st.keep(F[p][1] + np_, "w")]
    return tau


def trace_kinematics(st):
    """Every body's pose in its parent (`li`) and in the world (`o`), as (target, expr)."""
    out = []
    o = [None] * st.n
    for i in range(st.n):
        r, t = st.rot[i], st.trans[i]
        p = st.parents[i]
        if p < 0:
            o[i] = (r, t)
        else:
            pr, pt = o[p]
            o[i] = (st.keep(pr * r, "o"), st.keep(pr * t + pt, "o"))
        for name, (rr, tt) in (("li", (r, t)), ("o", o[i])):
            for a in range(3):
                for b in range(3):
                    out.append((f"ws.{name}[{i}].rot[({a}, {b})]", rr[a, b]))
            for a in range(3):
                out.append((f"ws.{name}[{i}].trans[{a}]", tt[a]))
    return out


def trace_point_pair(st):
    """`trace_point` at two configurations, `q` and `qb` (the second's sines and cosines are
    `sb{i}` and `cb{i}`): six coordinates whose joint angles share the SIMD lanes."""
    first = trace_point(st)
    swap = {sp.Symbol(f"{t}{i}"): sp.Symbol(f"{t}b{i}") for t in "cs" for i in range(st.n)}
    second = [e.xreplace(swap) for e in first]
    # The named intermediates of the first trace, renamed for the second.
    for name in [k for k in st.defs if k.startswith("o")]:
        e = st.defs[name].xreplace(swap)
        st.defs[name + "b"] = e.xreplace({sp.Symbol(k): sp.Symbol(k + "b") for k in st.defs if k.startswith("o")})
    ren = {sp.Symbol(k): sp.Symbol(k + "b") for k in list(st.defs) if k.startswith("o") and not k.endswith("b")}
    return first + [e.xreplace(ren) for e in second]


def trace_point(st):
    """World position of a point `point` of the last body, from the body outwards in:
    `x <- R_i x + t_i` along the chain (matrix-vector products only)."""
    x = sp.Matrix([sp.Symbol(f"point{a}") for a in range(3)])
    i = st.n - 1
    while i >= 0:
        x = st.keep(st.rot[i] * x + st.trans[i], "o")
        i = st.parents[i]
    return list(x)


def emit_body(st, w, checked, outputs, out_name, prefix, off, cw):
    """Statements computing `outputs` (expressions assigned to `out_name[i]`, or (target,
    expression) pairs), the trace's named intermediates and the `checked` divisors (name ->
    expr; each is tested for > 0 where it is computed).

    What depends on the model's parameters only (inertias, armature, placements, gravity) is
    hoisted: `cw` receives the statements that compute it into `k[off..]` (the model's
    kernel constants, refreshed on each parameter change) and the kernel reads it from there.
    Returns (operations per call, operations per refresh, number of constants)."""
    if outputs and isinstance(outputs[0], tuple):
        targets = [t for t, _ in outputs]
        outputs = [e for _, e in outputs]
    else:
        targets = [f"{out_name}[{i}]" for i in range(len(outputs))]
    named = dict(st.defs)
    named.update(checked)
    repl, red = sp.cse(list(named.values()) + outputs, symbols=sp.numbered_symbols(prefix))
    defs = {str(sym): e for sym, e in repl}
    for k, name in enumerate(named):
        defs[name] = red[k]
    emitted, order, used = set(), [], set()

    def visit(name):
        if name in emitted:
            return
        emitted.add(name)
        if name not in defs:
            used.add(name)
            return
        for dep in sorted(str(x) for x in defs[name].free_symbols):
            visit(dep)
        order.append(name)

    for name in checked:
        visit(name)
    for e in red[len(named):]:
        for dep in sorted(str(x) for x in e.free_symbols):
            visit(dep)
    constant = {}

    def is_constant(name):
        if name not in constant:
            if name in defs:
                constant[name] = all(is_constant(str(x)) for x in defs[name].free_symbols)
            else:
                constant[name] = name in st.reads
        return constant[name]

    # The constants the kernel reads: those its run-time statements, outputs and checks use.
    def root(name):
        """The constant that `name` is an alias of (sympy's cse leaves `a61 = x6`)."""
        while name in defs and defs[name].is_Symbol:
            name = str(defs[name])
        return name

    wanted, runtime_reads = [], set()

    def want(dep):
        if dep not in defs:
            runtime_reads.add(dep)
        if is_constant(dep) and dep not in wanted:
            wanted.append(dep)

    for name in order:
        if not is_constant(name):
            for dep in sorted(str(x) for x in defs[name].free_symbols):
                want(dep)
        elif name in checked:
            want(name)
    for e in red[len(named):]:
        for dep in sorted(str(x) for x in e.free_symbols):
            want(dep)
    loads = list(dict.fromkeys(root(name) for name in wanted))
    slot = {name: j for j, name in enumerate(loads)}
    # The refresh: parameter reads, the hoisted statements, the stores.
    const_order = [name for name in order if is_constant(name)]
    const_reads = sorted({str(x) for name in const_order for x in defs[name].free_symbols if str(x) not in defs}
                         | {name for name in loads if name not in defs})
    if loads:
        cw("    {")
        if any(st.reads[u].startswith("gravity") for u in const_reads):
            cw("        let gravity = model.gravity();")
        for name in const_reads:
            cw(f"        let {name} = {st.reads[name]};")
        for name in const_order:
            cw(f"        let {name} = {rust_expr(defs[name])};")
        for name in loads:
            cw(f"        k[{off + slot[name]}] = {name};")
        cw("    }")
        w(f"    let k = &model.kernel_constants[{off}..{off + len(loads)}];")
    # Joint angles: `c{i}`/`s{i}` of `q[i]`, and `cb{i}`/`sb{i}` of a second configuration `qb[i]`.
    angles = [(suffix, src, i) for suffix, src in (("", "q"), ("b", "qb")) for i in range(st.n)
              if f"c{suffix}{i}" in runtime_reads or f"s{suffix}{i}" in runtime_reads]
    arg = lambda a: f"{'' if st.sign[a[2]] > 0 else '-'}{a[1]}[{a[2]}]"
    if len(angles) == 1:
        a = angles[0]
        w(f"    let (s{a[0]}{a[2]}, c{a[0]}{a[2]}) = sin_cos({arg(a)});")
    elif angles:
        # All the joint angles at once, in SIMD lanes.
        w(f"    let ([{', '.join(f's{a[0]}{a[2]}' for a in angles)}], [{', '.join(f'c{a[0]}{a[2]}' for a in angles)}]) =")
        w(f"        sin_cos_n([{', '.join(arg(a) for a in angles)}]);")
    for name in sorted(runtime_reads):
        if name in st.reads:
            w(f"    let {name} = k[{slot[name]}];")
        elif name[0] in "qt" or name.startswith("point"):  # qd_i, qdd_i, tau_i, point_i
            base, idx = name.rstrip("0123456789"), name[len(name.rstrip("0123456789")):]
            w(f"    let {name} = {base}[{idx}];")
    for name in order:
        if is_constant(name):
            if name not in wanted:
                continue
            w(f"    let {name} = k[{slot[root(name)]}];")
        else:
            w(f"    let {name} = {rust_expr(defs[name])};")
        if name in checked:
            i = int(name[1:])
            w(f"    if !({name} > 0.0) {{")
            w(f"        return Err(({i}, {name}));")
            w("    }")
    for i, target in enumerate(targets):
        w(f"    {target} = {rust_expr(red[len(named) + i])};")
    per_call = sum(sp.count_ops(defs[k]) for k in order if not is_constant(k)) \
        + sum(sp.count_ops(e) for e in red[len(named):])
    per_refresh = sum(sp.count_ops(defs[k]) for k in const_order)
    return per_call, per_refresh, len(loads)


def symmetric_bodies(st):
    """The variant for bodies whose mass distribution is symmetric about their frame's x-y
    plane: `h_z = I_xz = I_yz = 0` for every body (planar links, and the thesis's payload,
    a point mass in that plane). The model checks the pattern on every parameter change."""
    for i in range(st.n):
        st.h[i][2] = 0
        st.io[i][0, 2] = st.io[i][2, 0] = st.io[i][1, 2] = st.io[i][2, 1] = 0
    return st


FORWARD_SIGNATURE = """(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> Result<(), (usize, f64)> {"""


def generate(js, module, variants):
    n = len(js["joints"])
    qd = [sp.Symbol(f"qd{i}") for i in range(n)]
    qdd = [sp.Symbol(f"qdd{i}") for i in range(n)]
    tau = [sp.Symbol(f"tau{i}") for i in range(n)]
    consts, fns, ops = [], [], {}
    off = 0
    # (suffix, doc, make a Structure) per variant of the inertia-dependent functions.
    kinds = [("", "", lambda: Structure(js))]
    if "symmetric" in variants:
        kinds.append(("_symmetric", " For bodies symmetric about their frame's x-y plane "
                      "(`h_z = I_xz = I_yz = 0`).", lambda: symmetric_bodies(Structure(js))))
    for suffix, vdoc, make in kinds:
        for name, doc, trace, prefix in [
            ("forward_dynamics", "Forward dynamics by the articulated-body algorithm: `qdd` from `(q, qd, tau)`;"
             " `Err((joint, D))` when a joint's articulated inertia `D` is not positive.", trace_aba, "x"),
            ("forward_dynamics_crba", "Forward dynamics by the composite-rigid-body algorithm: `M qdd = tau - h`"
             " with `M = L^T D L` factorised from the last joint back; `Err((joint, D))` on a non-positive"
             " pivot `D` (the ABA's articulated inertia).", trace_crba, "x"),
        ]:
            st = make()
            d, acc = trace(st, qd, tau)
            body = []
            o, r, k = emit_body(st, body.append, {f"d{i}": d[i] for i in range(n)}, acc, "qdd", prefix, off,
                                consts.append)
            off += k
            ops[name + suffix] = (o, r)
            fns.append((f"{doc}{vdoc} Slice lengths are the caller's to check.",
                        f"pub(crate) fn {name}{suffix}" + FORWARD_SIGNATURE, body, "    Ok(())"))
        st = make()
        torques = trace_rnea(st, qd, qdd)
        body = []
        o, r, k = emit_body(st, body.append, {}, torques, "tau", "y", off, consts.append)
        off += k
        ops["inverse_dynamics" + suffix] = (o, r)
        fns.append((f"Inverse dynamics: `tau = M qdd + C qd + g` (armature included).{vdoc} Slice lengths are"
                    " the caller's to check.",
                    f"pub(crate) fn inverse_dynamics{suffix}(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64],"
                    " tau: &mut [f64]) {", body, None))
    st = Structure(js)
    body = []
    o, r, k = emit_body(st, body.append, {}, trace_kinematics(st), None, "z", off, consts.append)
    off += k
    ops["forward_kinematics"] = (o, r)
    fns.append(("Forward kinematics: every body's pose in its parent (`ws.li`) and in the world (`ws.o`). The"
                " caller has checked the lengths.",
                "pub(crate) fn forward_kinematics(model: &Model, q: &[f64], ws: &mut KinematicsWs) {", body, None))
    st_pt = Structure(js)
    body = ["    let mut out = [0.0; 3];"]
    o, r, k = emit_body(st_pt, body.append, {}, trace_point(st_pt), "out", "u", off, consts.append)
    off += k
    ops["last_body_point"] = (o, r)
    fns.append(("World position of a point of the last body, `point` in that body's frame.",
                "pub(crate) fn last_body_point(model: &Model, q: &[f64], point: &[f64; 3]) -> [f64; 3] {",
                body, "    out"))
    st_pp = Structure(js)
    body = ["    let mut out = [0.0; 6];"]
    o, r, k = emit_body(st_pp, body.append, {}, trace_point_pair(st_pp), "out", "u", off, consts.append)
    off += k
    ops["last_body_point_pair"] = (o, r)
    fns.append(("[`last_body_point`] at `q` (`out[..3]`) and at `qb` (`out[3..]`), their joint angles in the"
                " same SIMD lanes.",
                "pub(crate) fn last_body_point_pair(model: &Model, q: &[f64], qb: &[f64], point: &[f64; 3])"
                " -> [f64; 6] {", body, "    out"))
    st = Structure(js)
    lines = []
    w = lines.append
    w(f"//! Dynamics kernels generated by `scripts/codegen_dynamics.py` (sympy {sp.__version__}) for the")
    w(f"//! structure of `{st.name}`: {n} revolute joints. Do not edit; `scripts/regenerate_kernels.sh`")
    w("//! regenerates every kernel, this one with")
    w("//!")
    w("//! ```text")
    w(f"//! cargo run --release -q -p sacm -- model structure {st.name} \\")
    flags = "".join(f" --{v}" for v in variants)
    w(f"//!   | python3 scripts/codegen_dynamics.py --module {module}{flags} \\")
    w(f"//!   > crates/core/src/dynamics/generated/{module}.rs")
    w("//! ```")
    w("//!")
    w("//! Arithmetic operations per call (sympy's count after common-subexpression elimination), and")
    w("//! in [`constants`], on each parameter change, for what depends on the parameters only:")
    w("//!")
    w("//! | function | per call | per parameter change |")
    w("//! |---|---|---|")
    for name, (o, r) in ops.items():
        w(f"//! | `{name}` | {o} | {r} |")
    w("//!")
    w(f"//! Each takes at most {n} `sin_cos`, at once in SIMD lanes.")
    w("")
    w("#![allow(clippy::all, clippy::pedantic, unused_imports, unused_variables, unused_parens)]")
    w("")
    w("use super::near;")
    w("use crate::sin_cos::{sin_cos, sin_cos_n};")
    w("use crate::dynamics::kinematics::KinematicsWs;")
    w("use crate::model::{AxisKind, Model, BASE};")
    w("")
    w("/// Whether `model` has the structure these kernels were generated for.")
    w("pub(crate) fn matches(model: &Model) -> bool {")
    w(f"    if model.dof() != {n} {{")
    w("        return false;")
    w("    }")
    w("    let gravity = model.gravity();")
    w("    " + "\n        && ".join(st.checks))
    w("}")
    for doc, sig, body, tail in fns:
        w("")
        w(f"/// {doc}")
        w(sig)
        lines.extend(body)
        if tail:
            w(tail)
        w("}")
    w("")
    w("/// Length of the model's kernel constants ([`constants`]).")
    w(f"pub(crate) const CONSTANTS: usize = {off};")
    w("")
    w("/// The kernels' terms that depend on the model's parameters only (inertias, armature,")
    w("/// placements, gravity), into `k` (length [`CONSTANTS`]).")
    w("pub(crate) fn constants(model: &Model, k: &mut [f64]) {")
    lines.extend(consts)
    w("}")
    return "\n".join(lines) + "\n", ops


def lit(x):
    v = float(x)
    r = repr(v)
    if "e" not in r and "." not in r and "inf" not in r and "nan" not in r:
        r += ".0"
    return r


def rust_expr(e):
    """A Rust f64 expression for a sympy expression of +, *, integer powers."""
    if e.is_Symbol:
        return e.name
    if e.is_Number:
        return lit(e) if e >= 0 else f"({lit(e)})"
    if e.is_Add:
        pos, neg = [], []
        for t in e.as_ordered_terms():
            coeff, rest = t.as_coeff_Mul()
            if coeff < 0:
                neg.append(rust_expr(-t))
            else:
                pos.append(rust_expr(t))
        s = " + ".join(pos) if pos else "0.0"
        for t in neg:
            s += f" - {t}"
        return f"({s})"
    if e.is_Mul:
        coeff, rest = e.as_coeff_Mul()
        if coeff < 0:
            return f"(-{rust_expr(-e)})"
        num, den = [], []
        for f in e.as_ordered_factors():
            if f.is_Pow and f.exp.is_Integer and f.exp < 0:
                den.append(rust_expr(f.base ** (-f.exp)))
            elif f == 1:
                continue
            else:
                num.append(rust_expr(f))
        s = " * ".join(num) if num else "1.0"
        if den:
            d = " * ".join(den)
            s = f"{s} / ({d})" if len(den) > 1 else f"{s} / {d}"
        return f"({s})"
    if e.is_Pow and e.exp.is_Integer:
        k = int(e.exp)
        b = rust_expr(e.base)
        if k < 0:
            return f"(1.0 / {rust_expr(e.base ** (-k))})"
        if k <= 4:
            return "(" + " * ".join([b] * k) + ")"
        return f"{b}.powi({k})"
    raise ValueError(f"unsupported expression {e!r}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--module", required=True, help="module name (the file's stem)")
    ap.add_argument("--input", help="structure JSON (default: stdin)")
    ap.add_argument("--symmetric", action="store_true",
                    help="also the variant for bodies symmetric about their frame's x-y plane")
    a = ap.parse_args()
    js = json.load(open(a.input) if a.input else sys.stdin)
    src, ops = generate(js, a.module, ["symmetric"] if a.symmetric else [])
    rustfmt = shutil.which("rustfmt")
    if rustfmt:
        src = subprocess.run([rustfmt, "--edition", "2021", "--emit", "stdout"], input=src,
                             capture_output=True, text=True, check=True).stdout
    sys.stdout.write(src)
    print(f"{a.module}: " + ", ".join(f"{k} {o}" for k, (o, _) in ops.items()), file=sys.stderr)


if __name__ == "__main__":
    main()
