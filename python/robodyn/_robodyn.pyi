"""Type stubs for ``robodyn._robodyn``, the compiled (pyo3) core of robodyn.

Conventions: SI units and radians; base frame z up, default gravity (0, 0, −9.81) m/s²;
H(q) q̈ + C(q, q̇) q̇ + G(q) = τ (+ Jᵀ F for a tool wrench F); geometric Jacobians are
(6, n) with rows [v; ω]; wrenches are [f; m], exerted by the tool on its environment.

Every method that takes q, qd, qdd or tau also takes a batch: inputs of shape (N, n) give
results of shape (N, ...). Inputs are float64 array-likes of any memory layout; outputs
are new float64 numpy arrays. A wrong shape, a non-finite number, an unknown link name or
an invalid parameter raises ValueError naming the argument.
"""

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal, final, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias

__all__ = [
    "__version__",
    "cpu_features",
    "Robot",
    "FloatingRobot",
    "FloatingSimulationResult",
    "DHLink",
    "PhysicalConsistencyWarning",
    "_two_link",
    "_puma560",
    "_stanford",
    "_panda",
    "_cart_pendulum",
    "_double_pendulum",
    "Trajectory",
    "ComputedTorque",
    "PDGravity",
    "SimulationResult",
    "IKResult",
    "CartesianTrajectory",
    "OperationalSpace",
    "_quintic",
    "_trapezoidal",
    "_via_points",
    "set_num_threads",
    "get_num_threads",
    "_restore",
    "_ffi_register",
    "_ffi_value_handler",
    "_ffi_partials_handler",
]

# pyo3 renders tuple defaults as `...` in __text_signature__, so the stub writes `= ...` for
# them (stubtest cannot compare them) and the docstrings state the actual values.

_FloatArray: TypeAlias = npt.NDArray[np.float64]
_JointKind: TypeAlias = Literal["revolute", "continuous", "R", "prismatic", "P"]
_Convention: TypeAlias = Literal["standard", "std", "sdh", "modified", "mdh", "craig"]
_JacobianFrame: TypeAlias = Literal["base", "world", "tool", "local", "link"]
_ForwardDynamicsMethod: TypeAlias = Literal["aba", "cholesky", "crba"]
_LagrangianMethod: TypeAlias = Literal["trace", "uicker", "paul", "jacobian", "asada"]
_Integrator: TypeAlias = Literal["euler", "semi_implicit_euler", "rk4", "dopri5", "dormand_prince"]
_TorqueFunction: TypeAlias = Callable[[float, _FloatArray, _FloatArray], npt.ArrayLike]

__version__: str
"""The package version (the crate's ``CARGO_PKG_VERSION``)."""

class PhysicalConsistencyWarning(UserWarning):
    """A link's inertia tensor that no mass distribution has (not positive semi-definite, or
    breaking the triangle inequality). The model loads; `strict=True` refuses it.
    """

def cpu_features() -> Literal["avx2+fma", "baseline"]:
    """The instruction set the kernels run with on this CPU: ``"avx2+fma"`` (also on
    AVX-512 CPUs) or ``"baseline"``, the widest the CPU supports (chosen at the first
    call; the environment variable ``ROBODYN_CPU`` can cap it)."""

@final
class DHLink:
    """One row of a DH table with its link's inertial and drive parameters (SI units).

    A revolute joint's variable replaces θ (θ = q + offset), a prismatic joint's replaces d.
    `com` is the centre of mass in the link frame; `inertia` the tensor about the centre of
    mass in link axes: a 3×3 matrix, the diagonal (3,), or (Ixx, Iyy, Izz, Ixy, Iyz, Ixz).
    `motor_inertia` Jm and `gear_ratio` G add G²·Jm to Hᵢᵢ; `B` (viscous) and `Tc` =
    (Tc⁺, Tc⁻) (Coulomb) are motor-side friction as in the Robotics Toolbox.

    `joint` is "revolute" (also "continuous", "R") or "prismatic" (also "P"). `com` (3 numbers),
    `qlim` and `Tc` (2 numbers each) take any sequence or array. Invalid parameters raise
    ValueError; a tensor that no body has (not positive semi-definite, or breaking the
    triangle inequality) is accepted, and `Robot.from_dh` warns of it.
    """

    def __new__(
        cls,
        a: float = 0.0,
        alpha: float = 0.0,
        d: float = 0.0,
        theta: float = 0.0,
        offset: float = 0.0,
        joint: _JointKind = "revolute",
        mass: float = 0.0,
        com: npt.ArrayLike | None = None,
        inertia: npt.ArrayLike | None = None,
        motor_inertia: float = 0.0,
        gear_ratio: float = 1.0,
        qlim: npt.ArrayLike | None = None,
        name: str | None = None,
        B: float = 0.0,
        Tc: npt.ArrayLike | None = None,
    ) -> DHLink:
        """A DH row (see the class docstring). Defaults: `com` None means (0, 0, 0), `Tc` None means (0, 0);
        `inertia` None means a zero tensor, `qlim` None means no limits.
        """
    @property
    def a(self) -> float:
        """Link length a (m): the distance along x between the z axes."""
    @property
    def alpha(self) -> float:
        """Link twist α (rad): the angle about x between the z axes."""
    @property
    def d(self) -> float:
        """Link offset d (m) along z (the fixed part for a prismatic joint: d = q + offset)."""
    @property
    def theta(self) -> float:
        """Joint angle θ (rad) about z (fixed for a prismatic joint; θ = q + offset if revolute)."""
    @property
    def offset(self) -> float:
        """Joint variable offset: θ = q + offset (revolute) or d = q + offset (prismatic)."""
    @property
    def joint(self) -> Literal["revolute", "prismatic"]:
        """The joint kind, "revolute" or "prismatic"."""
    @property
    def mass(self) -> float:
        """Link mass m, kg."""
    @property
    def com(self) -> tuple[float, float, float]:
        """Centre of mass (x, y, z) in the link frame, m."""
    @property
    def inertia(self) -> _FloatArray:
        """Inertia tensor about the centre of mass in link-frame axes, shape (3, 3), kg·m²."""
    @property
    def motor_inertia(self) -> float:
        """Motor (rotor) inertia Jm, kg·m²; G²·Jm adds to Hᵢᵢ."""
    @property
    def gear_ratio(self) -> float:
        """Gear ratio G (motor to joint)."""
    @property
    def qlim(self) -> tuple[float, float] | None:
        """Joint position limits (lower, upper), or None."""
    @property
    def name(self) -> str | None:
        """The link's name, or None."""
    @property
    def B(self) -> float:
        """Viscous friction coefficient B (motor side, as in the Robotics Toolbox)."""
    @property
    def Tc(self) -> tuple[float, float]:
        """Coulomb friction (Tc⁺, Tc⁻) (motor side, as in the Robotics Toolbox)."""
    def __eq__(self, value: object, /) -> bool:
        """Links are equal when every parameter is (the name included)."""
    def __hash__(self) -> int:
        """A hash consistent with ==."""

@final
class FloatingSimulationResult:
    """The record of `FloatingRobot.simulate`: one row per step, t = 0 included."""

    @property
    def t(self) -> _FloatArray:
        """Times, s, shape (steps + 1,)."""
    @property
    def q(self) -> _FloatArray:
        """Configurations, shape (steps + 1, nq)."""
    @property
    def v(self) -> _FloatArray:
        """Velocities, shape (steps + 1, nv)."""
    @property
    def tau(self) -> _FloatArray:
        """Generalized forces applied, shape (steps + 1, nv)."""
    @property
    def forces(self) -> _FloatArray:
        """Contact forces, shape (steps + 1, m) (m = 0 without contacts)."""

