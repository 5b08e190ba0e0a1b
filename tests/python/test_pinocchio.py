"""robodyn against Pinocchio on example-robot-data's URDFs, to 1e-9 relative.

Both libraries load the same URDF with a fixed base (Pinocchio: ``buildModelFromUrdf(path)``
with no root joint). The two order the joints differently: robodyn walks the tree depth
first, children in file order; Pinocchio's URDF parser (urdfdom) visits children sorted by
joint name, so the hand's and the quadruped's coordinates come out permuted. Every vector
and matrix is therefore mapped by joint name. Pinocchio stores a continuous joint as
(cos θ, sin θ) in q (nq = 2, nv = 1); robodyn stores θ.

Pinocchio's rnea/crba/aba ignore URDF ``<dynamics damping friction>``; robodyn ignores
friction by default too. Mimic tags are ignored by both (``mimic=False`` is Pinocchio's
default): every revolute, continuous or prismatic joint is one coordinate.

Needs ``pin`` and the URDFs of ``example-robot-data`` (PyPI). The data is found through
``ROBODYN_URDF_DIR``, the ``example_robot_data`` module (PyPI ``example-robot-data-loaders``;
``example-robot-data`` >= 6 ships the URDFs without a Python module), or the cmeel prefix
in site-packages. The tests marked "reference" check this file's Pinocchio-side mapping
with Pinocchio alone, so they run before robodyn is built.
"""

from __future__ import annotations

import functools
import math
import os
import xml.etree.ElementTree as ET
import zlib

import numpy as np
import pytest

import robot_data

pin = pytest.importorskip("pinocchio")

N_STATES = 50
RTOL = 1e-9

# name -> path relative to example-robot-data's robots/ directory
ROBOTS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    # 7 revolute + 2 prismatic fingers; finger_joint2 mimics finger_joint1 (ignored) and
    # its axis is (0, -1, 0)
    "panda": "panda_description/urdf/panda.urdf",
    # joint limits lower = upper = 0 in the file: sampled in [-pi, pi]
    "double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
    "double_pendulum_continuous": "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
    # root link arm_left_1_link; 9 fixed joints (the gripper's mimic joints are fixed);
    # <transmission> blocks hold <joint name=...> elements that are not joints
    "talos_left_arm": "talos_data/robots/talos_left_arm.urdf",
    # branched: head, two arms with two-finger grippers (prismatic, one mimic each); 19
    # joints, 57 links; file order, depth-first order and Pinocchio's order all differ;
    # rotated inertial frames (inertial rpy) on the grippers; root link "base" has no inertial
    "baxter": "baxter_description/urdf/baxter.urdf",
    # branched: four fingers on the palm; one axis (-1, 0, 0); Pinocchio order differs
    "allegro_right_hand": "allegro_hand_description/urdf/allegro_right_hand.urdf",
    # branched: four legs on the trunk (floating in real life, fixed here); order differs
    "anymal": "anymal_b_simple_description/robots/anymal.urdf",
    # 3 continuous + 3 revolute joints (Pinocchio nq = 9, nv = 6)
    "kinova": "kinova_description/robots/kinova.urdf",
}

GRAVITY = np.array([0.0, 0.0, -9.81])


# --------------------------------------------------------------------------------------
# locating the data


def _robots_dir() -> str | None:
    return robot_data.robots_dir(ROBOTS["ur5"])

ROBOTS_DIR = _robots_dir()
if ROBOTS_DIR is None:
    pytest.skip(
        "example-robot-data's URDFs not found (pip install example-robot-data, or set ROBODYN_URDF_DIR)",
        allow_module_level=True,
    )


def urdf_path(name: str) -> str:
    return os.path.join(ROBOTS_DIR, ROBOTS[name])


# --------------------------------------------------------------------------------------
# the URDF as written (independent of both libraries)


