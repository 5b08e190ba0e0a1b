"""Pickling, copying and == : every robot (built-in, DH with gravity/base/tool, URDF,
derived), DHLink, trajectories, controllers and simulation results round-trip to objects
that compute bitwise the same results."""

import copy
import multiprocessing as mp
import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest

import robodyn
from robodyn import DHLink, Robot, SimulationResult, control, models, trajectory

URDF = Path(__file__).resolve().parents[1] / "urdf"

ROT_X = np.array([[1.0, 0, 0, 0.1], [0, 0, -1, 0.2], [0, 1, 0, 0.3], [0, 0, 0, 1]])


def dh_robot():
    links = [
        DHLink(a=0.3, alpha=np.pi / 2, d=0.1, mass=2.0, com=(0.1, 0, 0), inertia=(0.1, 0.2, 0.3),
               motor_inertia=1e-4, gear_ratio=50.0, qlim=(-2, 2), name="one", B=0.01, Tc=(0.02, -0.03)),
        DHLink(a=0.25, d=0.0, mass=1.5, com=(0.1, 0.01, 0), inertia=np.diag([0.01, 0.02, 0.03])),
        DHLink(alpha=-np.pi / 2, theta=0.2, offset=0.1, joint="prismatic", mass=0.5, com=(0, 0, 0.05)),
    ]
    return Robot.from_dh(links, convention="modified", gravity=[0.1, -0.2, -9.7], base=ROT_X,
                         tool=np.diag([1.0, -1.0, -1.0, 1.0]), name="custom")


ROBOTS = {
    "puma560": models.puma560,
    "panda": models.panda,
    "stanford": models.stanford,
    "two_link": lambda: models.two_link(m1=2.0, l2=0.7, motor_inertia=(0.1, 0.2)),
    "cart_pendulum": lambda: models.cart_pendulum(2.0, 0.5, 0.8),
    "double_pendulum": models.double_pendulum,
    "dh_gravity_base_tool": dh_robot,
    "urdf_branched_tip": lambda: Robot.from_urdf(URDF / "branched.urdf", tip="left_hand"),
    "urdf_branched_no_tip": lambda: Robot.from_urdf(str(URDF / "branched.urdf")),
    "urdf_string": lambda: Robot.from_urdf_string((URDF / "inertial_rotation.urdf").read_text()),
    "derived": lambda: models.puma560()
    .with_gravity([0.0, 0.0, -1.62])
    .with_base(ROT_X)
    .with_tool(np.diag([1.0, 1.0, 1.0, 1.0]) + np.eye(4, k=3) * 0.1)
    .without_friction(),
    "derived_tool_on_link": lambda: Robot.from_urdf(URDF / "branched.urdf")
    .with_tool(ROT_X, link="right_wheel")
    .with_gravity([0.0, 0.0, -9.0]),
}


def outputs(robot):
    rng = np.random.default_rng(robot.n)
    q, qd, x = (rng.uniform(-1.5, 1.5, (37, robot.n)) for _ in range(3))
    link = robot.link_names[-1]
    out = [
        robot.inverse_dynamics(q, qd, x),
        robot.mass_matrix(q),
        robot.forward_dynamics(q, qd, x),
        robot.gravity_torques(q),
        robot.coriolis_matrix(q, qd),
        robot.forward_kinematics(q, link=link),
        robot.jacobian(q, link=link),
        robot.link_poses(q[0]),
        robot.inverse_dynamics(q[0], qd[0], x[0], friction=True),
        robot.gravity, robot.qlim, robot.effort_limits, robot.armature,
    ]
    try:
        out.append(robot.forward_kinematics(q))
    except ValueError as e:  # a tree without a tool
        out.append(str(e))
    return out, (robot.n, robot.name, robot.joint_names, robot.link_names, repr(robot), robot.total_mass)


