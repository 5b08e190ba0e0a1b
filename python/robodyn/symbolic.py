"""Symbolic equations of motion (needs sympy: ``pip install robodyn[symbolic]``).

``equations_of_motion(robot_or_links, method)`` derives

    τ = H(q) q̈ + C(q, q̇) q̇ + G(q)

in closed form for a serial DH chain, as the course chapter "Robotics, Chapter 4: Dynamic
Analysis and Forces" does by hand for the two-link arm. The chain is either a DH
:class:`robodyn.Robot` (its numbers become exact sympy numbers: decimals as the rationals
they round from, angles that are multiples of π/12 as multiples of ``sympy.pi``) or a list of
:class:`DHLink` whose parameters may be sympy symbols.

- ``method="lagrange"`` is the Uicker–Paul formulation (Uicker 1965, Paul 1981): with
  ⁰Tᵢ = A₁⋯Aᵢ, Uᵢⱼ = ∂⁰Tᵢ/∂qⱼ, Uᵢⱼₖ = ∂Uᵢⱼ/∂qₖ and the pseudo-inertia matrix Jᵢ of link i,

      Dᵢₖ  = Σⱼ₌ₘₐₓ₍ᵢ,ₖ₎ Tr(Uⱼₖ Jⱼ Uⱼᵢᵀ) + I_act,i δᵢₖ          (H = [Dᵢₖ])
      Dᵢₖₘ = Σⱼ₌ₘₐₓ₍ᵢ,ₖ,ₘ₎ Tr(Uⱼₖₘ Jⱼ Uⱼᵢᵀ)                      (Cᵢₖ = Σₘ Dᵢₖₘ q̇ₘ)
      Dᵢ   = −Σⱼ₌ᵢ mⱼ gᵀ Uⱼᵢ r̄ⱼ                                  (G = [Dᵢ])

  with I_act,i = Gᵢ² Jm,i the reflected motor inertia.
- ``method="newton-euler"`` runs the recursive Newton–Euler equations (Luh–Walker–Paul
  1980) on symbols: velocities and accelerations outwards, forces and moments inwards;
  H is ∂τ/∂q̈, G is τ at q̇ = q̈ = 0, and C is built from the Christoffel symbols of H.

Both give the same H, C (the Christoffel matrix, so that Ḣ − 2C is skew-symmetric, as
robodyn's ``coriolis_matrix``) and G. Joint friction is not part of the result.

>>> import sympy
>>> from robodyn import symbolic
>>> m1, m2, l, g = sympy.symbols("m1 m2 l g", positive=True)
>>> rod = lambda m: symbolic.DHLink(a=l, mass=m, com=(-l / 2, 0, 0), inertia=(0, m * l**2 / 12, m * l**2 / 12))
>>> eom = symbolic.equations_of_motion([rod(m1), rod(m2)], gravity=(0, -g, 0))
>>> eom.H[1, 1]
l**2*m2/3
>>> eom.G[1]
g*l*m2*cos(q1 + q2)/2
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Callable, Sequence

try:
    import sympy
except ImportError as e:  # pragma: no cover - exercised only without sympy
    raise ImportError(
        "robodyn.symbolic needs sympy: pip install 'robodyn[symbolic]' (or pip install sympy)"
    ) from e

__all__ = ["DHLink", "EquationsOfMotion", "equations_of_motion", "exact"]

_METHODS = ("lagrange", "newton-euler")


def exact(x: Any, angle: bool = False) -> sympy.Expr:
    """A number as an exact sympy number: a float becomes the simplest fraction (denominator
    up to 10⁶) that rounds to it (0.4318 → 2159/5000, 0.041666666666666664 → 1/24), else the
    decimal it prints as; with ``angle=True`` a multiple of π/12 becomes that multiple of
    ``sympy.pi``. sympy expressions pass through unchanged."""
    if isinstance(x, sympy.Basic):
        return x
    if isinstance(x, bool) or not isinstance(x, (int, float)) and not hasattr(x, "__float__"):
        raise TypeError(f"expected a number or a sympy expression, got {type(x).__name__}")
    if isinstance(x, int):
        return sympy.Integer(x)
    f = float(x)
    if not math.isfinite(f):
        raise ValueError(f"expected a finite number, got {f}")
    if angle and f != 0.0:
        k = f * 12.0 / math.pi
        if abs(k - round(k)) < 1e-12 and abs(round(k) * math.pi / 12.0 - f) <= 4 * math.ulp(f):
            return sympy.Integer(round(k)) * sympy.pi / 12
    simple = Fraction(f).limit_denominator(1_000_000)
    if simple.numerator / simple.denominator == f:
        return sympy.Rational(simple.numerator, simple.denominator)
    return sympy.Rational(repr(f))


def _vector(name: str, value: Any, length: int) -> sympy.Matrix:
    try:
        items = list(value)
    except TypeError:
        raise TypeError(f"{name}: expected {length} numbers or sympy expressions, got {type(value).__name__}") from None
    if len(items) != length:
        raise ValueError(f"{name}: expected {length} values, got {len(items)}")
    return sympy.Matrix([exact(v) for v in items])


def _inertia(value: Any) -> sympy.Matrix:
    if value is None:
        return sympy.zeros(3, 3)
    if hasattr(value, "tolist") and not isinstance(value, sympy.MatrixBase):
        value = value.tolist()
    if isinstance(value, sympy.MatrixBase):
        if value.shape != (3, 3):
            raise ValueError(f"inertia: expected a 3×3 matrix, got shape {value.shape}")
        return value.applyfunc(exact)
    items = list(value)
    if len(items) == 3 and all(isinstance(r, (list, tuple)) for r in items):
        rows = [list(r) for r in items]
        if any(len(r) != 3 for r in rows):
            raise ValueError("inertia: expected a 3×3 matrix, 3 diagonal values or 6 values (Ixx, Iyy, Izz, Ixy, Iyz, Ixz)")
        m = sympy.Matrix([[exact(v) for v in r] for r in rows])
    elif len(items) == 3:
        m = sympy.diag(*[exact(v) for v in items])
    elif len(items) == 6:
        xx, yy, zz, xy, yz, xz = (exact(v) for v in items)
        m = sympy.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    else:
        raise ValueError(
            f"inertia: expected a 3×3 matrix, 3 diagonal values or 6 values (Ixx, Iyy, Izz, Ixy, Iyz, Ixz), got {len(items)} values"
        )
    if m != m.T:
        raise ValueError(f"inertia: expected a symmetric tensor, got {m.tolist()}")
    return m


@dataclass(frozen=True)
class DHLink:
    """One row of a DH table with the link's inertial and drive parameters, any of which may be
    a sympy expression (plain numbers are made exact with :func:`exact`).

    The meaning is that of :class:`robodyn.DHLink`: a revolute joint's variable replaces θ
    (θ = q + offset), a prismatic joint's replaces d (d = q + offset); ``com`` is the centre of
    mass in the link frame; ``inertia`` the tensor about the centre of mass in link axes (a 3×3
    matrix, the diagonal (3,), or (Ixx, Iyy, Izz, Ixy, Iyz, Ixz)); ``motor_inertia`` Jm and
    ``gear_ratio`` G add I_act = G²·Jm to Hᵢᵢ.
    """

    a: Any = 0
    alpha: Any = 0
    d: Any = 0
    theta: Any = 0
    offset: Any = 0
    joint: str = "revolute"
    mass: Any = 0
    com: Any = (0, 0, 0)
    inertia: Any = None
    motor_inertia: Any = 0
    gear_ratio: Any = 1
    name: str | None = None

    def __post_init__(self) -> None:
        kinds = {"revolute": "revolute", "r": "revolute", "continuous": "revolute", "prismatic": "prismatic", "p": "prismatic"}
        if not isinstance(self.joint, str) or self.joint.lower() not in kinds:
            raise ValueError(f'joint: expected "revolute" or "prismatic", got {self.joint!r}')
        set_ = object.__setattr__
        set_(self, "joint", kinds[self.joint.lower()])
        for field in ("a", "d", "mass", "motor_inertia", "gear_ratio"):
            set_(self, field, exact(getattr(self, field)))
        for field in ("alpha", "theta"):
            set_(self, field, exact(getattr(self, field), angle=True))
        set_(self, "offset", exact(self.offset, angle=self.joint == "revolute"))
        set_(self, "com", _vector("com", self.com, 3))
        set_(self, "inertia", _inertia(self.inertia))

    @classmethod
    def from_numeric(cls, link: Any) -> "DHLink":
        """The exact counterpart of a :class:`robodyn.DHLink`."""
        return cls(
            a=link.a,
            alpha=link.alpha,
            d=link.d,
            theta=link.theta,
            offset=link.offset,
            joint=link.joint,
            mass=link.mass,
            com=tuple(link.com),
            inertia=[[float(v) for v in row] for row in link.inertia],
            motor_inertia=link.motor_inertia,
            gear_ratio=link.gear_ratio,
            name=link.name,
        )

    def transform(self, q: sympy.Expr, convention: str) -> sympy.Matrix:
        """Aᵢ(q): the standard Rot_z(θ)·Trans_z(d)·Trans_x(a)·Rot_x(α) or the modified
        Rot_x(α)·Trans_x(a)·Rot_z(θ)·Trans_z(d)."""
        theta, d = self.theta, self.d
        if self.joint == "revolute":
            theta = q + self.offset
        else:
            d = q + self.offset
        if convention == "standard":
            return _rot_z(theta) * _trans(0, 0, d) * _trans(self.a, 0, 0) * _rot_x(self.alpha)
        return _rot_x(self.alpha) * _trans(self.a, 0, 0) * _rot_z(theta) * _trans(0, 0, d)

    def pseudo_inertia(self) -> sympy.Matrix:
        """The pseudo-inertia matrix Jᵢ = ∫ r̄ r̄ᵀ dm in the link frame (r̄ homogeneous):
        upper-left ½ tr(I)·1 − I + m c cᵀ, upper-right m c, lower-right m."""
        m, c, i = self.mass, self.com, self.inertia
        upper = sympy.eye(3) * i.trace() / 2 - i + m * c * c.T
        j = sympy.zeros(4, 4)
        j[:3, :3] = upper
        j[:3, 3] = m * c
        j[3, :3] = m * c.T
        j[3, 3] = m
        return j


def _rot_z(t: sympy.Expr) -> sympy.Matrix:
    c, s = sympy.cos(t), sympy.sin(t)
    return sympy.Matrix([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def _rot_x(t: sympy.Expr) -> sympy.Matrix:
    c, s = sympy.cos(t), sympy.sin(t)
    return sympy.Matrix([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def _trans(x: Any, y: Any, z: Any) -> sympy.Matrix:
    return sympy.Matrix([[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])


def _trig_simplifier(q: Sequence[sympy.Symbol]) -> Callable[[sympy.Expr], sympy.Expr]:
    """A simplifier for the polynomials in sin qᵢ, cos qᵢ that the equations of motion are:
    expand the trigonometric functions of sums, reduce modulo sin² qᵢ + cos² qᵢ = 1 (a
    polynomial division, far faster than ``sympy.simplify``), then let ``trigsimp`` gather
    products back into sines and cosines of sums."""
    n = len(q)
    s = sympy.symbols(f"_s1:{n + 1}")
    c = sympy.symbols(f"_c1:{n + 1}")
    to = {}
    for i in range(n):
        to[sympy.sin(q[i])] = s[i]
        to[sympy.cos(q[i])] = c[i]
    back = {**{s[i]: sympy.sin(q[i]) for i in range(n)}, **{c[i]: sympy.cos(q[i]) for i in range(n)}}
    relations = [s[i] ** 2 + c[i] ** 2 - 1 for i in range(n)]

    def simplify(e: sympy.Expr) -> sympy.Expr:
        e = sympy.expand(sympy.expand_trig(e))
        if e == 0:
            return e
        p = e.xreplace(to)
        if p.has(sympy.sin, sympy.cos):  # trigonometric functions of other arguments
            return sympy.simplify(e)
        num, den = sympy.fraction(sympy.together(p))
        if den.is_number:
            num, den = p, sympy.Integer(1)
        _, r = sympy.reduced(sympy.expand(num), relations, *s, *c)
        return sympy.trigsimp(sympy.factor_terms(r).xreplace(back)) / den

    return simplify


class EquationsOfMotion:
    """τ = H(q) q̈ + C(q, q̇) q̇ + G(q) of a serial chain, in closed form.

    ``q``, ``qd`` and ``qdd`` are column matrices of the joint symbols q1…qn, qd1…qdn (q̇) and
    qdd1…qddn (q̈); ``H`` (n×n), ``C`` (n×n) and ``G`` (n×1) are sympy matrices in them and in
    the links' own symbols. The Uicker–Paul terms and the Christoffel symbols are methods
    taking Python (0-based) indices: the chapter's D₁₁ is ``D(0, 0)``.
    """

    def __init__(self, links: Sequence[DHLink], convention: str, gravity: sympy.Matrix, base: sympy.Matrix, method: str, simplify: bool):
        self.links = tuple(links)
        self.convention = convention
        self.gravity = gravity
        self.base = base
        self.method = method
        n = len(links)
        self.n = n
        self.q = sympy.Matrix(sympy.symbols(f"q1:{n + 1}", real=True))
        self.qd = sympy.Matrix(sympy.symbols(f"qd1:{n + 1}", real=True))
        self.qdd = sympy.Matrix(sympy.symbols(f"qdd1:{n + 1}", real=True))
        self._simplify = _trig_simplifier(list(self.q)) if simplify else (lambda e: e)
        # ⁰Tᵢ for i = 0..n (⁰T₀ the base).
        poses = [base]
        for i, link in enumerate(links):
            poses.append(poses[-1] * link.transform(self.q[i], convention))
        self.poses = poses
        self._U: dict = {}
        self._pseudo = [link.pseudo_inertia() for link in links]
        self._act = [link.gear_ratio**2 * link.motor_inertia for link in links]
        if method == "lagrange":
            H = sympy.Matrix([[self.D(i, k) for k in range(n)] for i in range(n)])
            G = sympy.Matrix([self.D(i) for i in range(n)])
            C = self._christoffel_matrix(self.D)
        else:
            tau = self._newton_euler()
            H = tau.jacobian(self.qdd).applyfunc(self._simplify)
            at_rest = {s: 0 for s in list(self.qd) + list(self.qdd)}
            G = tau.subs(at_rest).applyfunc(self._simplify)
            self.H = H
            C = self._christoffel_matrix(self.christoffel)
            self._tau_newton_euler = tau
        self.H, self.C, self.G = H, C, G

    def _christoffel_matrix(self, symbol: Callable) -> sympy.Matrix:
        """Cᵢₖ = Σₘ symbol(i, k, m) q̇ₘ."""
        n = self.n
        return sympy.Matrix(
            [[self._simplify(sum((symbol(i, k, m) * self.qd[m] for m in range(n)), sympy.Integer(0))) for k in range(n)] for i in range(n)]
        )

    # --- Uicker–Paul ---------------------------------------------------------------

    def U(self, i: int, j: int, k: int | None = None) -> sympy.Matrix:
        """Uᵢⱼ = ∂⁰Tᵢ/∂qⱼ, or Uᵢⱼₖ = ∂²⁰Tᵢ/∂qⱼ∂qₖ (zero where j or k exceeds i); link indices
        0…n−1 (link i is moved by joints 0…i)."""
        key = (i, j, k)
        if key not in self._U:
            t = self.poses[i + 1]
            if j > i or (k is not None and k > i):
                self._U[key] = sympy.zeros(4, 4)
            elif k is None:
                self._U[key] = t.diff(self.q[j])
            else:
                self._U[key] = self.U(i, j).diff(self.q[k])
        return self._U[key]

    def D(self, i: int, k: int | None = None, m: int | None = None) -> sympy.Expr:
        """The Uicker–Paul terms: ``D(i, k)`` = Dᵢₖ = Σⱼ Tr(Uⱼₖ Jⱼ Uⱼᵢᵀ) + I_act,i δᵢₖ (= Hᵢₖ);
        ``D(i, k, m)`` = Dᵢₖₘ = Σⱼ Tr(Uⱼₖₘ Jⱼ Uⱼᵢᵀ) (the coefficient of q̇ₖ q̇ₘ in τᵢ, equal to
        the Christoffel symbol cᵢₖₘ); ``D(i)`` = Dᵢ = −Σⱼ mⱼ gᵀ Uⱼᵢ r̄ⱼ (= Gᵢ)."""
        n = self.n
        for name, v in (("i", i), ("k", k), ("m", m)):
            if v is not None and not (isinstance(v, int) and 0 <= v < n):
                raise ValueError(f"{name}: expected a joint index in 0..{n - 1}, got {v!r}")
        zero = sympy.Integer(0)
        if k is None:
            if m is not None:
                raise ValueError("m: given without k")
            g = sympy.Matrix([*self.gravity, 0]).T
            e = sum(
                (-self.links[j].mass * (g * self.U(j, i) * sympy.Matrix([*self.links[j].com, 1]))[0, 0] for j in range(i, n)),
                zero,
            )
        elif m is None:
            e = sum(((self.U(j, k) * self._pseudo[j] * self.U(j, i).T).trace() for j in range(max(i, k), n)), zero)
            if i == k:
                e += self._act[i]
        else:
            e = sum(((self.U(j, k, m) * self._pseudo[j] * self.U(j, i).T).trace() for j in range(max(i, k, m), n)), zero)
        return self._simplify(e)

    def christoffel(self, i: int, j: int, k: int) -> sympy.Expr:
        """The Christoffel symbol of the first kind of H,
        cᵢⱼₖ = ½ (∂Hᵢⱼ/∂qₖ + ∂Hᵢₖ/∂qⱼ − ∂Hⱼₖ/∂qᵢ), so that Cᵢⱼ = Σₖ cᵢⱼₖ q̇ₖ."""
        n = self.n
        for name, v in (("i", i), ("j", j), ("k", k)):
            if not (isinstance(v, int) and 0 <= v < n):
                raise ValueError(f"{name}: expected a joint index in 0..{n - 1}, got {v!r}")
        H, q = self.H, self.q
        return self._simplify((H[i, j].diff(q[k]) + H[i, k].diff(q[j]) - H[j, k].diff(q[i])) / 2)

    # --- Newton–Euler --------------------------------------------------------------

    def _newton_euler(self) -> sympy.Matrix:
        """τ by the recursive Newton–Euler equations, every vector in base-frame axes."""
        n, links = self.n, self.links
        qd, qdd = self.qd, self.qdd
        g = self.gravity
        zero3 = sympy.zeros(3, 1)
        # Joint i's axis sᵢ and a point Pᵢ on it: for standard DH the z axis and origin of
        # frame i−1, for modified DH those of frame i.
        frame = (lambda i: self.poses[i]) if self.convention == "standard" else (lambda i: self.poses[i + 1])
        w, wd, a_p = zero3, zero3, zero3  # of the body before joint i, at point P_prev
        p_prev = self.base[:3, 3]
        bodies = []
        for i, link in enumerate(links):
            t = frame(i)
            s, p = t[:3, 2], t[:3, 3]
            r = p - p_prev
            # Acceleration of the parent body's point that coincides with Pᵢ.
            a_p = a_p + wd.cross(r) + w.cross(w.cross(r))
            if link.joint == "revolute":
                w_new = w + s * qd[i]
                wd = wd + s * qdd[i] + w.cross(s * qd[i])
            else:
                w_new = w
                a_p = a_p + 2 * w.cross(s * qd[i]) + s * qdd[i]
            w = w_new
            ti = self.poses[i + 1]
            c = (ti * sympy.Matrix([*link.com, 1]))[:3, 0]
            rc = c - p
            a_c = a_p + wd.cross(rc) + w.cross(w.cross(rc))
            rot = ti[:3, :3]
            inertia = rot * link.inertia * rot.T
            f = link.mass * (a_c - g)
            mom = inertia * wd + w.cross(inertia * w) + rc.cross(f)  # about Pᵢ
            bodies.append((s, p, f, mom))
            p_prev = p
        tau = sympy.zeros(n, 1)
        f_out, m_out, p_out = zero3, zero3, None
        for i in reversed(range(n)):
            s, p, f, mom = bodies[i]
            f_tot = f + f_out
            m_tot = mom + m_out + ((p_out - p).cross(f_out) if p_out is not None else zero3)
            tau[i] = (s.T * (m_tot if links[i].joint == "revolute" else f_tot))[0, 0] + self._act[i] * qdd[i]
            f_out, m_out, p_out = f_tot, m_tot, p
        return tau

    # --- results -------------------------------------------------------------------

    @property
    def h(self) -> sympy.Matrix:
        """The Coriolis and centrifugal torques C(q, q̇) q̇ (n×1)."""
        return (self.C * self.qd).applyfunc(self._simplify)

    def tau(self, qdd: Any = None) -> sympy.Matrix:
        """τ = H q̈ + C q̇ + G (n×1); ``qdd`` defaults to the symbols ``self.qdd`` and may be
        numbers or expressions (n of them)."""
        if qdd is None:
            acc = self.qdd
        else:
            acc = _vector("qdd", qdd, self.n)
        return self.H * acc + self.C * self.qd + self.G

    def latex(self, expr: Any = None) -> str:
        """LaTeX of ``expr`` (default: the n equations τᵢ = …, one per line of an ``aligned``
        block), with q̇ and q̈ written as \\dot q and \\ddot q."""
        names = {}
        for i in range(self.n):
            names[self.q[i]] = f"q_{{{i + 1}}}"
            names[self.qd[i]] = f"\\dot{{q}}_{{{i + 1}}}"
            names[self.qdd[i]] = f"\\ddot{{q}}_{{{i + 1}}}"
        if expr is not None:
            return sympy.latex(expr, symbol_names=names)
        tau = self.tau()
        lines = [f"\\tau_{{{i + 1}}} &= {sympy.latex(tau[i], symbol_names=names)}" for i in range(self.n)]
        return "\\begin{aligned}\n" + " \\\\\n".join(lines) + "\n\\end{aligned}"

    def free_symbols(self) -> set:
        """The symbols of the links and of gravity (those besides q, q̇, q̈)."""
        joint = set(self.q) | set(self.qd) | set(self.qdd)
        out = set()
        for m in (self.H, self.C, self.G):
            out |= m.free_symbols
        return out - joint

    def lambdify(self, subs: dict | None = None) -> "NumericEquations":
        """Numeric functions of H(q), C(q, q̇), G(q) and τ(q, q̇, q̈) (numpy arrays in and out),
        after substituting ``subs`` for the links' symbols; every other symbol must be given."""
        subs = dict(subs or {})
        H, C, G = (m.subs(subs) for m in (self.H, self.C, self.G))
        joint = set(self.q) | set(self.qd)
        left = (H.free_symbols | C.free_symbols | G.free_symbols) - joint
        if left:
            raise ValueError(
                f"subs: expected values for every symbol besides q and qd, got none for {sorted(map(str, left))}"
            )
        q, qd = list(self.q), list(self.qd)
        return NumericEquations(
            n=self.n,
            _H=sympy.lambdify([q], H, "numpy"),
            _C=sympy.lambdify([q, qd], C, "numpy"),
            _G=sympy.lambdify([q], G, "numpy"),
        )

    def __repr__(self) -> str:
        return f"EquationsOfMotion(n={self.n}, method={self.method!r}, convention={self.convention!r})"