class Urdf:
    """Joints and links read straight from the file."""

    def __init__(self, path: str):
        root = ET.parse(path).getroot()
        self.links = [link.get("name") for link in root.findall("link")]
        joints = root.findall("joint")  # direct children only: not <transmission><joint>
        children: dict[str, list] = {}
        child_links = set()
        self.kind, self.limits = {}, {}
        for j in joints:
            name, kind = j.get("name"), j.get("type")
            self.kind[name] = kind
            children.setdefault(j.find("parent").get("link"), []).append(j)
            child_links.add(j.find("child").get("link"))
            lim = j.find("limit")
            if lim is not None and lim.get("lower") is not None and lim.get("upper") is not None:
                self.limits[name] = (float(lim.get("lower")), float(lim.get("upper")))
        self.parent_links = set(children)
        roots = [link for link in self.links if link not in child_links]
        assert len(roots) == 1, f"{path}: roots {roots}"
        self.root = roots[0]
        # depth-first from the root, children in file order: robodyn's documented order
        self.dfs_joints: list[str] = []
        self.dfs_links: list[str] = []

        def walk(link):
            self.dfs_links.append(link)
            for j in children.get(link, []):
                if j.get("type") != "fixed":
                    self.dfs_joints.append(j.get("name"))
                walk(j.find("child").get("link"))

        walk(self.root)

    def sample_range(self, joint: str) -> tuple[float, float]:
        kind = self.kind[joint]
        lo, hi = self.limits.get(joint, (0.0, 0.0))
        if kind == "continuous" or (kind == "revolute" and not lo < hi):
            return -math.pi, math.pi
        if not lo < hi:  # prismatic without usable limits
            return -0.5, 0.5
        return lo, hi


@functools.lru_cache(maxsize=None)
def urdf(name: str) -> Urdf:
    return Urdf(urdf_path(name))


# --------------------------------------------------------------------------------------
# Pinocchio, seen in robodyn's coordinates


class PinRef:
    """Pinocchio's answers, mapped to a joint order given by name (robodyn's)."""

    def __init__(self, path: str | None, joint_names: list[str], model=None):
        self.model = model if model is not None else pin.buildModelFromUrdf(path)
        self.data = self.model.createData()
        m = self.model
        self.n = len(joint_names)
        iq, nq, iv = [], [], []
        for name in joint_names:
            jid = m.getJointId(name)
            assert jid < m.njoints, f"joint {name!r} is not in Pinocchio's model {list(m.names)}"
            assert m.nvs[jid] == 1 and m.nqs[jid] in (1, 2), f"joint {name!r}: nq={m.nqs[jid]} nv={m.nvs[jid]}"
            iq.append(m.idx_qs[jid])
            nq.append(m.nqs[jid])
            iv.append(m.idx_vs[jid])
        assert sorted(iv) == list(range(m.nv)), f"joint names {joint_names} do not cover Pinocchio's nv={m.nv}"
        self.iq, self.nq = np.array(iq), np.array(nq)
        self.iv = np.array(iv)  # robodyn index k  <->  Pinocchio velocity index iv[k]
        self.continuous = self.nq == 2

    # robodyn vectors -> Pinocchio vectors
    def q(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        q = np.zeros(self.model.nq)
        one = ~self.continuous
        q[self.iq[one]] = x[one]
        q[self.iq[self.continuous]] = np.cos(x[self.continuous])
        q[self.iq[self.continuous] + 1] = np.sin(x[self.continuous])
        return q

    def v(self, x) -> np.ndarray:
        v = np.empty(self.model.nv)
        v[self.iv] = x
        return v

    # Pinocchio velocity-space results -> robodyn order
    def back(self, y) -> np.ndarray:
        return np.asarray(y)[self.iv]

    def rnea(self, q, qd, qdd):
        return self.back(pin.rnea(self.model, self.data, self.q(q), self.v(qd), self.v(qdd)))

    def gravity(self, q):
        return self.back(pin.computeGeneralizedGravity(self.model, self.data, self.q(q)))

    def coriolis(self, q, qd):
        nle = pin.nonLinearEffects(self.model, self.data, self.q(q), self.v(qd))
        g = pin.computeGeneralizedGravity(self.model, self.data, self.q(q))
        return self.back(nle - g)

    def mass_matrix(self, q):
        M = np.array(pin.crba(self.model, self.data, self.q(q)))
        M = np.triu(M) + np.triu(M, 1).T  # Pinocchio fills the upper triangle only
        return M[np.ix_(self.iv, self.iv)]

    def aba(self, q, qd, tau):
        return self.back(pin.aba(self.model, self.data, self.q(q), self.v(qd), self.v(tau)))

    def center_of_mass(self, q):
        return np.array(pin.centerOfMass(self.model, self.data, self.q(q)))

    def com_jacobian(self, q):
        return np.asarray(pin.jacobianCenterOfMass(self.model, self.data, self.q(q)))[:, self.iv]

    def centroidal(self, q, qd):
        """(A_g, h_g, Ȧ_g): rows [linear; angular about the centre of mass], world axes."""
        qq, v = self.q(q), self.v(qd)
        ag = np.array(pin.ccrba(self.model, self.data, qq, v))[:, self.iv]
        hg = pin.computeCentroidalMomentum(self.model, self.data, qq, v)
        dag = np.array(pin.dccrba(self.model, self.data, qq, v))[:, self.iv]
        return ag, np.concatenate([hg.linear, hg.angular]), dag

    def frame_id(self, link: str) -> int:
        fid = self.model.getFrameId(link, pin.FrameType.BODY)
        assert fid < self.model.nframes, f"link {link!r} has no BODY frame in Pinocchio's model"
        return fid

    def pose(self, q, link: str) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, self.q(q))
        return self.data.oMf[self.frame_id(link)].homogeneous

    def poses(self, q, links) -> dict[str, np.ndarray]:
        pin.forwardKinematics(self.model, self.data, self.q(q))
        pin.updateFramePlacements(self.model, self.data)
        return {link: self.data.oMf[self.frame_id(link)].homogeneous.copy() for link in links}

    def jacobian(self, q, link: str) -> np.ndarray:
        """6×n, rows [v; ω] of the link frame's origin, both in the base frame."""
        J = pin.computeFrameJacobian(
            self.model, self.data, self.q(q), self.frame_id(link), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return np.asarray(J)[:, self.iv]


@functools.lru_cache(maxsize=None)
def states(name: str, n: int):
    """N_STATES seeded states (q within limits or in [-π, π]; qd, qdd, tau normal)."""
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    u = urdf(name)
    lo, hi = np.array([u.sample_range(j) for j in u.dfs_joints]).T
    assert len(lo) == n
    Q = rng.uniform(lo, hi, size=(N_STATES, n))
    QD = rng.standard_normal((N_STATES, n))
    QDD = rng.standard_normal((N_STATES, n))
    TAU = rng.standard_normal((N_STATES, n))
    return Q, QD, QDD, TAU


def assert_close(actual, expected, what: str, rtol: float = RTOL):
    """rtol elementwise, plus an atol of rtol × the reference's largest magnitude."""
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape}, expected {expected.shape}"
    scale = max(float(np.max(np.abs(expected), initial=0.0)), 1e-300)
    atol = rtol * scale
    err = np.abs(actual - expected)
    bad = err > atol + rtol * np.abs(expected)
    if np.any(bad) or not np.all(np.isfinite(actual)):
        worst = np.unravel_index(np.argmax(np.where(np.isfinite(err), err, np.inf)), err.shape)
        with np.printoptions(precision=12, linewidth=160, suppress=False):
            raise AssertionError(
                f"{what}: {int(np.sum(bad))} of {err.size} entries differ; worst at {tuple(int(i) for i in worst)}: "
                f"got {float(actual[worst]):.17g}, expected {float(expected[worst]):.17g} (|diff| {err[worst]:.3e}, "
                f"allowed {atol + rtol * abs(expected[worst]):.3e}, reference scale {scale:.3e})\n"
                f"got:\n{actual}\nexpected:\n{expected}"
            )