def assert_same(a, b):
    (xa, meta_a), (xb, meta_b) = outputs(a), outputs(b)
    assert meta_a == meta_b
    for u, v in zip(xa, xb):
        if isinstance(u, str):
            assert u == v
        else:
            assert u.dtype == v.dtype and u.shape == v.shape and u.tobytes() == v.tobytes()


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_robot_round_trips_bitwise(name):
    robot = ROBOTS[name]()
    for protocol in (2, pickle.HIGHEST_PROTOCOL):
        back = pickle.loads(pickle.dumps(robot, protocol=protocol))
        assert type(back) is Robot and back is not robot
        assert back == robot and hash(back) == hash(robot)
        assert_same(robot, back)
    for clone in (copy.copy(robot), copy.deepcopy(robot), pickle.loads(pickle.dumps(pickle.loads(pickle.dumps(robot))))):
        assert clone == robot
        assert_same(robot, clone)


def test_equality_compares_models():
    assert models.puma560() == models.puma560()
    assert models.puma560() != models.panda()
    assert models.puma560() != models.puma560().with_gravity([0.0, 0.0, -9.7])
    # Made differently, the same model: equal.
    assert models.puma560().with_gravity([0.0, 0.0, -9.81]) == models.puma560()
    assert models.puma560().with_gravity([0, 0, -1.0]).with_gravity([0, 0, -9.81]) == models.puma560()
    rough = Robot.from_dh([DHLink(a=1.0, mass=1.0, B=0.1)])
    assert rough != rough.without_friction()
    assert models.puma560() != "puma560"
    assert len({models.puma560(), models.puma560(), models.panda()}) == 2


def test_dhlink_round_trips():
    link = DHLink(a=0.3, alpha=0.2, d=0.1, theta=0.4, offset=0.05, joint="prismatic", mass=2.0,
                  com=(0.1, 0.2, 0.3), inertia=(0.2, 0.25, 0.3, 0.01, 0.02, 0.03), motor_inertia=1e-4,
                  gear_ratio=-30.0, qlim=(-1.0, 2.0), name="slider", B=0.1, Tc=(0.2, -0.1))
    names = ["a", "alpha", "d", "theta", "offset", "joint", "mass", "com", "motor_inertia",
             "gear_ratio", "qlim", "name", "B", "Tc"]
    for back in (pickle.loads(pickle.dumps(link)), copy.copy(link), copy.deepcopy(link)):
        assert type(back) is DHLink
        for n in names:
            assert getattr(back, n) == getattr(link, n), n
        assert back.inertia.tobytes() == link.inertia.tobytes()
    r1 = Robot.from_dh([link, DHLink(a=1.0, mass=1.0)])
    r2 = Robot.from_dh(pickle.loads(pickle.dumps([link, DHLink(a=1.0, mass=1.0)])))
    assert r1 == r2


TRAJECTORIES = {
    "quintic": lambda: trajectory.quintic([0, 0.1, 0.2], [1.0, -1.0, 0.5], 1.7),
    "trapezoidal": lambda: trajectory.trapezoidal([0, 0.1, 0.2], [1.0, -1.0, 0.5], 2.0, blend=0.3),
    "via_points": lambda: trajectory.via_points([[0, 0, 0], [0.5, -0.2, 1.0], [1.0, 0.3, 0.0]], [0, 0.8, 2.1]),
}


@pytest.mark.parametrize("name", sorted(TRAJECTORIES))
def test_trajectories_round_trip(name):
    traj = TRAJECTORIES[name]()
    t = np.linspace(-0.5, 2.5, 101)
    for back in (pickle.loads(pickle.dumps(traj)), copy.copy(traj), copy.deepcopy(traj)):
        assert type(back) is type(traj)
        assert (back.n, back.duration, repr(back)) == (traj.n, traj.duration, repr(traj))
        for a, b in zip(traj.sample(t), back.sample(t)):
            assert a.tobytes() == b.tobytes()