@dataclass(frozen=True)
class NumericEquations:
    """H(q), C(q, q̇), G(q) and τ(q, q̇, q̈) as numpy functions: one state (arrays of shape
    (n,)) gives (n, n) or (n,); a batch (N, n) gives (N, n, n) or (N, n), row by row."""

    n: int
    _H: Callable
    _C: Callable
    _G: Callable

    def _args(self, **arrays: Any):
        """The arguments as (N, n) float arrays with one N, and whether they were a batch."""
        import numpy as np

        out, rows, batched = [], None, None
        for name, x in arrays.items():
            a = np.asarray(x, dtype=float)
            if a.ndim not in (1, 2) or a.shape[-1] != self.n:
                raise ValueError(f"{name}: expected shape ({self.n},) or (N, {self.n}), got {a.shape}")
            if not np.isfinite(a).all():
                raise ValueError(f"{name}: expected finite numbers, got {a[~np.isfinite(a)][0]}")
            if batched is None:
                batched = a.ndim == 2
            elif batched != (a.ndim == 2):
                raise ValueError(f"{name}: expected shape {'(N, n)' if batched else '(n,)'} like the first argument, got {a.shape}")
            a = np.atleast_2d(a)
            if rows is not None and len(a) != rows:
                raise ValueError(f"{name}: expected {rows} rows like the first argument, got {len(a)}")
            rows = len(a)
            out.append(a)
        return out, batched

    def _run(self, f: Callable, shape: tuple, **arrays: Any):
        import numpy as np

        args, batched = self._args(**arrays)
        result = np.array([np.array(f(*row), dtype=float).reshape(shape) for row in zip(*args)]).reshape((-1, *shape))
        return result if batched else result[0]

    def H(self, q: Any):
        return self._run(self._H, (self.n, self.n), q=q)

    def C(self, q: Any, qd: Any):
        return self._run(self._C, (self.n, self.n), q=q, qd=qd)

    def G(self, q: Any):
        return self._run(self._G, (self.n,), q=q)

    def tau(self, q: Any, qd: Any, qdd: Any):
        import numpy as np

        (q2, qd2, qdd2), batched = self._args(q=q, qd=qd, qdd=qdd)
        tau = np.einsum("kij,kj->ki", self.H(q2), qdd2) + np.einsum("kij,kj->ki", self.C(q2, qd2), qd2) + self.G(q2)
        return tau if batched else tau[0]


