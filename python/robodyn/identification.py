"""Dynamic parameter identification: base parameters, excitation trajectories, estimation.

The equation of motion is linear in the inertial parameters, τ = Y(q, q̇, q̈)·π
(Atkeson, An & Hollerbach 1986), with π = ``robot.inertial_parameters()`` and
Y = ``robot.regressor(q, qd, qdd)``. Not every standard parameter shows in the torques:
some have no effect and others act only in fixed linear combinations. This module

- finds the identifiable combinations, the *base parameters* π_b = β·π, numerically by a
  rank-revealing QR decomposition of regressors stacked over random states (Gautier 1990):
  :func:`base_parameters`;
- designs a periodic *excitation trajectory*, a finite Fourier series per joint (Swevers,
  Ganseman, Tükel, De Schutter & Van Brussel 1997) whose stacked base regressor is as well
  conditioned as the joint position, velocity and acceleration limits allow:
  :func:`excitation_trajectory`;
- estimates the base parameters from measured q, q̇, q̈ and τ by (weighted) least squares,
  with their standard deviations (Gautier 1997; Swevers et al. 1997): :func:`identify`;
- optionally, physically consistent standard parameters whose base parameters are nearest
  the least-squares estimate, every body's pseudo-inertia positive semi-definite (Wensing,
  Kim & Slotine 2017): :func:`physical_parameters`, ``identify(..., physical=True)``.

Needs scipy (``pip install robodyn[identification]``) for the excitation design and the
physically consistent estimate; the rest runs on numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from ._robodyn import FloatingRobot, Robot

__all__ = [
    "BaseParameters",
    "ExcitationTrajectory",
    "Identification",
    "base_parameters",
    "excitation_trajectory",
    "identify",
    "parameter_names",
    "physical_parameters",
    "pseudo_inertia",
]

_BODY = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def parameter_names(robot: Robot | FloatingRobot, friction: bool = False, motor_inertia: bool = False) -> list[str]:
    """The names of the entries of ``robot.inertial_parameters(friction, motor_inertia)``:
    ``"Izz[joint]"`` for body parameters (mx = m·cx, ...), ``"Ia[joint]"`` for G²·Jm,
    ``"Fv[joint]"`` and ``"Fc[joint]"`` for viscous and Coulomb friction; a
    ``FloatingRobot``'s root body is ``"m[root_joint]"`` and so on.
    """
    bodies, drives = _bodies_and_drives(robot)
    names = [f"{p}[{j}]" for j in bodies for p in _BODY]
    if motor_inertia:
        names += [f"Ia[{j}]" for j in drives]
    if friction:
        names += [f"Fv[{j}]" for j in drives] + [f"Fc[{j}]" for j in drives]
    return names


def _floating(robot: Robot | FloatingRobot) -> bool:
    from ._robodyn import FloatingRobot

    return isinstance(robot, FloatingRobot)


def _bodies_and_drives(robot: Robot | FloatingRobot) -> tuple[list[str], list[str]]:
    """The names of the bodies of π (a floating robot's root body is ``root_joint``'s, as
    Pinocchio's) and of the joints with drive and friction parameters."""
    joints = list(robot.joint_names)
    return joints, joints[1:] if _floating(robot) else joints


def _dimensions(robot: Robot | FloatingRobot) -> tuple[int, int]:
    """(nq, nv): the widths of q and of q̇, q̈, τ (both n for a fixed-base robot)."""
    if _floating(robot):
        return robot.nq, robot.nv  # type: ignore[union-attr]
    return robot.n, robot.n


def _model_terms(robot: Robot | FloatingRobot, friction: bool | None, motor_inertia: bool | None) -> tuple[bool, bool]:
    """The identification model's terms, None meaning as the robot's own inverse dynamics:
    the reflected motor inertia G²·Jm where the robot has any (``inverse_dynamics`` always
    includes it), and no friction (``inverse_dynamics`` adds it only with ``friction=True``)."""
    if motor_inertia is None:
        bodies = len(_bodies_and_drives(robot)[0])
        motor_inertia = bool(np.any(robot.inertial_parameters(motor_inertia=True)[10 * bodies :] != 0.0))
    if friction is None:
        friction = False
    return bool(friction), bool(motor_inertia)


def _random_states(robot: Robot | FloatingRobot, count: int, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """Joint positions within the limits (±π where none); a floating base anywhere within
    1 m of the origin in any orientation; velocities and accelerations in ±2 and ±4."""
    floating = _floating(robot)
    tree = robot.fixed_base if floating else robot  # type: ignore[union-attr]
    n = tree.n
    lo, hi = tree._joint_limits()[:2]
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    joints = rng.uniform(lo, hi, size=(count, n))
    if floating:
        quat = rng.standard_normal((count, 4))
        quat /= np.linalg.norm(quat, axis=1, keepdims=True)
        q = np.hstack([rng.uniform(-1.0, 1.0, size=(count, 3)), quat, joints])
    else:
        q = joints
    nv = _dimensions(robot)[1]
    qd = rng.uniform(-2.0, 2.0, size=(count, nv))
    qdd = rng.uniform(-4.0, 4.0, size=(count, nv))
    return q, qd, qdd


def _format_combination(coefficients: dict[str, float]) -> str:
    parts: list[str] = []
    for name, c in coefficients.items():
        if not parts:
            parts.append(name if c == 1.0 else f"{c:.6g}·{name}")
            continue
        sign = "-" if c < 0 else "+"
        mag = abs(c)
        parts.append(f"{sign} {name}" if mag == 1.0 else f"{sign} {mag:.6g}·{name}")
    return " ".join(parts)


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a robot: π_b = β·π, and Y·π = Y[:, independent]·π_b.

    Attributes:
        independent: indices (into π) of the standard parameters kept, one per base
            parameter; each base parameter is that standard parameter plus the multiples of
            the dependent ones that act with it.
        dependent: indices of the standard parameters folded into the base ones.
        unidentifiable: the dependent parameters with no effect on τ at all.
        beta: the (b, p) map from standard to base parameters, π_b = beta @ pi.
        names: the base parameters in terms of the standard ones, e.g.
            ``"Izz[q1] + 1·m[q2]"``.
        standard_names: the names of the p standard parameters.
        friction, motor_inertia: the layout of π (see ``Robot.inertial_parameters``).
    """

    independent: np.ndarray
    dependent: np.ndarray
    unidentifiable: np.ndarray
    beta: np.ndarray
    names: list[str]
    standard_names: list[str]
    friction: bool = False
    motor_inertia: bool = False

    @property
    def count(self) -> int:
        """The number b of base parameters."""
        return len(self.independent)

    def from_standard(self, pi: npt.ArrayLike) -> np.ndarray:
        """π_b = β·π for a standard parameter vector (or a stack of them, (..., p))."""
        return np.asarray(pi, dtype=float) @ self.beta.T

    def to_standard(self, pi_b: npt.ArrayLike) -> np.ndarray:
        """A standard parameter vector with these base parameters: the kept parameters take
        the base values, the dependent ones zero (one of many; not in general physical)."""
        pi_b = np.asarray(pi_b, dtype=float)
        out = np.zeros(pi_b.shape[:-1] + (self.beta.shape[1],))
        out[..., self.independent] = pi_b
        return out

    def regressor(self, y: npt.ArrayLike) -> np.ndarray:
        """The base regressor: the kept columns of a regressor (..., p) → (..., b)."""
        return np.asarray(y, dtype=float)[..., self.independent]


def base_parameters(
    robot: Robot | FloatingRobot,
    *,
    friction: bool | None = None,
    motor_inertia: bool | None = None,
    samples: int | None = None,
    tol: float = 1e-8,
    seed: int = 0,
) -> BaseParameters:
    """The base parameters of `robot` (Gautier 1990), found numerically.

    `friction`, `motor_inertia`: the terms of the identification model; None (the default)
    means as the robot's own inverse dynamics: the reflected motor inertia where the robot
    has any, no friction.

    The regressors of `samples` random states (default max(100, 2p); positions within the
    joint limits, or ±π where none; a floating base in any pose) are stacked into W
    (samples·nv × p) and factored by
    Householder QR, columns taken in the order of π: a column whose component orthogonal to
    the earlier ones is below `tol` times the largest such component is dependent, so
    W[:, dependent] = W[:, independent]·K and W·π = W[:, independent]·(π_1 + K·π_2). Taking
    the columns in order keeps parameters of bodies near the base and groups those of
    outer bodies into them, the convention of Khalil & Dombre's closed-form rules
    (e.g. Izz₁ + m₂l₁² for a planar arm). Coefficients below 1e-10 of the largest are
    dropped.
    """
    n = _dimensions(robot)[1]
    friction, motor_inertia = _model_terms(robot, friction, motor_inertia)
    p = len(parameter_names(robot, friction, motor_inertia))
    if samples is None:
        samples = max(100, 2 * p)
    if samples * n < p:
        raise ValueError(f"samples: expected at least {-(-p // max(n, 1))} states for {p} parameters, got {samples}")
    rng = np.random.default_rng(seed)
    q, qd, qdd = _random_states(robot, samples, rng)
    w = robot.regressor_stack(q, qd, qdd, friction=friction, motor_inertia=motor_inertia)
    norms = np.linalg.norm(w, axis=0)
    scale = norms.max() if norms.size else 1.0
    # Columns scaled to unit norm (zero columns stay zero), so that parameters of very
    # different magnitudes are judged alike.
    ws = w / np.where(norms > 0, norms, 1.0)
    r = np.linalg.qr(ws, mode="r")
    diag = np.abs(np.diag(r))
    keep = (diag > tol * max(diag.max(initial=0.0), 1e-300)) & (norms > 1e-11 * scale)
    independent = np.flatnonzero(keep)
    dependent = np.flatnonzero(~keep)
    w1 = w[:, independent]
    k = np.linalg.lstsq(w1, w[:, dependent], rcond=None)[0] if dependent.size else np.zeros((independent.size, 0))
    if k.size:
        k[np.abs(k) < 1e-10 * max(np.abs(k).max(), 1.0)] = 0.0
    beta = np.zeros((independent.size, p))
    beta[np.arange(independent.size), independent] = 1.0
    beta[:, dependent] = k
    std_names = parameter_names(robot, friction, motor_inertia)
    names = []
    for row in range(independent.size):
        coeffs = {std_names[independent[row]]: 1.0}
        for col, d in enumerate(dependent):
            if k[row, col] != 0.0:
                coeffs[std_names[d]] = float(k[row, col])
        names.append(_format_combination(coeffs))
    unidentifiable = dependent[~np.any(k != 0.0, axis=0)] if dependent.size else dependent
    return BaseParameters(
        independent=independent,
        dependent=dependent,
        unidentifiable=unidentifiable,
        beta=beta,
        names=names,
        standard_names=std_names,
        friction=friction,
        motor_inertia=motor_inertia,
    )


@dataclass
class ExcitationTrajectory:
    """A periodic joint trajectory, a finite Fourier series per joint (Swevers et al. 1997):

        qᵢ(t) = q0ᵢ + Σₗ aᵢₗ/(ω_f l)·sin(ω_f l t) − bᵢₗ/(ω_f l)·cos(ω_f l t),  ω_f = 2π/period,

    l = 1 … harmonics. ``sample(t)`` gives (q, q̇, q̈); ``torque(robot)`` the inverse-dynamics
    torque along it, a ``torque=`` callable for ``Robot.simulate``; ``computed_torque(robot,
    kp, kd)`` a tracking controller for it.

    Attributes:
        period, q0 (n,), a and b (n, harmonics), condition (the condition number of the
        stacked base regressor on `times`), times (the samples it was optimised on).
    """

    period: float
    q0: np.ndarray
    a: np.ndarray
    b: np.ndarray
    condition: float = float("nan")
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def n(self) -> int:
        return int(self.q0.shape[0])

    @property
    def harmonics(self) -> int:
        return int(self.a.shape[1])

    @property
    def duration(self) -> float:
        return self.period

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at time(s) t: shapes (n,) for a scalar t, (len(t), n) for an array."""
        t_arr = np.asarray(t, dtype=float)
        scalar = t_arr.ndim == 0
        tt = np.atleast_1d(t_arr)[:, None]
        wf = 2.0 * np.pi / self.period
        l = np.arange(1, self.harmonics + 1, dtype=float)[None, :]
        s, c = np.sin(wf * l * tt), np.cos(wf * l * tt)  # (T, H)
        q = self.q0[None, :] + (s / (wf * l)) @ self.a.T - (c / (wf * l)) @ self.b.T
        qd = c @ self.a.T + s @ self.b.T
        qdd = (-s * wf * l) @ self.a.T + (c * wf * l) @ self.b.T
        if scalar:
            return q[0], qd[0], qdd[0]
        return q, qd, qdd

    def torque(self, robot: Robot, friction: bool = False) -> Callable[[float, Any, Any], np.ndarray]:
        """τ(t) = inverse_dynamics(q(t), q̇(t), q̈(t)): an open-loop ``torque=`` for ``simulate``
        (the measured state is ignored)."""

        def tau(t: float, q: Any = None, qd: Any = None) -> np.ndarray:
            qs, qds, qdds = self.sample(t)
            return robot.inverse_dynamics(qs, qds, qdds, friction=friction)

        return tau

    def computed_torque(
        self, robot: Robot, kp: float | npt.ArrayLike, kd: float | npt.ArrayLike
    ) -> Callable[[float, Any, Any], np.ndarray]:
        """A computed-torque tracking controller for this trajectory with the model `robot`,
        τ = H(q)(q̈_d + K_d ė + K_p e) + C(q, q̇)q̇ + G(q), e = q_d − q, as a ``torque=``
        callable."""
        kp_arr = np.broadcast_to(np.asarray(kp, dtype=float), (self.n,))
        kd_arr = np.broadcast_to(np.asarray(kd, dtype=float), (self.n,))

        def tau(t: float, q: Any, qd: Any) -> np.ndarray:
            qs, qds, qdds = self.sample(t)
            q = np.asarray(q, dtype=float)
            qd = np.asarray(qd, dtype=float)
            v = qdds + kd_arr * (qds - qd) + kp_arr * (qs - q)
            return robot.inverse_dynamics(q, qd, v)

        return tau


def _limits(value: Any, n: int, default: np.ndarray, name: str) -> np.ndarray:
    if value is None:
        return default
    arr = np.asarray(value, dtype=float)
    try:
        return np.broadcast_to(arr, default.shape).astype(float)
    except ValueError:
        raise ValueError(f"{name}: expected a scalar or shape {default.shape}, got shape {arr.shape}") from None


def excitation_trajectory(
    robot: Robot,
    period: float,
    harmonics: int,
    *,
    q0: npt.ArrayLike | None = None,
    qlim: npt.ArrayLike | None = None,
    qdlim: npt.ArrayLike | None = None,
    qddlim: npt.ArrayLike | None = None,
    samples: int = 100,
    friction: bool | None = None,
    motor_inertia: bool | None = None,
    base: BaseParameters | None = None,
    seed: int = 0,
    maxiter: int = 200,
) -> ExcitationTrajectory:
    """An excitation trajectory for identification (Swevers et al. 1997): the Fourier
    coefficients a, b (and the offsets q0 unless given) that minimise the condition number
    of the base regressor stacked over `samples` instants of one period, subject to
    qlim[0] ≤ q(t) ≤ qlim[1], abs(q̇(t)) ≤ qdlim, abs(q̈(t)) ≤ qddlim on a grid of max(8·samples, 400)
    instants of the period.

    Limits default to the robot's joint position and velocity limits where finite and to
    ±π rad, 2 rad/s and 10 rad/s² otherwise; each is a scalar or one value per joint
    (qlim: shape (2, n)). Solved by scipy's SLSQP from a random feasible start (`seed`).
    `friction`, `motor_inertia`: as :func:`base_parameters` (None: as the robot), unless
    `base` is given.
    """
    try:
        from scipy.optimize import minimize
    except ImportError as e:  # pragma: no cover - exercised only without scipy
        raise ImportError("excitation_trajectory needs scipy: pip install robodyn[identification]") from e
    if _floating(robot):
        raise ValueError(
            "robot: expected a fixed-base Robot (the excitation is a joint trajectory; a floating "
            "base moves as its contacts let it), got a FloatingRobot"
        )
    n = robot.n
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"period: expected a positive number of seconds, got {period}")
    if int(harmonics) != harmonics or harmonics < 1:
        raise ValueError(f"harmonics: expected a positive integer, got {harmonics}")
    if samples < 2:
        raise ValueError(f"samples: expected at least 2 instants, got {samples}")
    harmonics = int(harmonics)
    limits = robot._joint_limits()
    rq = limits[:2]
    default_q = np.where(np.isfinite(rq), rq, np.array([[-np.pi], [np.pi]]))
    ql = _limits(qlim, n, default_q, "qlim")
    if np.any(ql[0] >= ql[1]):
        raise ValueError(f"qlim: expected lower < upper for every joint, got {ql.tolist()}")
    rqd = limits[2]
    qdlim_default = np.where(np.isfinite(rqd) & (rqd > 0), rqd, 2.0)
    qdl = _limits(qdlim, n, qdlim_default, "qdlim")
    qddl = _limits(qddlim, n, np.full(n, 10.0), "qddlim")
    if np.any(qdl <= 0) or np.any(qddl <= 0):
        raise ValueError("qdlim, qddlim: expected positive limits")
    if base is None:
        base = base_parameters(robot, friction=friction, motor_inertia=motor_inertia, seed=seed)
    friction, motor_inertia = base.friction, base.motor_inertia
    times = np.linspace(0.0, period, samples, endpoint=False)
    fixed_q0 = None if q0 is None else _limits(q0, n, np.zeros(n), "q0")
    wf = 2.0 * np.pi / period
    nh = n * harmonics

    def unpack(x: np.ndarray) -> ExcitationTrajectory:
        a = x[:nh].reshape(n, harmonics)
        b = x[nh : 2 * nh].reshape(n, harmonics)
        off = fixed_q0 if fixed_q0 is not None else x[2 * nh :]
        return ExcitationTrajectory(period, np.array(off), a, b, times=times)

    def cond(x: np.ndarray) -> float:
        q, qd, qdd = unpack(x).sample(times)
        w = base.regressor(robot.regressor_stack(q, qd, qdd, friction=friction, motor_inertia=motor_inertia))
        # κ(W) = sqrt(λmax/λmin) of WᵀW: a small symmetric eigenproblem, much cheaper than
        # the SVD of the tall W (and as accurate for the condition numbers sought here).
        lam = np.linalg.eigvalsh(w.T @ w)
        return float(np.sqrt(lam[-1] / lam[0])) if lam[0] > 1e-24 * lam[-1] else 1e12

    # The limits are enforced on a grid finer than the regressor's samples, so that the
    # trajectory stays within them between the grid's instants too (to well under 1%).
    grid = np.linspace(0.0, period, max(8 * samples, 400), endpoint=False)

    def constraints(x: np.ndarray) -> np.ndarray:
        q, qd, qdd = unpack(x).sample(grid)
        return np.concatenate(
            [
                (q - ql[0]).ravel(),
                (ql[1] - q).ravel(),
                (qdl - np.abs(qd)).ravel(),
                (qddl - np.abs(qdd)).ravel(),
            ]
        )

    rng = np.random.default_rng(seed)
    centre = 0.5 * (ql[0] + ql[1])
    half = 0.5 * (ql[1] - ql[0])
    # A feasible start: amplitudes small against every limit.
    l = np.arange(1, harmonics + 1, dtype=float)
    amp = np.minimum.outer(np.minimum(qdl, half * wf), np.ones(harmonics)) / (2.0 * harmonics)
    amp = np.minimum(amp, (qddl[:, None] / (wf * l[None, :])) / (2.0 * harmonics))
    a0 = rng.uniform(-1, 1, size=(n, harmonics)) * amp
    b0 = rng.uniform(-1, 1, size=(n, harmonics)) * amp
    x0 = np.concatenate([a0.ravel(), b0.ravel()] + ([] if fixed_q0 is not None else [centre]))
    res = minimize(
        lambda x: np.log(cond(x)),
        x0,
        method="SLSQP",
        constraints=[{"type": "ineq", "fun": constraints}],
        options={"maxiter": maxiter, "ftol": 1e-6},
    )
    x = res.x if np.all(constraints(res.x) >= -1e-6) else x0
    traj = unpack(x)
    traj.condition = cond(x)
    return traj


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify`.

    Attributes:
        parameters: the estimated base parameters π̂_b (b,).
        std: their standard deviations σ(π̂_b) (b,), from the residual variance.
        relative_std: 100·σ/abs(π̂_b) (%), the usual measure of how well each is identified.
        covariance: (b, b) covariance of π̂_b.
        residual: τ − Y_b·π̂_b, shape (N, n), unweighted.
        rms: root-mean-square residual per joint (n,).
        condition: condition number of the (weighted) stacked base regressor.
        base: the :class:`BaseParameters` the estimate refers to (names, maps).
        standard: with ``physical=True``, the physically consistent standard parameters
            (p,) of :func:`physical_parameters`; None otherwise.
        physical: their base parameters β·standard (b,); None without ``physical=True``.
    """

    parameters: np.ndarray
    std: np.ndarray
    relative_std: np.ndarray
    covariance: np.ndarray
    residual: np.ndarray
    rms: np.ndarray
    condition: float
    base: BaseParameters
    standard: np.ndarray | None = None
    physical: np.ndarray | None = None

    def predict(self, robot: Robot, q: npt.ArrayLike, qd: npt.ArrayLike, qdd: npt.ArrayLike) -> np.ndarray:
        """The torques the estimate predicts at the states given, (N, n) or (n,)."""
        y = self.base.regressor(
            robot.regressor(q, qd, qdd, friction=self.base.friction, motor_inertia=self.base.motor_inertia)
        )
        return y @ self.parameters


def identify(
    robot: Robot | FloatingRobot,
    q: npt.ArrayLike,
    qd: npt.ArrayLike,
    qdd: npt.ArrayLike,
    tau: npt.ArrayLike,
    *,
    friction: bool | None = None,
    motor_inertia: bool | None = None,
    base: BaseParameters | None = None,
    weights: str | npt.ArrayLike | None = None,
    physical: bool = False,
    prior: npt.ArrayLike | None = None,
) -> Identification:
    """Estimates the base parameters from N measured states and torques (arrays (N, n)) by
    least squares on the stacked base regressor, W_b·π_b = τ (Gautier 1997). For a
    ``FloatingRobot`` q is (N, nq) and qd, qdd, tau are (N, nv) (v, v̇ and the generalized
    forces, the base wrench first: what a force plate or the contact wrenches give).

    `friction`, `motor_inertia`: the terms of the model. None (the default) means as the
    robot's own inverse dynamics, so that torques computed by ``robot.inverse_dynamics`` fit
    exactly: the reflected motor inertia G²·Jm where the robot has any, no friction (pass
    ``friction=True`` for torques measured with it, or computed with
    ``inverse_dynamics(..., friction=True)``). With `base` given, its terms are used.

    `weights`: None for ordinary least squares; ``"joint"`` for the weighted estimate
    that divides each joint's rows by the standard deviation of its residual in an ordinary
    fit first (joints of very different torque noise weigh alike); or an array of weights
    per joint (n,) or per sample (N, n), each row multiplied by its weight. Standard
    deviations follow from σ² = ‖r_w‖²/(N·n − b), cov = σ²(W_wᵀW_w)⁻¹ on the weighted
    system. The robot supplies the kinematics only; its inertial parameters are not used,
    except as the default `prior` of ``physical=True``.

    `physical`: also find physically consistent standard parameters whose base projection
    is nearest the estimate in the metric of its covariance (:func:`physical_parameters`,
    with `prior`), returned as ``standard`` and ``physical``; needs scipy.
    """
    nq, n = _dimensions(robot)
    arrays = []
    for name, x in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)):
        a = np.asarray(x, dtype=float)
        width = nq if name == "q" else n
        if a.ndim != 2 or a.shape[1] != width:
            raise ValueError(f"{name}: expected shape (N, {width}), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name}: expected finite values")
        arrays.append(a)
    qa, qda, qdda, taua = arrays
    rows = qa.shape[0]
    if any(a.shape[0] != rows for a in arrays):
        raise ValueError(f"q, qd, qdd, tau: expected the same number of rows, got {[a.shape[0] for a in arrays]}")
    if base is None:
        base = base_parameters(robot, friction=friction, motor_inertia=motor_inertia)
    friction, motor_inertia = base.friction, base.motor_inertia
    b = base.count
    if rows * n <= b:
        raise ValueError(f"q: expected more than {b} torque samples (N·n) for {b} base parameters, got {rows * n}")
    w = base.regressor(robot.regressor(qa, qda, qdda, friction=friction, motor_inertia=motor_inertia))  # (N, n, b)
    if weights is None:
        wt = np.ones((rows, n))
    elif isinstance(weights, str):
        if weights != "joint":
            raise ValueError(f'weights: expected None, "joint" or an array, got {weights!r}')
        x0 = np.linalg.lstsq(w.reshape(-1, b), taua.reshape(-1), rcond=None)[0]
        r0 = taua - w @ x0
        sigma = np.sqrt(np.sum(r0**2, axis=0) / max(rows - b / n, 1.0))
        sigma = np.where(sigma > 0, sigma, max(sigma.max(initial=0.0), 1e-300))
        wt = np.broadcast_to(1.0 / sigma, (rows, n))
    else:
        warr = np.asarray(weights, dtype=float)
        try:
            wt = np.broadcast_to(warr, (rows, n))
        except ValueError:
            raise ValueError(f"weights: expected shape ({n},) or ({rows}, {n}), got {warr.shape}") from None
        if not np.all(np.isfinite(wt)) or np.any(wt < 0):
            raise ValueError("weights: expected finite non-negative weights")
    ww = (w * wt[:, :, None]).reshape(-1, b)
    tw = (taua * wt).reshape(-1)
    u, s, vt = np.linalg.svd(ww, full_matrices=False)
    if s[-1] <= s[0] * 1e-12:
        raise ValueError(
            f"q, qd, qdd: the stacked base regressor is rank-deficient (condition {s[0] / max(s[-1], 1e-300):.3e}); "
            "the data do not excite every base parameter"
        )
    x = vt.T @ ((u.T @ tw) / s)
    rw = tw - ww @ x
    dof = rows * n - b
    sigma2 = float(rw @ rw) / dof
    cov = (vt.T / s**2) @ vt * sigma2
    std = np.sqrt(np.diag(cov))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(np.abs(x) > 0, 100.0 * std / np.abs(x), np.inf)
    residual = taua - w @ x
    standard = consistent = None
    if physical:
        standard = physical_parameters(robot, base, x, cov, prior=prior)
        consistent = base.from_standard(standard)
    return Identification(
        parameters=x,
        std=std,
        relative_std=rel,
        covariance=cov,
        residual=residual,
        rms=np.sqrt(np.mean(residual**2, axis=0)),
        condition=float(s[0] / s[-1]),
        base=base,
        standard=standard,
        physical=consistent,
    )


def pseudo_inertia(body: npt.ArrayLike) -> np.ndarray:
    """The 4×4 pseudo-inertia matrix J = ∫ [r; 1][r; 1]ᵀ dm = [[Σ, h], [hᵀ, m]] of a body's ten
    standard parameters [m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (inertia about the
    body frame's origin), Σ = ½ tr(I)·1 − I ("Robotics, Chapter 4: Dynamic Analysis and
    Forces"). The parameters are those of a real mass distribution exactly when J is
    positive semi-definite (Wensing, Kim & Slotine 2017). Accepts a stack (..., 10)."""
    b = np.asarray(body, dtype=float)
    if b.shape[-1:] != (10,):
        raise ValueError(f"body: expected ten parameters per body (..., 10), got shape {b.shape}")
    m, h = b[..., 0], b[..., 1:4]
    ixx, ixy, iyy, ixz, iyz, izz = (b[..., k] for k in range(4, 10))
    inertia = np.stack(
        [
            np.stack([ixx, ixy, ixz], -1),
            np.stack([ixy, iyy, iyz], -1),
            np.stack([ixz, iyz, izz], -1),
        ],
        -2,
    )
    tr = ixx + iyy + izz
    sigma = 0.5 * tr[..., None, None] * np.eye(3) - inertia
    j = np.zeros(b.shape[:-1] + (4, 4))
    j[..., :3, :3] = sigma
    j[..., :3, 3] = h
    j[..., 3, :3] = h
    j[..., 3, 3] = m
    return j


def _body_parameters(j: np.ndarray) -> np.ndarray:
    """The inverse of :func:`pseudo_inertia`, for a stack (..., 4, 4)."""
    sigma = j[..., :3, :3]
    tr = np.trace(sigma, axis1=-2, axis2=-1)
    inertia = tr[..., None, None] * np.eye(3) - sigma
    return np.stack(
        [
            j[..., 3, 3],
            j[..., 0, 3],
            j[..., 1, 3],
            j[..., 2, 3],
            inertia[..., 0, 0],
            inertia[..., 0, 1],
            inertia[..., 1, 1],
            inertia[..., 0, 2],
            inertia[..., 1, 2],
            inertia[..., 2, 2],
        ],
        -1,
    )


def physical_parameters(
    robot: Robot | FloatingRobot,
    base: BaseParameters,
    estimate: npt.ArrayLike,
    covariance: npt.ArrayLike | None = None,
    *,
    prior: npt.ArrayLike | None = None,
    prior_weight: float = 1e-6,
    margin: float = 1e-9,
    max_evaluations: int = 300,
) -> np.ndarray:
    """Physically consistent standard parameters π (p,) whose base parameters β·π are
    nearest a base estimate π̂_b (Wensing, Kim & Slotine 2017; Sousa & Cortesão 2014):

        min  (β·π − π̂_b)ᵀ Σ⁻¹ (β·π − π̂_b) + λ·‖D(π − π₀)‖²   over π with every
             body's pseudo-inertia Jⱼ(π) ⪰ 0 and G²Jm, Fv, Fc ≥ 0,

    Σ the estimate's `covariance` (the identity when None), π₀ the `prior` (default: the
    robot's own parameters), D scaling each body's parameters by its prior mass and
    inertia, λ = `prior_weight` small, so that the prior only picks among the standard
    vectors that the data cannot tell apart. Each Jⱼ is written as LLᵀ + ε·1 (L lower
    triangular, ε = `margin` times the prior's scale) and the extras as squares, which
    makes the problem an unconstrained nonlinear least-squares one, solved by scipy's
    ``least_squares`` (Levenberg–Marquardt, analytic Jacobian) from the prior's nearest
    consistent point, for at most `max_evaluations` evaluations: a local solution, which
    near the boundary of the consistent set (a nearly singular Jⱼ) converges slowly, so
    the result can be a little farther from π̂_b than the exact nearest point. Whatever
    the stop, it passes ``robot.with_inertial_parameters(π).check_physical()``.
    """
    try:
        from scipy.optimize import least_squares
    except ImportError as e:  # pragma: no cover - exercised only without scipy
        raise ImportError("physical_parameters needs scipy: pip install robodyn[identification]") from e
    bodies, drives = _bodies_and_drives(robot)
    n, nd = len(bodies), len(drives)
    extras = (nd if base.motor_inertia else 0) + (2 * nd if base.friction else 0)
    p = 10 * n + extras
    est = np.asarray(estimate, dtype=float)
    if est.shape != (base.count,):
        raise ValueError(f"estimate: expected shape ({base.count},), got {est.shape}")
    if covariance is None:
        white = np.eye(base.count)
    else:
        cov = np.asarray(covariance, dtype=float)
        if cov.shape != (base.count, base.count):
            raise ValueError(f"covariance: expected shape ({base.count}, {base.count}), got {cov.shape}")
        # Σ^(-1/2) by the eigen-decomposition (symmetric, eigenvalues floored for rounding).
        lam, vec = np.linalg.eigh(0.5 * (cov + cov.T))
        lam = np.maximum(lam, lam.max(initial=0.0) * 1e-14 + 1e-300)
        white = (vec / np.sqrt(lam)) @ vec.T
    if prior is None:
        pi0 = robot.inertial_parameters(friction=base.friction, motor_inertia=base.motor_inertia)
    else:
        pi0 = np.asarray(prior, dtype=float)
        if pi0.shape != (p,):
            raise ValueError(f"prior: expected shape ({p},), got {pi0.shape}")
    if not np.all(np.isfinite(est)) or not np.all(np.isfinite(pi0)):
        raise ValueError("estimate, prior: expected finite values")
    j0 = pseudo_inertia(pi0[: 10 * n].reshape(n, 10))
    # Per body: the scale of its parameters (mass, and inertia about its origin).
    scale = np.maximum(np.abs(pi0[: 10 * n].reshape(n, 10)).max(axis=1), 1e-6)
    eps = margin * scale
    d = np.concatenate([np.repeat(1.0 / scale, 10), 1.0 / np.maximum(np.abs(pi0[10 * n :]), 1e-3)])
    tril = np.tril_indices(4)

    def unpack(x: np.ndarray) -> np.ndarray:
        ell = np.zeros((n, 4, 4))
        ell[:, tril[0], tril[1]] = x[: 10 * n].reshape(n, 10)
        j = ell @ np.swapaxes(ell, 1, 2) + eps[:, None, None] * np.eye(4)
        return np.concatenate([_body_parameters(j).ravel(), x[10 * n :] ** 2])

    def residual(x: np.ndarray) -> np.ndarray:
        pi = unpack(x)
        return np.concatenate([white @ (base.beta @ pi - est), np.sqrt(prior_weight) * d * (pi - pi0)])

    outer = np.vstack([white @ base.beta, np.diag(np.sqrt(prior_weight) * d)])
    rows, cols = tril

    def jacobian(x: np.ndarray) -> np.ndarray:
        # dJ/dL_ab = e_a·L[:, b]ᵀ + L[:, b]·e_aᵀ, mapped linearly to the ten parameters.
        ell = np.zeros((n, 4, 4))
        ell[:, rows, cols] = x[: 10 * n].reshape(n, 10)
        dj = np.zeros((n, 10, 4, 4))
        for k, (a, b) in enumerate(zip(rows, cols)):
            dj[:, k, a, :] += ell[:, :, b]
            dj[:, k, :, a] += ell[:, :, b]
        dpi = np.zeros((p, len(x)))
        blocks = np.swapaxes(_body_parameters(dj), 1, 2)  # (n, 10 parameters, 10 entries of L)
        for j in range(n):
            dpi[10 * j : 10 * j + 10, 10 * j : 10 * j + 10] = blocks[j]
        dpi[10 * n :, 10 * n :] = np.diag(2.0 * x[10 * n :])
        return outer @ dpi

    # Start: the prior's pseudo-inertias with negative eigenvalues clipped, factored.
    lam, vec = np.linalg.eigh(j0)
    lam = np.maximum(lam - eps[:, None], 1e-6 * scale[:, None])
    ell0 = np.linalg.cholesky((vec * lam[:, None, :]) @ np.swapaxes(vec, 1, 2))
    x0 = np.concatenate([ell0[:, tril[0], tril[1]].ravel(), np.sqrt(np.abs(pi0[10 * n :]))])
    sol = least_squares(residual, x0, jac=jacobian, method="lm", x_scale=1.0, xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=max_evaluations)
    return unpack(sol.x)