def links_to_check(name: str) -> list[str]:
    return urdf(name).dfs_links


@functools.lru_cache(maxsize=None)
def jacobian_links(name: str) -> tuple[str, ...]:
    """The leaves (tool links, fingertips, feet) and one link half way down the first branch."""
    u = urdf(name)
    leaves = [link for link in u.dfs_links if link not in u.parent_links]
    middle = u.dfs_links[len(u.dfs_links) // 2]
    return tuple(dict.fromkeys(leaves + [middle]))


# --------------------------------------------------------------------------------------
# reference checks: this file's Pinocchio mapping against Pinocchio itself (no robodyn)


@pytest.mark.parametrize("name", list(ROBOTS))
def test_reference_mapping_is_consistent(name):
    """Under the file-order DFS naming, the mapped Pinocchio quantities obey the identities
    that tie them together: J = ∂pose/∂q (central differences in θ, so the continuous
    joints' (cos, sin) encoding is exercised), M e_k = rnea(q, 0, e_k) − g, aba = rnea⁻¹."""
    u = urdf(name)
    ref = PinRef(urdf_path(name), u.dfs_joints)
    n = ref.n
    Q, QD, QDD, TAU = states(name, n)
    g0 = ref.model.gravity.copy()
    for i in range(3):
        q = Q[i]
        for link in jacobian_links(name):
            J = ref.jacobian(q, link)
            Jfd = np.zeros((6, n))
            h = 1e-6
            for k in range(n):
                dq = np.zeros(n)
                dq[k] = h
                Tp, Tm = ref.pose(q + dq, link), ref.pose(q - dq, link)
                Jfd[:3, k] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
                dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ ref.pose(q, link)[:3, :3].T
                Jfd[3:, k] = [dR[2, 1], dR[0, 2], dR[1, 0]]
            assert_close(J, Jfd, f"{name}: reference jacobian {link} vs finite differences, state {i}", rtol=1e-6)
        g = ref.gravity(q)
        assert_close(ref.rnea(q, np.zeros(n), np.zeros(n)), g, f"{name}: rnea(q,0,0) vs gravity, state {i}")
        M = ref.mass_matrix(q)
        assert_close(M, M.T, f"{name}: mass matrix symmetry, state {i}")
        cols = np.column_stack([ref.rnea(q, np.zeros(n), e) - g for e in np.eye(n)])
        assert_close(M, cols, f"{name}: crba vs rnea columns, state {i}", rtol=1e-8)
        tau = ref.rnea(q, QD[i], QDD[i])
        assert_close(ref.aba(q, QD[i], tau), QDD[i], f"{name}: aba(rnea) round trip, state {i}", rtol=1e-7)
        assert_close(
            ref.coriolis(q, QD[i]) + g + M @ QDD[i], tau, f"{name}: nle split, state {i}", rtol=1e-8
        )
        # poses agree whichever forward-kinematics entry point is used
        ps = ref.poses(q, links_to_check(name))
        for link, T in ps.items():
            assert_close(ref.pose(q, link), T, f"{name}: frame placement {link}, state {i}")
    assert np.allclose(g0.linear, GRAVITY) and np.allclose(g0.angular, 0.0)
    # the joint sets agree; only the order may differ
    assert sorted(u.dfs_joints) == sorted(ref.model.names[1:]), f"{name}: joints {u.dfs_joints} vs {list(ref.model.names)}"


# --------------------------------------------------------------------------------------
# robodyn vs Pinocchio


@pytest.fixture(scope="module")
def robodyn():
    import robodyn  # a failure here is a failure: robodyn must be built and installed

    return robodyn


@functools.lru_cache(maxsize=None)
def _load(name: str):
    import robodyn

    robot = robodyn.Robot.from_urdf(urdf_path(name))
    return robot, PinRef(urdf_path(name), list(robot.joint_names))


@pytest.fixture(params=list(ROBOTS))
def case(request, robodyn):
    name = request.param
    robot, ref = _load(name)
    Q, QD, QDD, TAU = states(name, robot.n)
    return name, robot, ref, Q, QD, QDD, TAU


def test_structure(case):
    name, robot, ref, *_ = case
    u = urdf(name)
    assert robot.n == ref.model.nv, (
        f"{name}: robot.n = {robot.n}, Pinocchio (mimic ignored) has nv = {ref.model.nv}; "
        "every revolute/continuous/prismatic joint, mimic or not, is one coordinate"
    )
    assert list(robot.joint_names) == u.dfs_joints, (
        f"{name}: joint_names {list(robot.joint_names)}, expected the depth-first file order {u.dfs_joints}"
    )
    assert set(u.links) <= set(robot.link_names), (
        f"{name}: links missing from robot.link_names: {sorted(set(u.links) - set(robot.link_names))}"
    )
    assert_close(robot.gravity, GRAVITY, f"{name}: gravity")


def test_link_poses(case):
    name, robot, ref, Q, *_ = case
    links = links_to_check(name)
    for i, q in enumerate(Q):
        expected = ref.poses(q, links)
        for link in links:
            assert_close(
                robot.forward_kinematics(q, link=link), expected[link], f"{name}: pose of {link}, state {i}"
            )
        all_poses = np.asarray(robot.link_poses(q))
        names = list(robot.link_names)
        for link in links:
            assert_close(
                all_poses[names.index(link)], expected[link], f"{name}: link_poses()[{link}], state {i}"
            )


def test_jacobians(case):
    name, robot, ref, Q, *_ = case
    for i, q in enumerate(Q):
        for link in jacobian_links(name):
            assert_close(
                robot.jacobian(q, link=link), ref.jacobian(q, link), f"{name}: jacobian of {link}, state {i}"
            )


def test_inverse_dynamics(case):
    name, robot, ref, Q, QD, QDD, _ = case
    for i in range(N_STATES):
        assert_close(
            robot.inverse_dynamics(Q[i], QD[i], QDD[i]),
            ref.rnea(Q[i], QD[i], QDD[i]),
            f"{name}: inverse_dynamics vs pin.rnea, state {i}",
        )


def test_mass_matrix(case):
    name, robot, ref, Q, *_ = case
    for i, q in enumerate(Q):
        assert_close(robot.mass_matrix(q), ref.mass_matrix(q), f"{name}: mass_matrix vs pin.crba, state {i}")


def test_gravity_torques(case):
    name, robot, ref, Q, *_ = case
    for i, q in enumerate(Q):
        assert_close(
            robot.gravity_torques(q), ref.gravity(q), f"{name}: gravity_torques vs pin.computeGeneralizedGravity, state {i}"
        )


def test_forward_dynamics(case):
    name, robot, ref, Q, QD, _, TAU = case
    for i in range(N_STATES):
        assert_close(
            robot.forward_dynamics(Q[i], QD[i], TAU[i]),
            ref.aba(Q[i], QD[i], TAU[i]),
            f"{name}: forward_dynamics vs pin.aba, state {i}",
        )


def test_centre_of_mass_and_centroidal_momentum(case):
    name, robot, ref, Q, QD, *_ = case
    for i in range(0, N_STATES, 5):
        q, qd = Q[i], QD[i]
        assert_close(robot.center_of_mass(q), ref.center_of_mass(q), f"{name}: center_of_mass vs pin.centerOfMass, state {i}")
        assert_close(robot.com_jacobian(q), ref.com_jacobian(q), f"{name}: com_jacobian vs pin.jacobianCenterOfMass, state {i}")
        ag, hg, dag = ref.centroidal(q, qd)
        assert_close(robot.centroidal_momentum_matrix(q), ag, f"{name}: centroidal_momentum_matrix vs pin.ccrba, state {i}")
        assert_close(robot.centroidal_momentum(q, qd), hg, f"{name}: centroidal_momentum vs pin.computeCentroidalMomentum, state {i}")
        assert_close(robot.centroidal_momentum_matrix_dot(q, qd), dag, f"{name}: centroidal_momentum_matrix_dot vs pin.dccrba, state {i}")
    # Batches row by row.
    rows = slice(0, 9)
    for method, args in (
        ("center_of_mass", (Q[rows],)),
        ("com_jacobian", (Q[rows],)),
        ("centroidal_momentum_matrix", (Q[rows],)),
        ("centroidal_momentum", (Q[rows], QD[rows])),
        ("centroidal_momentum_matrix_dot", (Q[rows], QD[rows])),
    ):
        batch = getattr(robot, method)(*args)
        for k in range(9):
            assert np.array_equal(batch[k], getattr(robot, method)(*(a[k] for a in args))), f"{name}: {method} row {k}"


def test_coriolis(case):
    name, robot, ref, Q, QD, *_ = case
    for i in range(N_STATES):
        C = np.asarray(robot.coriolis_matrix(Q[i], QD[i]))
        assert C.shape == (robot.n, robot.n), f"{name}: coriolis_matrix shape {C.shape}"
        assert_close(
            C @ QD[i], ref.coriolis(Q[i], QD[i]), f"{name}: coriolis_matrix @ qd vs pin.nonLinearEffects - g, state {i}"
        )


def test_batched(case):
    name, robot, ref, Q, QD, QDD, TAU = case
    n = robot.n
    # any memory layout: a Fortran-ordered copy must give the same answers
    tau = robot.inverse_dynamics(Q, QD, np.asfortranarray(QDD))
    assert np.shape(tau) == (N_STATES, n), f"{name}: batched inverse_dynamics shape {np.shape(tau)}"
    for i in range(N_STATES):
        assert_close(tau[i], ref.rnea(Q[i], QD[i], QDD[i]), f"{name}: batched inverse_dynamics row {i}")
    M = robot.mass_matrix(Q)
    assert np.shape(M) == (N_STATES, n, n), f"{name}: batched mass_matrix shape {np.shape(M)}"
    qdd = robot.forward_dynamics(Q, QD, TAU)
    g = robot.gravity_torques(Q)
    for i in range(N_STATES):
        assert_close(M[i], ref.mass_matrix(Q[i]), f"{name}: batched mass_matrix row {i}")
        assert_close(qdd[i], ref.aba(Q[i], QD[i], TAU[i]), f"{name}: batched forward_dynamics row {i}")
        assert_close(g[i], ref.gravity(Q[i]), f"{name}: batched gravity_torques row {i}")