def _robot_base(robot: Any, first: DHLink, convention: str) -> sympy.Matrix:
    """The robot's base pose: the first joint's frame at q = 0 is base · (the fixed part of A₁
    before the joint's motion)."""
    import numpy as np

    poses = np.asarray(robot._skeleton([0.0] * robot.n)[0], dtype=float).reshape(-1, 4, 4)
    f = lambda e: float(e.evalf())  # noqa: E731
    if convention == "standard":
        fixed = _rot_z(first.offset) if first.joint == "revolute" else _rot_z(first.theta) * _trans(0, 0, first.offset)
    else:
        angle, d = (first.offset, first.d) if first.joint == "revolute" else (first.theta, first.offset)
        fixed = _rot_x(first.alpha) * _trans(first.a, 0, 0) * _rot_z(angle) * _trans(0, 0, d)
    fixed_num = np.array(fixed.applyfunc(f).tolist(), dtype=float)
    base = poses[0] @ np.linalg.inv(fixed_num)
    if np.allclose(base, np.eye(4), rtol=0, atol=1e-14):
        return sympy.eye(4)
    return sympy.Matrix(4, 4, [exact(float(v)) for v in base.ravel()])


def equations_of_motion(
    robot_or_links: Any,
    method: str = "lagrange",
    *,
    convention: str = "standard",
    gravity: Any = None,
    base: Any = None,
    simplify: bool = True,
) -> EquationsOfMotion:
    """The closed-form equation of motion τ = H(q) q̈ + C(q, q̇) q̇ + G(q) of a serial DH chain.

    ``robot_or_links``: a :class:`robodyn.Robot` built from a DH table (its convention, gravity
    and base are used; its numbers become exact), or a list of :class:`DHLink` (then
    ``convention`` "standard" or "modified", ``gravity`` a 3-vector, default (0, 0, −9.81),
    and ``base`` a 4×4 pose, default the identity, apply). ``method``: "lagrange"
    (Uicker–Paul) or "newton-euler" (recursive Newton–Euler). ``simplify=False`` skips the
    simplification of every entry (faster for numbers-only chains meant for ``lambdify``).
    """
    if method not in _METHODS:
        raise ValueError(f'method: expected "lagrange" or "newton-euler", got {method!r}')
    if convention not in ("standard", "modified"):
        raise ValueError(f'convention: expected "standard" or "modified", got {convention!r}')
    from ._robodyn import Robot

    if isinstance(robot_or_links, Robot):
        robot = robot_or_links
        numeric = robot.dh_table()
        if numeric is None:
            raise ValueError(
                "robot_or_links: expected a robot built from a DH table or a list of robodyn.symbolic.DHLink, "
                f"got the robot {robot.name!r}, which was not built from a DH table"
            )
        conv = robot.dh_convention
        if gravity is not None or base is not None or convention != "standard":
            raise ValueError("convention, gravity, base: taken from the robot; give them only with a list of links")
        links = [DHLink.from_numeric(l) for l in numeric]
        convention = conv
        grav = sympy.Matrix([exact(float(v)) for v in robot.gravity])
        base_m = _robot_base(robot, links[0], convention)
    else:
        try:
            links = list(robot_or_links)
        except TypeError:
            raise TypeError(
                f"robot_or_links: expected a Robot or a list of robodyn.symbolic.DHLink, got {type(robot_or_links).__name__}"
            ) from None
        if not links:
            raise ValueError("robot_or_links: expected at least one link, got none")
        for i, l in enumerate(links):
            if not isinstance(l, DHLink):
                from ._robodyn import DHLink as NumericDHLink

                if isinstance(l, NumericDHLink):
                    links[i] = DHLink.from_numeric(l)
                else:
                    raise TypeError(f"robot_or_links[{i}]: expected a robodyn.symbolic.DHLink, got {type(l).__name__}")
        grav = _vector("gravity", (0, 0, sympy.Rational(-981, 100)) if gravity is None else gravity, 3)
        if base is None:
            base_m = sympy.eye(4)
        else:
            if hasattr(base, "tolist") and not isinstance(base, sympy.MatrixBase):
                base = base.tolist()
            base_m = sympy.Matrix(base).applyfunc(exact)
            if base_m.shape != (4, 4):
                raise ValueError(f"base: expected a 4×4 pose, got shape {base_m.shape}")
    eom = EquationsOfMotion(links, convention, grav, base_m, method, simplify)
    if isinstance(robot_or_links, Robot):
        _check_against(eom, robot_or_links)
    return eom


def _check_against(eom: EquationsOfMotion, robot: Any) -> None:
    """H and G at one configuration against the robot's own algorithms: a robot whose
    inertial or drive parameters were changed after it was built from its DH table would
    otherwise give equations of the table, not of the robot."""
    import numpy as np

    q = np.linspace(0.3, 0.9, robot.n)
    state = dict(zip(eom.q, q))
    H = np.array(eom.H.subs(state).evalf(), dtype=float)
    G = np.array(eom.G.subs(state).evalf(), dtype=float).ravel()
    H_ref, G_ref = robot.mass_matrix(q), robot.gravity_torques(q)
    scale_h, scale_g = max(np.abs(H_ref).max(), 1e-300), max(np.abs(G_ref).max(), 1.0)
    if not (np.allclose(H, H_ref, rtol=1e-9, atol=1e-9 * scale_h) and np.allclose(G, G_ref, rtol=1e-9, atol=1e-9 * scale_g)):
        raise ValueError(
            "robot_or_links: expected a robot whose model is its DH table, got one whose inertial or drive "
            "parameters differ from the table it was built from; pass its links as robodyn.symbolic.DHLink instead"
        )
