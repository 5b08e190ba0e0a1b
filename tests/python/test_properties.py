"""Property tests of the bindings (hypothesis): for random arguments — hostile ones
included (NaN, infinities, huge values, wrong shapes, wrong dtypes, empty batches) —
every call returns finite numbers or raises ValueError/TypeError (MemoryError for a
simulation too large), never anything else (a panic would be a BaseException).

Example counts (bounded for CI): 150 per robot method test, 60 for simulation and
trajectories, 40 for the robot without joints."""

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

import robodyn  # noqa: E402
from robodyn import control, models, trajectory  # noqa: E402

ROBOTS = {"puma": models.puma560(), "two_link": models.two_link(), "panda": models.panda()}
OK_ERRORS = (ValueError, TypeError)
SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)

hostile = st.one_of(
    st.floats(-3, 3),
    st.sampled_from([0.0, 1e200, -1e200, 1e308, -1e308, np.nan, np.inf, -np.inf, 5e-324]),
)


@st.composite
def arrays_for(draw, n):
    """An array meant to be (n,) or (N, n), sometimes of the wrong shape or dtype."""
    kind = draw(st.sampled_from(["vector", "vector", "batch", "batch", "wrong", "dtype", "list"]))
    if kind == "vector":
        return draw(hnp.arrays(np.float64, (n,), elements=hostile))
    if kind == "batch":
        rows = draw(st.integers(0, 9))
        return draw(hnp.arrays(np.float64, (rows, n), elements=hostile))
    if kind == "wrong":
        shape = draw(st.sampled_from([(n + 1,), (max(n - 1, 0),), (2, n + 1), (2, 3, n), ()]))
        return draw(hnp.arrays(np.float64, shape, elements=hostile))
    if kind == "dtype":
        dtype = draw(st.sampled_from([np.bool_, np.int32, np.float32, np.uint8, np.complex128, "U3", "datetime64[s]"]))
        return np.zeros(n, dtype=dtype)
    return draw(st.lists(hostile, min_size=max(n - 1, 0), max_size=n + 1))


def finite_or_refused(call):
    try:
        out = call()
    except OK_ERRORS:
        return
    for x in out if isinstance(out, tuple) else (out,):
        assert np.all(np.isfinite(np.asarray(x, dtype=float))), "a non-finite result"


@pytest.mark.parametrize("name", sorted(ROBOTS))
@settings(max_examples=150, **SETTINGS)
@given(data=st.data())
def test_robot_methods_return_finite_numbers_or_raise(name, data):
    robot = ROBOTS[name]
    n = robot.n
    q, qd, x = (data.draw(arrays_for(n)) for _ in range(3))
    finite_or_refused(lambda: robot.inverse_dynamics(q, qd, x))
    finite_or_refused(lambda: robot.inverse_dynamics(q, qd, x, friction=True))
    finite_or_refused(lambda: robot.mass_matrix(q))
    finite_or_refused(lambda: robot.coriolis_matrix(q, qd))
    finite_or_refused(lambda: robot.gravity_torques(q))
    finite_or_refused(lambda: robot.bias_torques(q, qd))
    finite_or_refused(lambda: robot.forward_dynamics(q, qd, x))
    finite_or_refused(lambda: robot.forward_dynamics(q, qd, x, method="cholesky"))
    finite_or_refused(lambda: robot.forward_kinematics(q))
    finite_or_refused(lambda: robot.link_poses(q))
    finite_or_refused(lambda: robot.jacobian(q, frame=data.draw(st.sampled_from(["base", "tool"]))))
    finite_or_refused(lambda: robot.com_jacobians(q))
    finite_or_refused(lambda: robot.kinetic_energy(q, qd))
    finite_or_refused(lambda: robot.potential_energy(q))
    finite_or_refused(lambda: robot.friction_torques(qd))
    finite_or_refused(lambda: robot.static_torques(q, data.draw(arrays_for(6))))
    finite_or_refused(lambda: robodyn.lagrangian.equations_of_motion(robot, q, qd))


@settings(max_examples=60, **SETTINGS)
@given(data=st.data())
def test_simulation_trajectories_and_controllers_return_finite_numbers_or_raise(data):
    robot = ROBOTS[data.draw(st.sampled_from(sorted(ROBOTS)))]
    n = robot.n
    q0, qd0 = data.draw(arrays_for(n)), data.draw(arrays_for(n))
    t = data.draw(st.one_of(st.floats(0, 0.05), hostile))
    dt = data.draw(st.one_of(st.sampled_from([1e-2, 5e-3]), hostile))
    method = data.draw(st.sampled_from(["euler", "rk4", "dopri5"]))
    kp = data.draw(st.one_of(st.floats(0, 1e3), hostile))
    torque = data.draw(st.sampled_from(["none", "table", "pd", "ctm", "callable"]))
    try:
        if torque == "table":
            tau = data.draw(arrays_for(n))
        elif torque == "pd":
            tau = control.PDGravity(robot, q0, kp, 1.0)
        elif torque == "ctm":
            tau = control.ComputedTorque(robot, trajectory.quintic(q0, qd0, 0.5), kp, 1.0)
        elif torque == "callable":
            def tau(t, q, qd):
                return -kp * q
        else:
            tau = None
    except OK_ERRORS:
        return
    try:
        res = robot.simulate(q0, qd0, t, dt=dt, torque=tau, method=method,
                             friction=data.draw(st.booleans()), store_every=data.draw(st.integers(1, 3)))
    except OK_ERRORS + (MemoryError,):
        return
    for a in (res.t, res.q, res.qd, res.qdd, res.tau):
        assert np.all(np.isfinite(a))