def controllers():
    puma = models.puma560()
    traj = trajectory.quintic(models.PUMA560_QZ, models.PUMA560_QN, 0.5)
    return {
        "computed_torque": control.ComputedTorque(puma.with_gravity([0, 0, -9.7]), traj, kp=[100.0] * 6, kd=20.0),
        "pd_gravity": control.PDGravity(puma, models.PUMA560_QN, kp=50.0, kd=[5, 6, 7, 8, 9, 10]),
    }


@pytest.mark.parametrize("name", ["computed_torque", "pd_gravity"])
def test_controllers_and_simulation_results_round_trip(name):
    ctrl = controllers()[name]
    puma = models.puma560()
    q, qd = np.array([0.1, 0.2, -0.3, 0.4, 0.5, -0.6]), np.array([0.3, -0.2, 0.1, 0.0, 0.5, 1.0])
    res = puma.simulate(models.PUMA560_QZ, np.zeros(6), 0.5, dt=1e-3, torque=ctrl, method="rk4")
    for back in (pickle.loads(pickle.dumps(ctrl)), copy.copy(ctrl), copy.deepcopy(ctrl)):
        assert type(back) is type(ctrl)
        assert back.torque(0.3, q, qd).tobytes() == ctrl.torque(0.3, q, qd).tobytes()
        again = puma.simulate(models.PUMA560_QZ, np.zeros(6), 0.5, dt=1e-3, torque=back, method="rk4")
        assert again.q.tobytes() == res.q.tobytes() and again.tau.tobytes() == res.tau.tobytes()
    for back in (pickle.loads(pickle.dumps(res)), copy.copy(res), copy.deepcopy(res)):
        assert type(back) is SimulationResult
        assert back.steps == res.steps and repr(back) == repr(res)
        for attr in ("t", "q", "qd", "qdd", "tau"):
            assert getattr(back, attr).tobytes() == getattr(res, attr).tobytes()
            assert getattr(back, attr).shape == getattr(res, attr).shape


class _Newer:
    """Stands for an object pickled by a later robodyn, in a newer pickle format."""

    def __init__(self, obj, bump):
        self.fn, (self.kind, fmt, self.data, *_) = obj.__reduce__()
        self.fmt = fmt + bump

    def __reduce__(self):
        return self.fn, (self.kind, self.fmt, self.data)


@pytest.mark.parametrize("make", [models.puma560, lambda: DHLink(a=1.0), TRAJECTORIES["quintic"]])
def test_a_newer_pickle_format_raises_naming_the_version(make):
    obj = make()
    fn, (kind, fmt, data, *_) = obj.__reduce__()
    assert fmt == 1 and isinstance(data, bytes)
    blob = pickle.dumps(_Newer(obj, 1))
    with pytest.raises(ValueError, match=rf"{kind}: pickled in format {fmt + 1}, but robodyn .* reads pickle formats 1 to {fmt}"):
        pickle.loads(blob)


def test_a_newer_robot_format_inside_the_data_raises_naming_it():
    fn, (kind, fmt, data, *_) = models.puma560().__reduce__()
    # The robot's own serialised form starts with its format number (1): make it 7.
    assert data[0] == 1
    with pytest.raises(ValueError, match="robot: serialised in format 7, but robodyn .* reads formats 1 to 1"):
        fn(kind, fmt, bytes([7]) + data[1:])