@final
class FloatingRobot:
    """A robot on a floating base: a tree of joints mounted on a free joint `root_joint`
    between the world and its root link (legged robots, humanoids, drones).

    q has nq = n + 7 values [x, y, z, qx, qy, qz, qw, q₁…qₙ]: the base position and unit
    quaternion (scalar last) in the world, then the joints; velocities, accelerations and
    forces have nv = n + 6 values [v; ω; q̇₁…q̇ₙ], the base twist in the base frame (linear
    first): Pinocchio's `JointModelFreeFlyer` conventions. Build one with
    `Robot.from_urdf(path, floating_base=True)` or `FloatingRobot(robot)`. Every method
    takes one state or a batch ((N, nq) and (N, nv) arrays).
    """

    def __new__(cls, robot: Robot) -> FloatingRobot:
        """`robot` (a fixed-base `Robot`) on a free joint: its base frame becomes the floating
        root body."""
    def __eq__(self, value: object, /) -> bool:
        """Floating robots are equal when their trees are."""
    def __hash__(self) -> int:
        """A hash consistent with ==."""
    def __reduce__(self) -> tuple[Any, tuple[Robot]]:
        """Pickles as its tree (`fixed_base`)."""
    def from_mujoco_state(self, qpos: npt.ArrayLike, qvel: npt.ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """(q, v) of MuJoCo's (qpos, qvel), for a robot loaded from MuJoCo (see robodyn.mujoco)."""
    def mujoco_state(self, q: npt.ArrayLike, v: npt.ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """(qpos, qvel) of robodyn's (q, v), for a robot loaded from MuJoCo (see robodyn.mujoco)."""
    def mujoco_step_derivatives(
        self, qpos: npt.ArrayLike, qvel: npt.ArrayLike, qfrc: npt.ArrayLike, dt: float
    ) -> tuple[_FloatArray, _FloatArray]:
        """(A, B) of MuJoCo's semi-implicit Euler step of length `dt` (`mj_step` with
        `opt.integrator` Euler, passive forces and constraints off) in MuJoCo's coordinates:
        the analytical counterpart of `mujoco.mjd_transitionFD`. (qpos, qvel) is MuJoCo's
        state (free joint first: [x y z qw qx qy qz, …], [ṗ world, ω body, …]) and `qfrc`
        MuJoCo's generalized force (`qfrc_applied`) held over the step; A (2nv, 2nv) maps
        [δqpos (as `mj_differentiatePos`); δqvel] to the next step's, B (2nv, nv) maps δqfrc."""
    @property
    def fixed_base(self) -> Robot:
        """The tree bolted to the world at its root body, as a `Robot`."""
    @property
    def n(self) -> int:
        """Joints of the tree (without the free joint)."""
    @property
    def nq(self) -> int:
        """Configuration coordinates: n + 7."""
    @property
    def nv(self) -> int:
        """Velocity coordinates (degrees of freedom): n + 6."""
    @property
    def name(self) -> str:
        """The robot's name."""
    @property
    def joint_names(self) -> list[str]:
        """"root_joint", then the tree's joints, in the order of q and v."""
    @property
    def link_names(self) -> list[str]:
        """Link frame names, in the order of `link_poses`."""
    @property
    def gravity(self) -> _FloatArray:
        """Gravity in the world frame, m/s²."""
    @property
    def total_mass(self) -> float:
        """Sum of all link masses, the base's included, kg."""
    def with_gravity(self, gravity: npt.ArrayLike) -> FloatingRobot:
        """The same robot with another gravity vector (world frame)."""
    def integrate(self, q: npt.ArrayLike, v: npt.ArrayLike, dt: float = 1.0) -> _FloatArray:
        """q ⊕ v·dt: the base moved by its twist held for dt (M·exp(dt·v̂)), the joints by
        q̇·dt; the quaternion stays of unit norm. Shape (nq,) or (N, nq)."""
    def difference(self, q0: npt.ArrayLike, q1: npt.ArrayLike) -> _FloatArray:
        """The velocity v (nv) with q0 ⊕ v = q1: log(M₀⁻¹M₁) for the base, q1 − q0 for the joints."""
    def interpolate(self, q0: npt.ArrayLike, q1: npt.ArrayLike, t: float) -> _FloatArray:
        """q0 ⊕ t·(q1 ⊖ q0): the geodesic from q0 (t = 0) to q1 (t = 1)."""
    def neutral(self) -> _FloatArray:
        """The neutral configuration: the base at the world origin, unrotated, joints at 0."""
    def random_configuration(self, seed: int | None = None) -> _FloatArray:
        """A random configuration: the base uniform in [−1, 1]³ m with a uniformly random
        orientation, each joint uniform within its limits ([−π, π] or [−1, 1] m where it has
        none). `seed` (an int) makes it repeatable."""
    def normalize(self, q: npt.ArrayLike) -> _FloatArray:
        """q with its quaternion scaled to unit norm."""
    def forward_kinematics(self, q: npt.ArrayLike, link: str | None = None) -> _FloatArray:
        """The 4×4 pose of the tool (or of the named link) in the world."""
    def inverse_kinematics(
        self,
        T: npt.ArrayLike | Mapping[str, npt.ArrayLike],
        q0: npt.ArrayLike | None = None,
        link: str | None = None,
        mask: Sequence[float] | npt.ArrayLike | Mapping[str, Sequence[float] | npt.ArrayLike] | None = None,
        tol: float = 1e-10,
        max_iter: int = 50,
        max_restarts: int = 100,
        joint_limits: bool = True,
        seed: int | None = None,
        base: Literal["free", "fixed"] = "free",
    ) -> IKResult:
        """Whole-body inverse kinematics: a configuration q (nq values) that puts the tool
        (or the named link) at the pose T (4×4, world frame), or several frames at once
        with T a dict {link name: 4×4} (the feet where they stand and a hand at its
        target), by the Levenberg–Marquardt solver of `Robot.inverse_kinematics` on the
        stacked errors e_k = [p_d − p; log(R_d Rᵀ)] in world axes, stepping on the
        configuration manifold (the base by the exponential map of SE(3)).

        `base="free"` lets the base move with the joints; `base="fixed"` holds it at q0's
        pose (the neutral pose without q0). `mask` six weights ≥ 0 of the rows
        [x, y, z, ωx, ωy, ωz] (world axes) for every target, or a dict {link name: six
        weights} (links not named there get all ones); [1, 1, 1, 0, 0, 0] makes a point
        target. `q0` the start (default: the neutral base and the middle of the joint
        limits); the other settings as in `Robot.inverse_kinematics`. T of shape (N, 4, 4)
        (or dict values of that shape) solves N target sets in parallel without the GIL
        (`q0` (nq,) or (N, nq)); set k uses the seed `seed + k`, so a batch equals the
        single solves. Returns an `IKResult` whose `q` has nq values (rows of nq).
        """
    def link_poses(self, q: npt.ArrayLike) -> _FloatArray:
        """The world pose of every link frame, shape (links, 4, 4)."""
    def jacobian(self, q: npt.ArrayLike, frame: _JacobianFrame = "world", link: str | None = None) -> _FloatArray:
        """The 6 × nv Jacobian, rows [v; ω], of the tool (or the named link's origin):
        `frame="world"` in world axes (Pinocchio's LOCAL_WORLD_ALIGNED), `"local"` in the
        frame's own axes (LOCAL)."""
    def jacobian_dot(
        self, q: npt.ArrayLike, v: npt.ArrayLike, frame: _JacobianFrame = "world", link: str | None = None
    ) -> _FloatArray:
        """J̇(q, v), 6 × nv, of the tool (or the named link's origin) along the velocity v:
        `frame="world"` in world axes (Pinocchio's `getFrameJacobianTimeVariation` with
        LOCAL_WORLD_ALIGNED), `"local"` in the frame's own axes (LOCAL). J̇v is the classical
        acceleration of the point at v̇ = 0."""
    def tool_acceleration(
        self, q: npt.ArrayLike, v: npt.ArrayLike, a: npt.ArrayLike, link: str | None = None
    ) -> _FloatArray:
        """The classical acceleration [p̈; ω̇] (6, world axes) of the tool (or the named link's
        origin): J a + J̇ v (Pinocchio's `getFrameClassicalAcceleration`, LOCAL_WORLD_ALIGNED)."""
    def inverse_dynamics(self, q: npt.ArrayLike, v: npt.ArrayLike, a: npt.ArrayLike) -> _FloatArray:
        """τ (nv) by Newton–Euler: the base wrench [f; n] (base frame), then the joint torques,
        that give the acceleration `a` (nv) at (q, v)."""
    def bias_torques(self, q: npt.ArrayLike, v: npt.ArrayLike) -> _FloatArray:
        """C(q, v)v + G(q), nv values."""
    def gravity_torques(self, q: npt.ArrayLike) -> _FloatArray:
        """G(q), nv values: the first six the base wrench that holds the robot up."""
    def mass_matrix(self, q: npt.ArrayLike) -> _FloatArray:
        """H(q), nv × nv, by CRBA."""
    def inverse_dynamics_derivatives(
        self, q: npt.ArrayLike, v: npt.ArrayLike, a: npt.ArrayLike
    ) -> tuple[_FloatArray, _FloatArray]:
        """(∂τ/∂q, ∂τ/∂v) of inverse dynamics, each (nv, nv) ((N, nv, nv) for a batch), the
        derivative in q taken in the tangent space: column k is d/dε τ(q ⊕ ε eₖ, v, a), with
        ⊕ `integrate` (Pinocchio's `computeRNEADerivatives`). ∂τ/∂a is `mass_matrix(q)`."""
    def forward_dynamics_derivatives(
        self, q: npt.ArrayLike, v: npt.ArrayLike, tau: npt.ArrayLike
    ) -> tuple[_FloatArray, _FloatArray, _FloatArray]:
        """(∂v̇/∂q, ∂v̇/∂v, ∂v̇/∂τ = H⁻¹) of forward dynamics, each (nv, nv) ((N, nv, nv) for a
        batch), q in the tangent space as in `inverse_dynamics_derivatives`:
        ∂v̇/∂x = −H⁻¹ ∂τ/∂x at v̇ = FD(q, v, τ) (Pinocchio's `computeABADerivatives`)."""
    def step_derivatives(
        self, q: npt.ArrayLike, v: npt.ArrayLike, tau: npt.ArrayLike, dt: float, method: Literal["euler", "rk4"] = "rk4"
    ) -> tuple[_FloatArray, _FloatArray]:
        """(A, B) of one step of length `dt` of `simulate`'s integrator ("euler": semi-implicit,
        or "rk4") from (q, v) under `tau` held over the step: δx' = A δx + B δτ, A (2nv, 2nv)
        and B (2nv, nv) ((N, ...) for a batch), x = (q, v) with δq in the tangent spaces
        (at q for the columns, at q' for the rows; Pinocchio's `dIntegrate` convention)."""
    def coriolis_matrix(self, q: npt.ArrayLike, v: npt.ArrayLike) -> _FloatArray:
        """C(q, v), nv × nv: C v = b − G and Ḣ − 2C skew-symmetric (C = Σ Jₖᵀ(IₖJ̇ₖ +
        vₖ×*IₖJₖ) over the bodies, in world coordinates)."""
    def mass_matrix_inverse(self, q: npt.ArrayLike) -> _FloatArray:
        """H(q)⁻¹, nv × nv ((N, nv, nv) for a batch), by the articulated-body recursion with the
        base as its root (no H formed, factorised or inverted)."""
    def linearize(
        self, q: npt.ArrayLike, v: npt.ArrayLike, tau: npt.ArrayLike
    ) -> tuple[_FloatArray, _FloatArray]:
        """(A, B) of the continuous-time linearization δẋ = A δx + B δτ at (q, v, tau), x = (q,
        v) with δq in the tangent space at q: A = [[−ad_v, 1], [∂v̇/∂q, ∂v̇/∂v]] (2nv, 2nv),
        B = [[0], [H⁻¹]] (2nv, nv); −ad_v (the free joint's block, v its twist) is the
        tangent carried by the base's own motion, so that one Euler step of length h has
        A_d = 1 + hA + O(h²)."""
    def static_torques(self, q: npt.ArrayLike, wrench: npt.ArrayLike, link: str | None = None) -> _FloatArray:
        """τ = JᵀF (nv): the generalized forces with which the tool (or the named link) exerts
        the wrench F = [f; m] (world axes, moment about the frame's origin; (6,) or (N, 6)
        beside a batch) on its environment. The first six are the base wrench (base frame)."""
    def lock_joints(self, names: str | Sequence[str], q: Mapping[str, float] | Sequence[float] | None = None) -> FloatingRobot:
        """The same floating robot with joints of the tree locked (see `Robot.lock_joints`): `q`
        None (zeros), a dict by joint name, or the locked joints' values in the order of
        `names`. The free joint itself cannot be locked (`fixed_base` is the robot with the
        base held)."""
    def to_urdf(self) -> str:
        """The tree as a URDF document (see `Robot.to_urdf`); `Robot.from_urdf_string(xml,
        floating_base=True)` loads this robot back."""
    def to_mjcf(self) -> str:
        """MJCF with the root link on a free joint "root_joint" (see robodyn.mujoco.to_mjcf)."""
    def forward_dynamics(self, q: npt.ArrayLike, v: npt.ArrayLike, tau: npt.ArrayLike) -> _FloatArray:
        """The acceleration (nv) under the generalized forces `tau` (nv; zeros in the first six
        for an unactuated base)."""
    def kinetic_energy(self, q: npt.ArrayLike, v: npt.ArrayLike) -> Any:
        """The kinetic energy ½vᵀH(q)v, J."""
    def potential_energy(self, q: npt.ArrayLike) -> Any:
        """The potential energy −m g·c of gravity, J."""
    def center_of_mass(self, q: npt.ArrayLike) -> _FloatArray:
        """The centre of mass (3,), world frame."""
    def com_jacobian(self, q: npt.ArrayLike) -> _FloatArray:
        """J_c = ∂c/∂q, 3 × nv, world frame."""
    def centroidal_momentum_matrix(self, q: npt.ArrayLike) -> _FloatArray:
        """A_g (6 × nv): h_g = A_g v, rows [linear; angular about the centre of mass], world
        axes (Pinocchio's `ccrba`)."""
    def centroidal_momentum(self, q: npt.ArrayLike, v: npt.ArrayLike) -> _FloatArray:
        """h_g = A_g v (6,): [linear momentum; angular momentum about the centre of mass]."""
    def centroidal_momentum_matrix_dot(self, q: npt.ArrayLike, v: npt.ArrayLike) -> _FloatArray:
        """Ȧ_g (6 × nv), the rate of A_g along v (Pinocchio's `dccrba`): ḣ_g = A_g v̇ + Ȧ_g v,
        world axes."""
    def inertial_parameters(self, friction: bool = False, motor_inertia: bool = False) -> _FloatArray:
        """The inertial parameters π, shape (10 + 10·n [+ n] [+ 2n],): the root body's ten
        [m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (the links fixed to the base,
        lumped, about the base origin in base axes: Pinocchio's `root_joint` body), then the
        tree's as `Robot.inertial_parameters(friction, motor_inertia)` gives them;
        τ = regressor(q, v, a, friction, motor_inertia) @ π."""
    def with_inertial_parameters(
        self, pi: npt.ArrayLike, friction: bool = False, motor_inertia: bool = False
    ) -> FloatingRobot:
        """A new robot with the inertial parameters `pi`, laid out as `inertial_parameters`
        gives them: the root body's go to the root link (the other links fixed to the base
        then carry none)."""
    def regressor(
        self,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        a: npt.ArrayLike,
        friction: bool = False,
        motor_inertia: bool = False,
    ) -> _FloatArray:
        """The joint-torque regressor Y(q, v, a), shape (nv, p) ((N, nv, p) for a batch):
        τ = Y @ π with π = inertial_parameters(friction, motor_inertia) is
        inverse_dynamics(q, v, a) (plus the joints' friction with `friction`)."""
    def regressor_stack(
        self,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        a: npt.ArrayLike,
        friction: bool = False,
        motor_inertia: bool = False,
    ) -> _FloatArray:
        """The regressors of a batch stacked for least squares: shape (N·nv, p)."""
    def task_space_dynamics(
        self,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        link: str | None = None,
        mask: npt.ArrayLike | None = None,
        damping: float = 1e-8,
    ) -> tuple[_FloatArray, _FloatArray, _FloatArray]:
        """The operational-space dynamics (Λ, μ, p) of the tool or of the named link's origin
        (Khatib 1987) with the base floating: F = Λ ẍ + μ + p is the wrench at that frame
        (world axes, τ = JᵀF) that gives it the classical acceleration ẍ. Shapes (m, m),
        (m,), (m,); (N, m, m), (N, m), (N, m) for a batch."""

    def simulate(
        self,
        q0: npt.ArrayLike,
        v0: npt.ArrayLike,
        t_final: float,
        dt: float = 1e-3,
        torque: npt.ArrayLike | Callable[[float, _FloatArray, _FloatArray], npt.ArrayLike] | None = None,
        method: Literal["rk4", "euler", "semi_implicit_euler", "dopri5"] = "rk4",
        contacts: Sequence[Any] | None = None,
        baumgarte: tuple[float, float] | None = None,
        damping: float = 0.0,
        rtol: float = 1e-8,
        atol: float = 1e-10,
    ) -> FloatingSimulationResult:
        """Simulates from (q0, v0) for `t_final` s in steps of `dt` on the configuration space
        (q ⊕ v·dt: the quaternion stays of unit norm). `torque`: None (zero), an array (nv,)
        held constant, or a callable (t, q, v) -> (nv,) (the first six act on the base).
        `method`: "rk4" (default), "euler" (semi-implicit) or "dopri5" (Dormand–Prince 5(4),
        its steps adapted to `rtol`, `atol` within each dt, each stage taken in the tangent
        space at the step's start). With `contacts` (a list of
        robodyn.Contact) the accelerations are the constrained dynamics with Baumgarte
        gains `baumgarte` = (kp, kd) and `damping`; their forces are recorded. Bad gains, a
        singular contact set or a massless body are a ValueError before the first step."""
    def contact_jacobian(self, q: npt.ArrayLike, contacts: Sequence[Any]) -> _FloatArray:
        """J_c (m × nv): the contacts' velocity rows, world axes at each contact point,
        linear before angular, in contact order (a loop closure: relative to `other`)."""
    def contact_acceleration_bias(self, q: npt.ArrayLike, v: npt.ArrayLike, contacts: Sequence[Any]) -> _FloatArray:
        """γ = J̇_c v (m,): the contacts' classical acceleration at zero q̈ (world axes)."""
    def constrained_dynamics(
        self,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        tau: npt.ArrayLike,
        contacts: Sequence[Any],
        baumgarte: tuple[float, float] | None = None,
        damping: float = 0.0,
    ) -> tuple[_FloatArray, _FloatArray]:
        """(q̈, forces) of the constrained equations of motion H q̈ + b = τ + J_cᵀ f,
        J_c q̈ = −γ − k_p e − k_d J_c v (`baumgarte` = (k_p, k_d), zero by default):
        `forces` (m,) are what the environment exerts on the robot, in contact
        order, world axes. `damping` μ ≥ 0 regularises a redundant or singular
        contact set ((Λ⁻¹ + μ1) f = …); at 0 a singular one gets least-norm forces."""
    def constrained_dynamics_derivatives(
        self,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        tau: npt.ArrayLike,
        contacts: Sequence[Any],
        baumgarte: tuple[float, float] | None = None,
        damping: float = 0.0,
    ) -> tuple[_FloatArray, _FloatArray, _FloatArray, _FloatArray, _FloatArray, _FloatArray]:
        """(∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ, ∂f/∂q, ∂f/∂v, ∂f/∂τ): the analytical derivatives of
        `constrained_dynamics` (same arguments), q in the tangent space; each
        (nv, nv) for q̈ and (m, nv) for the forces ((N, ...) for a batch).
        Pinocchio's `computeConstraintDynamicsDerivatives`. Not for robots with
        enforced mimic joints."""
    def impulse_dynamics(
        self, q: npt.ArrayLike, v_minus: npt.ArrayLike, contacts: Sequence[Any], restitution: float = 0.0, damping: float = 0.0
    ) -> tuple[_FloatArray, _FloatArray]:
        """(v⁺, impulses): the velocity just after an impact on `contacts` and the
        impulses that make it, J_c v⁺ = −e·J_c v⁻ (e = `restitution` in [0, 1])."""
    def inverse_dynamics_with_contacts(
        self, q: npt.ArrayLike, v: npt.ArrayLike, qdd: npt.ArrayLike, contacts: Sequence[Any], actuated: npt.ArrayLike | None = None
    ) -> tuple[_FloatArray, _FloatArray, Any]:
        """(τ, forces, residual): whole-body inverse dynamics. The unactuated
        coordinates (`actuated`, a boolean mask of nv; by default a floating base's
        six are unactuated, every joint of a fixed base actuated) exert nothing: the
        least-norm contact forces carry them, τ = RNEA(q, v, q̈) − J_cᵀ f. `residual`
        is zero when q̈ agrees with the contacts (J_c q̈ + γ = 0) and the forces can
        carry the unactuated coordinates; else it measures by how much they fail."""
    def show(self, q: npt.ArrayLike | None = None, **kwargs: Any) -> Any:
        """Shows the robot at `q` (nq values; `neutral()` by default) in a 3-D viewer in the
        web browser, its base where q puts it, and returns the `robodyn.viewer.Viewer`; see
        `Robot.show`. Needs viser (`pip install 'robodyn[viewer]'`)."""

@final
class Robot:
    """A robot manipulator model: immutable, cheap to share between threads.

    Build one with `Robot.from_dh`, `Robot.from_urdf` or `robodyn.models`. Every method that
    takes q, qd, qdd or tau also takes a batch: arrays of shape (N, n) give results of shape
    (N, ...), computed without the GIL on all cores. The methods that return one array
    (poses, Jacobians, τ, H, C, G, q̈, H⁻¹, J̇, ...) take `out=` as numpy's functions do: a
    writeable, C-contiguous float64 array of the result's shape, written and returned
    instead of a new one (it may not share memory with an input).
    """

    @overload
    @staticmethod
    def from_dh(
        links: Sequence[DHLink],
        convention: _Convention = "standard",
        gravity: npt.ArrayLike | None = None,
        base: npt.ArrayLike | None = None,
        tool: npt.ArrayLike | None = None,
        name: str = "robot",
        strict: bool = False,
        floating_base: Literal[False] = False,
    ) -> Robot:
        """A serial robot from a DH table: a list of `DHLink`. `convention` is "standard"
        (Aᵢ = Rz(θ)Tz(d)Tx(a)Rx(α)) or "modified" (Craig: Rx(α)Tx(a)Rz(θ)Tz(d)); `gravity` in
        the base frame (default (0, 0, −9.81)); `base` and `tool` are 4×4 transforms.
        Inertias that are not physically consistent load with a `PhysicalConsistencyWarning`
        naming the link, as from a URDF file; `strict=True` makes them a ValueError.
        `floating_base=True` returns a `FloatingRobot`: the base frame on a free joint.
        """
    @overload
    @staticmethod
    def from_dh(
        links: Sequence[DHLink],
        convention: _Convention = "standard",
        gravity: npt.ArrayLike | None = None,
        base: npt.ArrayLike | None = None,
        tool: npt.ArrayLike | None = None,
        name: str = "robot",
        strict: bool = False,
        *,
        floating_base: Literal[True],
    ) -> FloatingRobot: ...
    @overload
    @staticmethod
    def from_urdf(
        path: str | os.PathLike[str],
        tip: str | None = None,
        mimic: bool = False,
        strict: bool = False,
        floating_base: Literal[False] = False,
    ) -> Robot:
        """A robot from a URDF file (fixed base). `tip` names the tool link. By default:
        the single leaf of the link tree; for a serial chain that ends in several fixed frames
        on its last body (UR5's `ee_link` and `tool0`), the last of them in file order
        (`tool0`); a tree has no default tool. Visual, collision, material, gazebo,
        transmission and unknown or namespaced elements are ignored. Inertias that are not physically consistent load
        with a `PhysicalConsistencyWarning` naming the link; `strict=True` makes them a
        ValueError. `mimic=True` enforces `<mimic>`: a mimic joint follows the joint it names,
        q_m = multiplier·q + offset, and the robot's coordinates (q, `n`, `joint_names`, the
        limits) are the other joints only; poses, Jacobians, inverse and forward dynamics, H,
        C, gravity, energies and simulation work in them (forward dynamics by CRBA and
        Cholesky), other algorithms refuse such a robot. `mimic=False` (the default) loads
        mimic joints as independent joints. `floating_base=True` returns a `FloatingRobot`:
        the root link on a free joint `root_joint` (Pinocchio's `JointModelFreeFlyer`); a
        URDF whose massless root link (the world) is joined to the base by a `floating` joint
        needs it, that joint becoming `root_joint` (without it such a joint is a ValueError).
        """
    @overload
    @staticmethod
    def from_urdf(
        path: str | os.PathLike[str],
        tip: str | None = None,
        mimic: bool = False,
        strict: bool = False,
        *,
        floating_base: Literal[True],
    ) -> FloatingRobot: ...
    @overload
    @staticmethod
    def from_urdf_string(
        xml: str, tip: str | None = None, mimic: bool = False, strict: bool = False, floating_base: Literal[False] = False
    ) -> Robot:
        """A robot from URDF text; see `from_urdf`."""
    @overload
    @staticmethod
    def from_urdf_string(
        xml: str, tip: str | None = None, mimic: bool = False, strict: bool = False, *, floating_base: Literal[True]
    ) -> FloatingRobot: ...
    def link(self, name: str) -> dict[str, Any]:
        """The link named `name` as a dict: "name", "mass" (kg), "com" (centre of mass in the
        link frame, (3,)), "inertia" (about the centre of mass, link axes, (3, 3)), "joint" (the
        joint that moves it, None for a link fixed to the base) and "placement" (the link frame
        in that joint's frame, or in the base frame, (4, 4)).
        """
    def dh_table(self) -> list[DHLink] | None:
        """The DH table the robot was built from, as a list of `DHLink` (None for a robot not
        built from DH parameters); its convention is `dh_convention`.
        """
    @property
    def dh_convention(self) -> Literal["standard", "modified"] | None:
        """"standard" or "modified" for a robot built from a DH table, else None."""
    @property
    def base(self) -> _FloatArray:
        """The base frame in the world frame, (4, 4): the product of the poses given to
        `with_base` (the identity unless moved).
        """
    @property
    def tool(self) -> _FloatArray:
        """The tool frame in the frame of its link `tool_link`, (4, 4)."""
    @property
    def tool_link(self) -> str:
        """The link that carries the tool frame."""
    def to_urdf(self) -> str:
        """The robot as a URDF document that `Robot.from_urdf_string` loads back to the same
        kinematics and dynamics (joint order, link frames, inertias, limits, friction; rotor
        inertias, gear ratios, gravity and the tool in elements of robodyn's namespace, which
        other readers ignore).
        """
    def lock_joints(
        self, names: str | Sequence[str], q: Mapping[str, float] | npt.ArrayLike | None = None
    ) -> Robot:
        """A reduced robot with the joints `names` locked: each becomes a fixed joint at its
        value in `q` — a dict by joint name, or a sequence in the order of `names`; zero for
        a joint not given (and for all when `q` is None). The locked bodies merge into their
        parents' (Pinocchio's `buildReducedModel` does the same); the other joints keep their
        order, limits, friction and drives; every link keeps its name and frame, and the tool
        stays where it was. The reduced model's kinematics and dynamics are the full model's
        with the locked joints held at q (and at rest): H_red = H[f, f], τ_red = τ[f] for the
        free joints f. The base pose is folded into the root joints' placements. On a robot
        with mimic joints, `names` are its coordinates, and the joints that follow a locked
        joint are locked with it at their coupled positions; the other couplings stay.
        """
    @property
    def mimic_joints(self) -> list[tuple[str, str, float, float]]:
        """The mimic joints of a robot loaded with `mimic=True`, one tuple (joint, mimicked,
        multiplier, offset) each: `joint` follows `mimicked` as
        q_joint = multiplier·q_mimicked + offset. Empty for a robot without mimic joints
        (also one loaded with `mimic=False`, whose mimic joints are independent joints).
        """
    def check_physical(self) -> list[str]:
        """The physical inconsistencies of the links' inertias, one message per finding naming
        the link (empty for a consistent model): tensors about the centre of mass that are not
        positive semi-definite or break the triangle inequality of the principal moments.
        """
    @property
    def n(self) -> int:
        """Number of joints (degrees of freedom)."""
    @property
    def name(self) -> str:
        """The robot's name (the DH `name` argument, or the URDF robot name)."""
    @property
    def joint_names(self) -> list[str]:
        """Joint names, in the order of q."""
    @property
    def link_names(self) -> list[str]:
        """Link frame names, in the order of `link_poses`."""
    @property
    def gravity(self) -> _FloatArray:
        """Gravity acceleration in the base frame, m/s², shape (3,)."""
    @property
    def total_mass(self) -> float:
        """Sum of the link masses, kg."""
    @property
    def qlim(self) -> _FloatArray:
        """Joint position limits, shape (2, n): the lower bounds, then the upper bounds (±inf
        where none), as in the Robotics Toolbox.
        """
    @property
    def qdlim(self) -> _FloatArray:
        """Joint velocity limits, shape (n,) (inf where none)."""
    @property
    def effort_limits(self) -> _FloatArray:
        """Joint effort (torque or force) limits, shape (n,) (inf where none)."""
    @property
    def armature(self) -> _FloatArray:
        """Reflected motor inertia G²·Jm per joint (the course chapter's I_act), shape (n,)."""
    @property
    def is_serial(self) -> bool:
        """Whether every joint's parent is the joint before it."""
    def with_gravity(self, gravity: npt.ArrayLike) -> Robot:
        """The same robot with another gravity vector (3,)."""
    def with_tool(self, tool: npt.ArrayLike, link: str | None = None) -> Robot:
        """The same robot with another tool frame (4×4, in the frame of `link`, by default the
        current tool link).
        """
    def with_base(self, base: npt.ArrayLike) -> Robot:
        """The same robot with its base moved by the 4×4 transform `base`."""
    def without_friction(self) -> Robot:
        """The same robot with joint friction removed."""
    def inertial_parameters(self, friction: bool = False, motor_inertia: bool = False) -> _FloatArray:
        """The inertial parameters π, shape (10·n [+ n] [+ 2n],): for every body in joint order
        [m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (inertia about the joint frame's
        origin, in its axes), then with `motor_inertia=True` the reflected motor inertia G²·Jm
        of every joint, then with `friction=True` the viscous coefficients B and the Coulomb
        levels Fc of every joint; τ = regressor(q, qd, qdd, friction, motor_inertia) @ π.
        A robot with mimic joints is a ValueError naming them: identify the robot loaded with
        `mimic=False`, whose bodies these are.
        """
    def with_inertial_parameters(
        self, pi: npt.ArrayLike, friction: bool = False, motor_inertia: bool = False
    ) -> Robot:
        """A new robot with the inertial parameters `pi`, laid out as `inertial_parameters`
        gives them. A negative mass, a first moment without mass, a non-finite value or a
        negative motor inertia or friction coefficient is a ValueError; a body whose inertia is
        not physically consistent (not positive semi-definite about its centre of mass, or
        breaking the triangle inequality) is accepted with a PhysicalConsistencyWarning.
        """
    def regressor(
        self,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        qdd: npt.ArrayLike,
        friction: bool = False,
        motor_inertia: bool = False,
    ) -> _FloatArray:
        """The joint-torque regressor Y(q, q̇, q̈): τ = Y @ π with π = inertial_parameters(friction,
        motor_inertia) (τ of inverse_dynamics(q, qd, qdd, friction=friction), the Coulomb term
        taken symmetric). Shape (n, p), or (N, n, p) for a batch; computed by a recursion over
        the tree (one forward pass, then each body's regressor projected on its ancestors' axes).
        """
    def regressor_stack(
        self,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        qdd: npt.ArrayLike,
        friction: bool = False,
        motor_inertia: bool = False,
    ) -> _FloatArray:
        """The regressors of a batch stacked for least squares: shape (N·n, p), rows k·n .. k·n + n
        being Y of state k (a single state gives (n, p)); τ stacked the same way is
        `tau.reshape(-1)`.
        """
    def _joint_limits(self) -> _FloatArray:
        """The joint limits as rows [lower, upper, velocity, effort], shape (4, n) (±inf where
        none), for the pure-Python helpers.
        """
    def forward_kinematics(self, q: npt.ArrayLike, link: str | None = None, out: _FloatArray | None = None) -> _FloatArray:
        """The 4×4 pose T⁰ of the tool, or of the named link, in the base frame.

        Shape (4, 4), or (N, 4, 4) for a batch q of shape (N, n).
        """
    def link_poses(self, q: npt.ArrayLike, out: _FloatArray | None = None) -> _FloatArray:
        """T⁰ₗ of every link frame, shape (links, 4, 4), in the order of `link_names`
        ((N, links, 4, 4) for a batch).
        """
    def jacobian(
        self, q: npt.ArrayLike, frame: _JacobianFrame = "base", link: str | None = None,
        out: _FloatArray | None = None,
    ) -> _FloatArray:
        """The geometric Jacobian, 6×n, rows [v; ω] of the tool (or the named link's origin);
        `frame="base"` or `"tool"` (the axes of the tool or link frame).

        Shape (6, n), or (N, 6, n) for a batch.
        """
    def com_jacobians(self, q: npt.ArrayLike) -> _FloatArray:
        """The centre-of-mass Jacobians [J_P⁽ⁱ⁾; J_O⁽ⁱ⁾] of every body, shape (n, 6, n), base frame
        ((N, n, 6, n) for a batch).
        """
    def center_of_mass(self, q: npt.ArrayLike, out: _FloatArray | None = None) -> _FloatArray:
        """The centre of mass c (3,) of the bodies the joints carry, in the base frame (links
        fixed to the base never move and are left out, as Pinocchio's `centerOfMass` leaves
        out its world's inertia); (N, 3) for a batch. A robot whose joints carry no mass is a
        ValueError.
        """
    def com_jacobian(self, q: npt.ArrayLike, out: _FloatArray | None = None) -> _FloatArray:
        """J_c = ∂c/∂q, the Jacobian of the centre of mass (3×n, base frame): ċ = J_c q̇
        (Pinocchio's `jacobianCenterOfMass`); (N, 3, n) for a batch.
        """
    def centroidal_momentum_matrix(self, q: npt.ArrayLike, out: _FloatArray | None = None) -> _FloatArray:
        """The centroidal momentum matrix A_g (6×n, Orin, Goswami & Lee 2013): h_g = A_g q̇ is
        the momentum of the robot, rows [linear; angular about the centre of mass], base axes
        (Pinocchio's `ccrba`); (N, 6, n) for a batch.
        """
    def centroidal_momentum(
        self, q: npt.ArrayLike, qd: npt.ArrayLike, out: _FloatArray | None = None
    ) -> _FloatArray:
        """The centroidal momentum h_g = A_g q̇ (6,): [linear; angular about the centre of
        mass], base axes (Pinocchio's `computeCentroidalMomentum`); (N, 6) for a batch.
        """
    def centroidal_momentum_matrix_dot(
        self, q: npt.ArrayLike, qd: npt.ArrayLike, out: _FloatArray | None = None
    ) -> _FloatArray:
        """Ȧ_g (6×n), the time derivative of the centroidal momentum matrix along q̇
        (Pinocchio's `dccrba`): ḣ_g = A_g q̈ + Ȧ_g q̇; (N, 6, n) for a batch.
        """
    def jacobian_dot(
        self,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        frame: _JacobianFrame = "base",
        link: str | None = None,
        out: _FloatArray | None = None,
    ) -> _FloatArray:
        """J̇(q, q̇), the time derivative of the geometric Jacobian (6×n, rows [v; ω]) of the
        tool (or the named link's origin); `frame="base"` or `"tool"` as in `jacobian`.

        Shape (6, n), or (N, 6, n) for a batch.
        """
    def tool_acceleration(
        self, q: npt.ArrayLike, qd: npt.ArrayLike, qdd: npt.ArrayLike, link: str | None = None,
        out: _FloatArray | None = None,
    ) -> _FloatArray:
        """The acceleration [a; α] (6,) of the tool point (or the named link's origin) in the
        base frame, J q̈ + J̇ q̇, by one recursive pass.

        Shape (6,), or (N, 6) for a batch.
        """
    def task_space_dynamics(
        self,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        link: str | None = None,
        mask: npt.ArrayLike | None = None,
        damping: float = 1e-08,
    ) -> tuple[_FloatArray, _FloatArray, _FloatArray]:
        """The operational-space dynamics (Λ, μ, p) of the tool (or the named link's origin),
        Khatib 1987: F = Λ ẍ + μ + p with Λ = (J H⁻¹ Jᵀ)⁻¹, μ = Λ (J H⁻¹ C q̇ − J̇ q̇),
        p = Λ J H⁻¹ G, J the base-frame Jacobian's rows selected by `mask` (six booleans or
        0/1 values, true for the rows [vx, vy, vz, ωx, ωy, ωz] of the task; all six by
        default; a mask selects rows and does not weigh them, so other numbers are refused).
        Near a singularity Λ is a damped inverse: eigenvalues σ of J H⁻¹ Jᵀ below
        ε = damping·σ_max are inverted as σ/ε² (exact above, zero for σ = 0), so Λ stays
        finite. Shapes (m, m), (m,), (m,) for m task rows; (N, m, m), (N, m), (N, m) for a
        batch.
        """
    @overload
    def manipulability(
        self,
        q: Sequence[float],
        kind: Literal["yoshikawa", "asada"] = "yoshikawa",
        axes: Literal["all", "trans", "rot"] | Sequence[float] | None = None,
        link: str | None = None,
    ) -> float:
        """The manipulability of the tool (or the named link's origin) at q: `kind="yoshikawa"`
        √det(J Jᵀ) (Yoshikawa 1985), `kind="asada"` λ_min/λ_max of the operational-space
        inertia Λ (Asada 1983; zero where J has rank below 6), over the base-frame Jacobian's
        rows `axes="all"`, `"trans"`, `"rot"` or six booleans (or 0/1), true for the rows
        [vx, vy, vz, ωx, ωy, ωz] to use. A float, or shape (N,) for a batch.
        """
    @overload
    def manipulability(
        self,
        q: Sequence[Sequence[float]],
        kind: Literal["yoshikawa", "asada"] = "yoshikawa",
        axes: Literal["all", "trans", "rot"] | Sequence[float] | None = None,
        link: str | None = None,
    ) -> _FloatArray: ...
    @overload
    def manipulability(
        self,
        q: npt.ArrayLike,
        kind: Literal["yoshikawa", "asada"] = "yoshikawa",
        axes: Literal["all", "trans", "rot"] | npt.ArrayLike | None = None,
        link: str | None = None,
    ) -> float | _FloatArray: ...
    def inverse_kinematics(
        self,
        T: npt.ArrayLike,
        q0: npt.ArrayLike | None = None,
        link: str | None = None,
        mask: Sequence[float] | npt.ArrayLike | None = None,
        tol: float = 1e-10,
        max_iter: int = 50,
        max_restarts: int = 100,
        joint_limits: bool = True,
        seed: int | None = None,
    ) -> IKResult:
        """Joint vector q that puts the tool (or the named link) at the pose T (4×4, base
        frame), by Levenberg–Marquardt with Sugihara's (2011) adaptive damping
        λ = ½ eᵀ W e + λ̄ on the error e = [p_d − p; log(R_d Rᵀ)], restarting from random
        joint vectors within the limits when an attempt stalls.

        `q0` the start (default: the middle of the limits), `mask` six weights ≥ 0 of the
        rows [x, y, z, ωx, ωy, ωz] (e.g. [1, 1, 1, 0, 0, 0] for the position only), `tol`
        the weighted residual √(eᵀ W e) to reach, `max_iter` iterations per attempt,
        `max_restarts` restarts, `joint_limits` keeps every iterate (and so the answer)
        within the limits, `seed` seeds the restarts (None: a fresh seed per call). T of
        shape (N, 4, 4) solves N targets in parallel without the GIL (`q0` (n,) or (N, n));
        target k uses the seed `seed + k`, so a batch equals the single solves.
        """
    def inverse_dynamics(
        self,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        qdd: npt.ArrayLike,
        f_tip: npt.ArrayLike | None = None,
        friction: bool = False,
        out: _FloatArray | None = None,
    ) -> _FloatArray:
        """τ = H(q)q̈ + C(q,q̇)q̇ + G(q) by recursive Newton–Euler. `f_tip` = [f; m] is a wrench the
        tool exerts on its environment (base frame, moment about the tool point), adding JᵀF.
        `friction=True` adds the torque that overcomes joint friction.

        Shape (n,), or (N, n) for a batch; `f_tip` is (6,) or (N, 6).
        """
    def mass_matrix(self, q: npt.ArrayLike, out: _FloatArray | None = None) -> _FloatArray:
        """The joint-space inertia matrix H(q) (n×n, symmetric) by the composite-rigid-body algorithm
        ((N, n, n) for a batch).
        """
    def coriolis_matrix(self, q: npt.ArrayLike, qd: npt.ArrayLike, out: _FloatArray | None = None) -> _FloatArray:
        """The Coriolis/centrifugal matrix C(q, q̇) of Christoffel symbols (Ḣ − 2C is skew-symmetric),
        shape (n, n) ((N, n, n) for a batch).
        """
    def gravity_torques(self, q: npt.ArrayLike, out: _FloatArray | None = None) -> _FloatArray:
        """G(q): the joint torques that hold the robot still against gravity, shape (n,) ((N, n))."""
    def bias_torques(self, q: npt.ArrayLike, qd: npt.ArrayLike, out: _FloatArray | None = None) -> _FloatArray:
        """C(q, q̇)q̇ + G(q), by Newton–Euler with q̈ = 0, shape (n,) ((N, n) for a batch)."""
    def forward_dynamics(
        self,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        tau: npt.ArrayLike,
        method: _ForwardDynamicsMethod = "aba",
        friction: bool = False,
        out: _FloatArray | None = None,
    ) -> _FloatArray:
        """q̈ = H⁻¹(τ − C q̇ − G): `method="aba"` (articulated-body algorithm, O(n)) or
        `"cholesky"` (CRBA + RNEA + Cholesky). `friction=True` applies joint friction.
        Raises ValueError when H(q) is singular.

        Shape (n,), or (N, n) for a batch.
        """
    def inverse_dynamics_derivatives(
        self,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        qdd: npt.ArrayLike,
        f_tip: npt.ArrayLike | None = None,
        friction: bool = False,
    ) -> tuple[_FloatArray, _FloatArray]:
        """(∂τ/∂q, ∂τ/∂q̇) of inverse dynamics τ = RNEA(q, q̇, q̈) (+ JᵀF for `f_tip`, + the
        torque that overcomes friction when `friction=True`), each (n, n) with entry (i, j) =
        ∂τᵢ/∂xⱼ, or (N, n, n) for a batch; ∂τ/∂q̈ is `mass_matrix(q)`. Analytical
        (Carpentier & Mansard 2018). Coulomb friction's derivative is taken as zero, also
        at q̇ = 0; viscous friction adds B to the diagonal of ∂τ/∂q̇.
        """
    def mass_matrix_derivatives(self, q: npt.ArrayLike) -> _FloatArray:
        """∂H/∂q, (n, n, n) ((N, n, n, n) for a batch) with entry (i, k, j) = ∂Hᵢₖ/∂qⱼ: the
        inverse-dynamics derivative recursion at rest, all columns of H from one set of
        composite inertias. Not for robots with enforced mimic joints."""
    def mass_matrix_inverse(self, q: npt.ArrayLike, out: _FloatArray | None = None) -> _FloatArray:
        """H(q)⁻¹ (n×n, symmetric, or (N, n, n) for a batch), computed directly by the
        articulated-body recursion (Carpentier 2018), not by inverting H. Raises ValueError
        when H(q) is singular.
        """
    def forward_dynamics_derivatives(
        self,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        tau: npt.ArrayLike,
        friction: bool = False,
    ) -> tuple[_FloatArray, _FloatArray, _FloatArray]:
        """(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = H⁻¹) of forward dynamics q̈ = FD(q, q̇, τ), each (n, n)
        ((N, n, n) for a batch): ∂q̈/∂x = −H⁻¹ ∂τ/∂x at q̈ = FD(q, q̇, τ). `friction=True`
        applies joint friction as `forward_dynamics` does (Coulomb's derivative taken as zero).
        """
    def linearize(
        self, q: npt.ArrayLike, qd: npt.ArrayLike, tau: npt.ArrayLike, friction: bool = False
    ) -> tuple[_FloatArray, _FloatArray]:
        """(A, B) of ẋ = f(x, τ) with x = [q; q̇]: A = [[0, 1], [∂q̈/∂q, ∂q̈/∂q̇]] (2n×2n),
        B = [[0], [H⁻¹]] (2n×n); (N, 2n, 2n) and (N, 2n, n) for a batch. `friction=True`
        applies joint friction as `forward_dynamics` does: the viscous term enters ∂q̈/∂q̇,
        Coulomb's derivative is taken as zero.
        """
    def step_derivatives(
        self,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        tau: npt.ArrayLike,
        dt: float,
        method: Literal["euler", "semi_implicit_euler", "rk4"] = "rk4",
        friction: bool = False,
    ) -> tuple[_FloatArray, _FloatArray]:
        """(A_d, B_d) = (∂x'/∂x, ∂x'/∂τ) of one step x' of length `dt` of the simulator's
        integrator `method` ("euler": semi-implicit Euler, or "rk4"), τ constant over the
        step, x = [q; q̇]: (2n, 2n) and (2n, n), or (N, 2n, 2n) and (N, 2n, n) for a batch.
        `friction=True` includes joint friction as `linearize` does: the Jacobians of
        `simulate(..., friction=True, friction_velocity=0)` while no q̇ᵢ changes sign.
        """
    def friction_torques(self, qd: npt.ArrayLike) -> _FloatArray:
        """The joint friction torque τ_f(q̇) = −(B q̇ + Tc sign q̇) acting on each joint,
        shape (n,) ((N, n) for a batch).
        """
    def static_torques(
        self, q: npt.ArrayLike, wrench: npt.ArrayLike, link: str | None = None,
        out: _FloatArray | None = None,
    ) -> _FloatArray:
        """τ = JᵀF: the joint torques with which the tool (or the named link) exerts the wrench
        F = [f; m] (base frame, moment about the frame origin) on its environment.

        `wrench` is (6,) or (N, 6) with N the batch of q; result (n,) or (N, n).
        """
    @overload
    def kinetic_energy(self, q: Sequence[float], qd: Sequence[float]) -> float:
        """Kinetic energy K = ½ q̇ᵀ H(q) q̇ (rotor energy included), J.

        A float for a single state (n,), an array (N,) for a batch (N, n).
        """
    @overload
    def kinetic_energy(self, q: Sequence[Sequence[float]], qd: Sequence[Sequence[float]]) -> _FloatArray: ...
    @overload
    def kinetic_energy(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> float | _FloatArray: ...
    @overload
    def potential_energy(self, q: Sequence[float]) -> float:
        """Potential energy P = −Σ mᵢ gᵀ p_cᵢ (zero at the base origin), J.

        A float for a single state (n,), an array (N,) for a batch (N, n).
        """
    @overload
    def potential_energy(self, q: Sequence[Sequence[float]]) -> _FloatArray: ...
    @overload
    def potential_energy(self, q: npt.ArrayLike) -> float | _FloatArray: ...
    @overload
    def max_payload(self, q: Sequence[float], torque_limits: npt.ArrayLike | None = None) -> float:
        """The largest payload mass (kg) at the tool point that joint torque limits can hold
        still at q (default limits: the model's effort limits).

        `torque_limits` is (n,). A float for a single state (n,), an array (N,) for a batch.
        """
    @overload
    def max_payload(
        self, q: Sequence[Sequence[float]], torque_limits: npt.ArrayLike | None = None
    ) -> _FloatArray: ...
    @overload
    def max_payload(
        self, q: npt.ArrayLike, torque_limits: npt.ArrayLike | None = None
    ) -> float | _FloatArray: ...
    def _lagrangian(
        self, q: npt.ArrayLike, qd: npt.ArrayLike, method: _LagrangianMethod
    ) -> tuple[_FloatArray]:
        """(H, h, G) by a textbook Lagrangian formulation ("trace" or "jacobian"); use
        `robodyn.lagrangian.equations_of_motion`.

        Returns a 1-tuple holding one flat row [H (row-major), h, G] of length n² + 2n per
        state: shape (n² + 2n,), or (N, n² + 2n) for a batch.
        """
    def plot(
        self, q: npt.ArrayLike, ax: Any = None, *, frames: bool = True, joint_axes: bool = True, filename: Any = None
    ) -> Any:
        """Draws the robot posed at `q` (shape (n,)) as a 3-D stick figure (joint axes, link
        frames) and returns the matplotlib 3-D axes; see `robodyn.plot.plot_robot`. Needs
        matplotlib (`pip install 'robodyn[plot]'`)."""
    def animate(
        self,
        result: SimulationResult | npt.ArrayLike,
        filename: Any = None,
        *,
        fps: float | None = None,
        every: int = 1,
        frames: bool = False,
        writer: Any = None,
    ) -> Any:
        """Plays a simulation result (or an (N, n) array of configurations) and returns the
        matplotlib FuncAnimation; `filename` saves it (".gif" with Pillow, ".mp4" with ffmpeg).
        See `robodyn.plot.animate_robot`."""
    def show(self, q: npt.ArrayLike | None = None, **kwargs: Any) -> Any:
        """Shows the robot at `q` in a 3-D viewer in the web browser and returns the
        `robodyn.viewer.Viewer` (its address is `viewer.url`); the keyword arguments are the
        Viewer's. Needs viser (`pip install 'robodyn[viewer]'`)."""
    @staticmethod
    def from_mjcf(path: str | os.PathLike[str], strict: bool = False) -> Robot:
        """A robot from an MJCF file compiled by MuJoCo (hinge and slide joints); see
        `robodyn.mujoco`. What robodyn does not represent is listed in one
        `robodyn.MujocoConversionWarning` (a ValueError with `strict=True`); free and ball
        joints are a ValueError. Needs mujoco (`pip install 'robodyn[mujoco]'`)."""
    @staticmethod
    def from_mujoco(model: Any, strict: bool = False) -> Robot:
        """A robot from a compiled `mujoco.MjModel` (hinge and slide joints): bodies as links,
        q = qpos, v = qvel; see `robodyn.mujoco` and `from_mjcf`."""
    def from_mujoco_state(self, qpos: npt.ArrayLike, qvel: npt.ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """(q, v) of MuJoCo's (qpos, qvel), (nq,) and (nv,) or batches (N, nq) and (N, nv), for a
        robot loaded by `from_mujoco`/`from_mjcf` (a ValueError for any other robot)."""
    def mujoco_state(self, q: npt.ArrayLike, v: npt.ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """(qpos, qvel) of robodyn's (q, v): the inverse of `from_mujoco_state`."""
    def mujoco_step_derivatives(
        self, qpos: npt.ArrayLike, qvel: npt.ArrayLike, qfrc: npt.ArrayLike, dt: float
    ) -> tuple[_FloatArray, _FloatArray]:
        """(A, B) of MuJoCo's semi-implicit Euler step in MuJoCo's coordinates (see
        robodyn.mujoco.mujoco_step_derivatives): for hinges and slides
        `step_derivatives(q, v, qfrc, dt, "euler")`."""
    def contact_jacobian(self, q: npt.ArrayLike, contacts: Sequence[Any]) -> _FloatArray:
        """J_c (m × nv): the contacts' velocity rows, world axes at each contact point,
        linear before angular, in contact order (a loop closure: relative to `other`)."""
    def contact_acceleration_bias(self, q: npt.ArrayLike, v: npt.ArrayLike, contacts: Sequence[Any]) -> _FloatArray:
        """γ = J̇_c v (m,): the contacts' classical acceleration at zero q̈ (world axes)."""
    def constrained_dynamics(
        self,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        tau: npt.ArrayLike,
        contacts: Sequence[Any],
        baumgarte: tuple[float, float] | None = None,
        damping: float = 0.0,
    ) -> tuple[_FloatArray, _FloatArray]:
        """(q̈, forces) of the constrained equations of motion H q̈ + b = τ + J_cᵀ f,
        J_c q̈ = −γ − k_p e − k_d J_c v (`baumgarte` = (k_p, k_d), zero by default):
        `forces` (m,) are what the environment exerts on the robot, in contact
        order, world axes. `damping` μ ≥ 0 regularises a redundant or singular
        contact set ((Λ⁻¹ + μ1) f = …); at 0 a singular one gets least-norm forces."""
    def constrained_dynamics_derivatives(
        self,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        tau: npt.ArrayLike,
        contacts: Sequence[Any],
        baumgarte: tuple[float, float] | None = None,
        damping: float = 0.0,
    ) -> tuple[_FloatArray, _FloatArray, _FloatArray, _FloatArray, _FloatArray, _FloatArray]:
        """(∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ, ∂f/∂q, ∂f/∂v, ∂f/∂τ): the analytical derivatives of
        `constrained_dynamics` (same arguments), q in the tangent space; each
        (nv, nv) for q̈ and (m, nv) for the forces ((N, ...) for a batch).
        Pinocchio's `computeConstraintDynamicsDerivatives`. Not for robots with
        enforced mimic joints."""
    def impulse_dynamics(
        self, q: npt.ArrayLike, v_minus: npt.ArrayLike, contacts: Sequence[Any], restitution: float = 0.0, damping: float = 0.0
    ) -> tuple[_FloatArray, _FloatArray]:
        """(v⁺, impulses): the velocity just after an impact on `contacts` and the
        impulses that make it, J_c v⁺ = −e·J_c v⁻ (e = `restitution` in [0, 1])."""
    def inverse_dynamics_with_contacts(
        self, q: npt.ArrayLike, v: npt.ArrayLike, qdd: npt.ArrayLike, contacts: Sequence[Any], actuated: npt.ArrayLike | None = None
    ) -> tuple[_FloatArray, _FloatArray, Any]:
        """(τ, forces, residual): whole-body inverse dynamics. The unactuated
        coordinates (`actuated`, a boolean mask of nv; by default a floating base's
        six are unactuated, every joint of a fixed base actuated) exert nothing: the
        least-norm contact forces carry them, τ = RNEA(q, v, q̈) − J_cᵀ f. `residual`
        is zero when q̈ agrees with the contacts (J_c q̈ + γ = 0) and the forces can
        carry the unactuated coordinates; else it measures by how much they fail."""
    def to_mjcf(self) -> str:
        """The robot as MJCF that MuJoCo compiles to the same kinematics and dynamics
        (explicit inertials, hinge and slide joints with range, armature, damping,
        frictionloss and actuatorfrcrange, gravity, the tool as a site); see
        `robodyn.mujoco.to_mjcf`."""
    def _skeleton(
        self, q: npt.ArrayLike
    ) -> tuple[_FloatArray, _FloatArray, list[int | None], list[Literal["revolute", "prismatic"]], list[int | None]]:
        """The kinematic tree posed at `q` (one configuration): joint poses in the base frame,
        joint axes in the joint frames, parents, kinds and the joint of every link."""
    def simulate(
        self,
        q0: npt.ArrayLike,
        qd0: npt.ArrayLike,
        t_final: float,
        dt: float = 1e-3,
        torque: npt.ArrayLike | _TorqueFunction | ComputedTorque | PDGravity | OperationalSpace | None = None,
        method: _Integrator = "rk4",
        rtol: float = 1e-8,
        atol: float = 1e-10,
        friction: bool = False,
        progress: bool | Callable[[float], object] | None = None,
        friction_velocity: float = 0.01,
        store_every: int = 1,
        contacts: Sequence[Any] | None = None,
        baumgarte: tuple[float, float] | None = None,
        damping: float = 0.0,
    ) -> SimulationResult:
        """Integrates the forward dynamics from (q0, qd0) for `t_final` seconds and returns the
        motion sampled every `dt` (every `store_every`-th sample kept, and the last).
        `torque`: None (zero), an array (n,) held constant or (m, n) held over each interval
        (at least one row per interval), a callable τ(t, q, qd), or a built-in controller
        (`control.ComputedTorque`, `control.PDGravity`, whose loop runs without the GIL).
        `method`: "euler" (semi-implicit), "rk4" or "dopri5" (adaptive, `rtol`, `atol`).
        `friction=True` applies joint friction, its Coulomb term regularised as
        Tc·tanh(q̇/friction_velocity). `progress`: True shows a bar of simulated time, a
        callable is called with the fraction done.
        `contacts` (a list of robodyn.Contact:
        held points, welded frames, closed loops) makes the accelerations the constrained
        dynamics, with Baumgarte gains `baumgarte` = (kp, kd) and `damping`: then `method`
        is "euler" or "rk4", `torque` None, an array (n,) or a callable, without friction,
        progress or store_every.
        """
    def __reduce__(self) -> tuple[Callable[[str, int, bytes], Robot], tuple[str, int, bytes]]:
        """Pickling and copying: the robot as what it was built from (its builder input or DH
        table and the `with_*` derivations since), rebuilt on load, so that the copy computes
        bitwise the same results.
        """
    def __eq__(self, value: object, /) -> bool:
        """Robots are equal when their models are (joints, links, inertias, drives, tool,
        gravity), however they were made."""
    def __hash__(self) -> int:
        """A hash consistent with ==."""

@final
class Trajectory:
    """A joint-space trajectory; `sample(t)` gives (q, qd, qdd) for a time or an array of times."""

    @property
    def n(self) -> int:
        """Number of joints."""
    @property
    def duration(self) -> float:
        """The time at which the trajectory ends (it holds its end point after)."""
    def sample(self, t: npt.ArrayLike) -> tuple[_FloatArray, _FloatArray, _FloatArray]:
        """(q, qd, qdd) at `t`: arrays (n,) for a scalar t, (len(t), n) for an array."""

@final
class CartesianTrajectory:
    """A straight line of the tool between two poses: the position along the segment, the
    orientation along the shortest arc (slerp), both with quintic time scaling
    s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/duration (at rest at both ends, holding its end poses
    outside [0, duration]). `sample(t)` gives the pose (4×4), the twist [v; ω] and the
    acceleration [a; α] (6,), base frame, rows as in `Robot.jacobian`."""

    def __new__(cls, start: npt.ArrayLike, end: npt.ArrayLike, duration: float) -> CartesianTrajectory:
        """The line from the pose `start` to the pose `end` (4×4, base frame) in `duration` s."""
    @property
    def start(self) -> _FloatArray:
        """The start pose (4×4)."""
    @property
    def end(self) -> _FloatArray:
        """The end pose (4×4)."""
    @property
    def duration(self) -> float:
        """The time at which the line ends."""
    def sample(self, t: npt.ArrayLike) -> tuple[_FloatArray, _FloatArray, _FloatArray]:
        """(T, twist, acceleration) at `t`: shapes (4, 4), (6,), (6,) for a scalar t and
        (m, 4, 4), (m, 6), (m, 6) for an array of m times."""

@final
class OperationalSpace:
    """Khatib's (1987) operational-space controller tracking a `CartesianTrajectory` with the
    tool (or the named link's origin): F = Λ(ẍ_d + K_d ė + K_p e) + μ + p,
    e = [p_d − p; log(R_d Rᵀ)], τ = Jᵀ F + N τ₀ with the dynamically consistent null-space
    projector N = 1 − Jᵀ J̄ᵀ, J̄ = H⁻¹ Jᵀ Λ, and the posture torque
    τ₀ = H (K_p,null (q_null − q) − K_d,null q̇) + C q̇ + G (which moves a redundant arm in
    its null space only). `kp`, `kd`: one gain or six (rows [x, y, z, ωx, ωy, ωz]);
    `q_null` default: the middle of the joint limits; `kp_null`, `kd_null` (default 10 and
    5): one gain or one per joint. `robot` is the controller's model of the plant."""

    def __new__(
        cls,
        robot: Robot,
        trajectory: CartesianTrajectory,
        kp: npt.ArrayLike,
        kd: npt.ArrayLike,
        q_null: npt.ArrayLike | None = None,
        kp_null: npt.ArrayLike | None = None,
        kd_null: npt.ArrayLike | None = None,
        link: str | None = None,
    ) -> OperationalSpace:
        """An operational-space controller tracking `trajectory` with the task gains `kp`,
        `kd` and the posture `q_null` with the gains `kp_null`, `kd_null`."""
    def torque(self, t: float, q: npt.ArrayLike, qd: npt.ArrayLike) -> _FloatArray:
        """τ(t, q, q̇), shape (n,)."""

@final
class ComputedTorque:
    """Computed-torque control: τ = H(q)(q̈_d + K_d ė + K_p e) + C(q,q̇)q̇ + G(q), e = q_d − q,
    with `robot` as the controller's model (which may differ from the simulated plant).

    Gains `kp`, `kd` are a scalar or one per joint.
    """

    def __new__(
        cls, robot: Robot, trajectory: Trajectory, kp: npt.ArrayLike, kd: npt.ArrayLike
    ) -> ComputedTorque:
        """A computed-torque controller tracking `trajectory` with gains `kp`, `kd` (scalar or (n,))."""
    def torque(self, t: float, q: npt.ArrayLike, qd: npt.ArrayLike) -> _FloatArray:
        """τ(t, q, q̇), shape (n,)."""

@final
class PDGravity:
    """PD control with gravity compensation: τ = K_p(q_ref − q) − K_d q̇ + G(q).

    Gains `kp`, `kd` are a scalar or one per joint.
    """

    def __new__(
        cls, robot: Robot, q_ref: npt.ArrayLike, kp: npt.ArrayLike, kd: npt.ArrayLike
    ) -> PDGravity:
        """A PD + gravity controller regulating to `q_ref` (n,) with gains `kp`, `kd` (scalar or (n,))."""
    def torque(self, t: float, q: npt.ArrayLike, qd: npt.ArrayLike) -> _FloatArray:
        """τ(t, q, q̇), shape (n,)."""

@final
class SimulationResult:
    """The sampled motion of `Robot.simulate`: arrays t (m,), q, qd, qdd, tau (m, n)."""

    @property
    def t(self) -> _FloatArray:
        """Sample times, s, shape (m,)."""
    @property
    def q(self) -> _FloatArray:
        """Joint positions at the sample times, shape (m, n)."""
    @property
    def qd(self) -> _FloatArray:
        """Joint velocities at the sample times, shape (m, n)."""
    @property
    def qdd(self) -> _FloatArray:
        """Joint accelerations at the sample times, shape (m, n)."""
    @property
    def tau(self) -> _FloatArray:
        """Applied joint torques at the sample times, shape (m, n)."""
    @property
    def steps(self) -> int:
        """Integrator steps taken."""
    def plot(self, reference: Any = None, *, filename: Any = None, joint_names: Any = None) -> Any:
        """Draws q, q̇ and τ over time (and the tracking error q_ref − q when `reference`, a
        trajectory or an array of positions, is given) and returns the matplotlib figure; see
        `robodyn.plot.plot_result`."""

@final
class IKResult:
    """The answer of `Robot.inverse_kinematics` and `FloatingRobot.inverse_kinematics`: `q`
    the joint vector or configuration (the best found when the solve failed), `success`
    whether the weighted residual reached `tol`, `iterations` over all attempts, `restarts`
    used, `residual` √(eᵀ W e) at `q` (m and rad). For a batch of N targets: `q` (N, n) or
    (N, nq) and arrays of N for the others."""

    @property
    def q(self) -> _FloatArray:
        """The joint vector (n,) or configuration (nq,), or (N, ·) for a batch (the best found
        where a solve failed)."""
    @property
    def success(self) -> bool | npt.NDArray[np.bool_]:
        """Whether the weighted residual reached `tol`: a bool, or (N,) bools."""
    @property
    def iterations(self) -> int | npt.NDArray[np.int64]:
        """Iterations over all attempts: an int, or (N,) ints."""
    @property
    def restarts(self) -> int | npt.NDArray[np.int64]:
        """Restarts used (0 when the first attempt succeeded): an int, or (N,) ints."""
    @property
    def residual(self) -> float | _FloatArray:
        """The weighted residual √(eᵀ W e) at `q`, m and rad: a float, or (N,) floats."""

def set_num_threads(n: int) -> None:
    """Sets the number of threads of batched calls in this process (1: on the calling thread).
    Overrides the environment variable ROBODYN_NUM_THREADS.
    """

def _ffi_register(robot: Robot | FloatingRobot) -> int:
    """The registry key of `robot` (a Robot or FloatingRobot) for robodyn.jax's XLA custom
    calls, which find the robot by it (registered on first use, kept for the process)."""
def _ffi_value_handler() -> int:
    """The address of the XLA FFI handler of robodyn.jax's values (for jax.ffi.pycapsule)."""
def _ffi_partials_handler() -> int:
    """The address of the XLA FFI handler of robodyn.jax's values with their partials."""
def get_num_threads() -> int:
    """The number of threads the next batched call will use: set_num_threads, else the
    environment variable ROBODYN_NUM_THREADS (read at first use), else the number of cores.
    """

def _restore(kind: str, format: int, data: bytes, quiet: bool = False) -> Any:
    """Rebuilds a pickled robodyn object (`kind` its class name, `format` the version of the
    pickled form, `data` its serialised value); a newer format raises ValueError naming it.
    """

def _two_link(
    m1: float = 1.0,
    m2: float = 1.0,
    l1: float = 1.0,
    l2: float = 1.0,
    motor_inertia: tuple[float, float] = ...,
) -> Robot:
    """The course chapter's planar 2-DOF arm in a vertical plane (uniform thin rods, gravity (0, −9.81, 0));
    `motor_inertia` is I_act per joint (default (0.0, 0.0)). Use `robodyn.models.two_link`.
    """

def _puma560() -> Robot:
    """Corke's Unimation Puma 560 (standard DH). Use `robodyn.models.puma560`."""

def _stanford() -> Robot:
    """The Stanford arm (standard DH, joint 3 prismatic). Use `robodyn.models.stanford`."""

def _panda() -> Robot:
    """The Franka Emika Panda (modified DH, Gaz et al. 2019). Use `robodyn.models.panda`."""

def _cart_pendulum(cart_mass: float = 1.0, mass: float = 1.0, length: float = 1.0) -> Robot:
    """The course chapter's Ex. 4.2 cart-pendulum (prismatic cart, revolute pendulum with a point mass).
    Use `robodyn.models.cart_pendulum`.
    """

def _double_pendulum(m1: float = 1.0, m2: float = 1.0, l1: float = 1.0, l2: float = 1.0) -> Robot:
    """The course chapter's Ex. 4.3 double pendulum (point masses at the link ends).
    Use `robodyn.models.double_pendulum`.
    """

def _quintic(q0: npt.ArrayLike, q1: npt.ArrayLike, duration: float) -> Trajectory:
    """Rest-to-rest quintic from q0 to q1 (1-D, length n) in `duration` s.
    Use `robodyn.trajectory.quintic`.
    """

def _trapezoidal(q0: npt.ArrayLike, q1: npt.ArrayLike, duration: float, blend: float) -> Trajectory:
    """Trapezoidal velocity profile from q0 to q1 with `blend` s of constant acceleration at each
    end. Use `robodyn.trajectory.trapezoidal`.
    """

def _via_points(points: Sequence[Sequence[float]], times: Sequence[float]) -> Trajectory:
    """Quintic segments through `points` (m, n) at `times` (m,). Use `robodyn.trajectory.via_points`."""