def test_a_robot_without_joints_handles_empty_batches():
    xml = """<robot name="statue"><link name="base"/><link name="head">
      <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="neck" type="fixed"><parent link="base"/><child link="head"/></joint></robot>"""
    statue = robodyn.Robot.from_urdf_string(xml)
    assert statue.n == 0
    for rows in [0, 1, 5]:
        Z = np.zeros((rows, 0))
        assert statue.inverse_dynamics(Z, Z, Z).shape == (rows, 0)
        assert statue.forward_dynamics(Z, Z, Z).shape == (rows, 0)
        assert statue.mass_matrix(Z).shape == (rows, 0, 0)
        assert statue.gravity_torques(Z).shape == (rows, 0)
        assert statue.forward_kinematics(Z).shape == (rows, 4, 4)
    assert statue.kinetic_energy(np.zeros(0), np.zeros(0)) == 0.0


def test_an_overflow_is_an_error_naming_the_input():
    puma = ROBOTS["puma"]
    q, z = np.full(6, 0.1), np.zeros(6)
    with pytest.raises(ValueError, match=r"^inverse_dynamics: the result overflowed .* qd \(1e\+?200 at index 0\)"):
        puma.inverse_dynamics(q, np.full(6, 1e200), z)
    with pytest.raises(ValueError, match=r"kinetic_energy: .*overflowed.* qd"):
        puma.kinetic_energy(q, np.full(6, 1e200))
    with pytest.raises(ValueError, match=r"forward_dynamics: .*overflowed.* tau"):
        puma.forward_dynamics(q, z, np.array([1e308, -1e308] * 3))
    Q = np.full((3, 6), 0.1)
    QD = np.zeros((3, 6))
    QD[2] = 1e200
    with pytest.raises(ValueError, match=r"^row 2: inverse_dynamics: the result overflowed.* qd"):
        puma.inverse_dynamics(Q, QD, QD * 0)
    with pytest.raises(ValueError, match=r"^row 2: coriolis_matrix: .* qd"):
        puma.coriolis_matrix(Q, QD * 1e100)
    # A batch long enough to run on the worker threads: the row is found where it is written.
    Q, QD = np.full((100, 6), 0.1), np.zeros((100, 6))
    QD[57] = 1e200
    for name, call in [
        ("inverse_dynamics", lambda: puma.inverse_dynamics(Q, QD, QD * 0, friction=True)),
        ("inverse_dynamics_derivatives", lambda: puma.inverse_dynamics_derivatives(Q, QD, QD * 0)),
        ("forward_dynamics_derivatives", lambda: puma.forward_dynamics_derivatives(Q, QD, QD * 0)),
        ("linearize", lambda: puma.linearize(Q, QD, QD * 0)),
        ("regressor", lambda: puma.regressor(Q, QD, QD * 0)),
    ]:
        with pytest.raises(ValueError, match=rf"^row 57: {name}: the result overflowed.* qd \(1e\+?200 at index 0\)"):
            call()
    QD[57] = 0.0
    assert np.isfinite(puma.forward_dynamics_derivatives(Q, QD, QD * 0)[0]).all()


def test_overflows_the_core_reports_keep_their_words_single_and_batched():
    # Two prismatic joints along z: 1.7e308 + 1.7e308 overflows every pose past the first.
    body = dict(joint="prismatic", mass=1.0, inertia=[0.1, 0.1, 0.1])
    slider = robodyn.Robot.from_dh([robodyn.DHLink(**body), robodyn.DHLink(**body)])
    far = np.full(2, 1.7e308)
    cause = r"overflowed to non-finite values; the input of largest magnitude is q \(1.7e\+?308 at index 0\)"
    for name in ("forward_kinematics", "link_poses", "potential_energy"):
        f = getattr(slider, name)
        with pytest.raises(ValueError, match=rf"^{name}: the result {cause}"):
            f(far)
        with pytest.raises(ValueError, match=rf"^row 1: {name}: the result {cause}"):
            f(np.stack([np.zeros(2), far]))
    with pytest.raises(ValueError, match=r"^row 1: kinetic_energy: .*overflowed.* qd \(1e\+?200 at index 0\)"):
        slider.kinetic_energy(np.zeros((2, 2)), np.array([[0.0, 0.0], [1e200, 1e200]]))
    with pytest.raises(ValueError, match=r"^regressor: .*overflowed.* qd \(1e\+?200 at index 0\)"):
        ROBOTS["puma"].regressor(np.zeros(6), np.full(6, 1e200), np.zeros(6))


def test_a_coupling_that_overflows_what_the_full_model_kept_finite_is_an_error():
    # q2 = 1e200·q1: the full model's C at q̇_full = (1e-200, 1) is finite, GᵀCG is not.
    xml = """<robot name="r"><link name="base"/>
      <link name="a"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <link name="b"><inertial><origin xyz="0.4 0 0"/><mass value="2"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
      <joint name="j1" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
      <joint name="j2" type="continuous"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
        <mimic joint="j1" multiplier="1e200"/></joint>
    </robot>"""
    coupled = robodyn.Robot.from_urdf_string(xml, mimic=True)
    with pytest.raises(ValueError, match=r"^coriolis_matrix: the result overflowed"):
        coupled.coriolis_matrix([0.0], [1e-200])
    with pytest.raises(ValueError, match=r"^row 0: coriolis_matrix: the result overflowed"):
        coupled.coriolis_matrix([[0.0]], [[1e-200]])