def test_garbage_and_unknown_kinds_raise():
    fn, (kind, fmt, data, *_) = models.puma560().__reduce__()
    with pytest.raises(ValueError, match="Robot: the pickled data is not a valid Robot"):
        fn(kind, fmt, data[: len(data) // 2])
    with pytest.raises(ValueError, match="kind: expected one of Robot") as info:
        fn("Spaceship", fmt, data)
    for kind in ("CartesianTrajectory", "ComputedTorque", "PDGravity", "OperationalSpace", "SimulationResult"):
        assert kind in str(info.value), kind


def test_every_controller_class_pickles_under_its_name_and_checks_the_data():
    panda = models.panda()
    q = np.array([0.1, -0.3, 0.2, -2.0, 0.1, 1.8, 0.7])
    start = panda.forward_kinematics(q)
    end = start.copy()
    end[0, 3] += 0.1
    ctrls = list(controllers().values()) + [
        control.OperationalSpace(panda, trajectory.CartesianTrajectory(start, end, 1.0), kp=400.0, kd=40.0)]
    for ctrl in ctrls:
        fn, (kind, fmt, data) = ctrl.__reduce__()
        assert kind == type(ctrl).__name__
        back = fn(kind, fmt, data)
        assert type(back) is type(ctrl)
        x = q if kind == "OperationalSpace" else q[:6]
        assert back.torque(0.2, x, 0 * x).tobytes() == ctrl.torque(0.2, x, 0 * x).tobytes()
        with pytest.raises(ValueError, match=f"{kind}: the pickled data is not a valid {kind}"):
            fn(kind, fmt, data[: len(data) // 2])
        assert type(ctrl).torque.__doc__ == "τ(t, q, q̇)."


def _work(robot):
    q = np.linspace(-1, 1, 40 * robot.n).reshape(40, robot.n)
    return robot.inverse_dynamics(q, q, q)


def test_robots_travel_to_spawned_processes():
    robots = [models.panda(), dh_robot(), Robot.from_urdf(URDF / "branched.urdf", tip="left_hand")]
    with mp.get_context("spawn").Pool(2) as pool:
        got = pool.map_async(_work, robots).get(timeout=120)
    for robot, tau in zip(robots, got):
        assert tau.tobytes() == _work(robot).tobytes()


def test_equal_dhlinks_compare_and_hash_alike():
    assert DHLink(a=0.3) == DHLink(a=0.3)
    assert DHLink(a=0.3) != DHLink(a=0.31)
    assert DHLink(a=0.3, name="x") != DHLink(a=0.3, name="y")
    assert DHLink(a=0.3, qlim=(-1, 1)) != DHLink(a=0.3)
    assert DHLink(a=0.3) != "DHLink(a=0.3)"
    assert DHLink(d=-0.0) == DHLink(d=0.0) and hash(DHLink(d=-0.0)) == hash(DHLink(d=0.0))
    assert hash(DHLink(a=0.3, mass=2.0)) == hash(DHLink(a=0.3, mass=2.0))
    assert len({DHLink(a=0.3), DHLink(a=0.3), DHLink(a=0.4)}) == 2
    link = DHLink(a=0.3, inertia=(0.2, 0.25, 0.3), B=0.1, Tc=(0.2, -0.1))
    assert pickle.loads(pickle.dumps(link)) == link and copy.deepcopy(link) == link


BAD_BODY = [DHLink(a=1.0, mass=1.0, inertia=(1.0, 0.1, 0.1), name="bad")]


def test_unpickling_warns_of_inconsistent_inertias_as_loading_did():
    with pytest.warns(robodyn.PhysicalConsistencyWarning, match='link "bad"'):
        robot = Robot.from_dh(BAD_BODY)
    data = pickle.dumps(robot.with_gravity([0.0, 0.0, -1.0]))
    with pytest.warns(robodyn.PhysicalConsistencyWarning, match='link "bad"'):
        back = pickle.loads(data)
    assert back == robot.with_gravity([0.0, 0.0, -1.0])
    # Corke's Puma 560 (a built-in model, with its published tensors) loads quietly, and so
    # does its copy, and what is derived from it.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        puma = models.puma560()
        assert puma.check_physical()
        assert pickle.loads(pickle.dumps(puma)) == puma
        assert copy.deepcopy(puma.with_gravity([0.0, 0.0, -1.0])) == puma.with_gravity([0.0, 0.0, -1.0])
