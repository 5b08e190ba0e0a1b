"""robodyn.symbolic: closed-form equations of motion against the course chapter's results
and against the numeric algorithms."""

import numpy as np
import pytest

sympy = pytest.importorskip("sympy")

from robodyn import Robot, models, symbolic  # noqa: E402
from robodyn.symbolic import DHLink, equations_of_motion  # noqa: E402

m1, m2, l, g = sympy.symbols("m1 m2 l g", positive=True)
I1, I2 = sympy.symbols("I_act1 I_act2", nonnegative=True)


def two_link_links():
    """The chapter's 2-DOF arm: uniform thin rods of length l, I = m l²/12 about the centre."""

    def rod(m, ia):
        return DHLink(a=l, mass=m, com=(-l / 2, 0, 0), inertia=(0, m * l**2 / 12, m * l**2 / 12), motor_inertia=ia)

    return [rod(m1, I1), rod(m2, I2)]


def chapter_two_link_tau(q, qd, qdd):
    """τ₁, τ₂ of the two-link arm with actuator inertia, as written in "Robotics, Chapter 4:
    Dynamic Analysis and Forces" (gravity along −y, θ₁ from the x axis, θ₂ relative)."""
    (q1, q2), (qd1, qd2), (qdd1, qdd2) = q, qd, qdd
    C1, C2, S2, C12 = sympy.cos(q1), sympy.cos(q2), sympy.sin(q2), sympy.cos(q1 + q2)
    tau1 = (
        (m1 * l**2 / 3 + 4 * m2 * l**2 / 3 + m2 * C2 * l**2) * qdd1
        + (m2 * l**2 / 3 + m2 * l**2 * C2 / 2) * qdd2
        - m2 * S2 * l**2 * qd1 * qd2
        - m2 * S2 * l**2 * qd2**2 / 2
        + m1 * g * l * C1 / 2
        + m2 * g * l * C1
        + m2 * g * l * C12 / 2
        + I1 * qdd1
    )
    tau2 = (
        (m2 * l**2 / 3 + m2 * l**2 * C2 / 2) * qdd1
        + m2 * l**2 * qdd2 / 3
        + m2 * S2 * l**2 * qd1**2 / 2
        + m2 * g * l * C12 / 2
        + I2 * qdd2
    )
    return sympy.Matrix([tau1, tau2])


@pytest.fixture(scope="module", params=["lagrange", "newton-euler"])
def two_link_eom(request):
    return equations_of_motion(two_link_links(), request.param, gravity=(0, -g, 0))


def test_two_link_tau_equals_the_chapters_closed_form(two_link_eom):
    eom = two_link_eom
    difference = eom.tau() - chapter_two_link_tau(eom.q, eom.qd, eom.qdd)
    assert [sympy.simplify(d) for d in difference] == [0, 0]


def test_two_link_terms_by_name(two_link_eom):
    eom = two_link_eom
    assert sympy.simplify(eom.H[0, 0] - (m1 * l**2 / 3 + 4 * m2 * l**2 / 3 + m2 * l**2 * sympy.cos(eom.q[1]) + I1)) == 0
    assert sympy.simplify(eom.D(1) - m2 * g * l * sympy.cos(eom.q[0] + eom.q[1]) / 2) == 0
    assert sympy.simplify(eom.D(0, 1, 1) + m2 * l**2 * sympy.sin(eom.q[1]) / 2) == 0
    for i in range(2):
        assert sympy.simplify(eom.D(i) - eom.G[i]) == 0
        for k in range(2):
            assert sympy.simplify(eom.D(i, k) - eom.H[i, k]) == 0
            for m in range(2):
                # Dᵢₖₘ of Uicker–Paul is the Christoffel symbol of the first kind.
                assert sympy.simplify(eom.D(i, k, m) - eom.christoffel(i, k, m)) == 0
    with pytest.raises(ValueError, match="i: expected a joint index in 0..1, got 2"):
        eom.D(2)


def test_two_link_h_dot_minus_2c_is_skew(two_link_eom):
    eom = two_link_eom
    hdot = sympy.Matrix(2, 2, lambda i, j: sum(eom.H[i, j].diff(eom.q[k]) * eom.qd[k] for k in range(2)))
    n = (hdot - 2 * eom.C).applyfunc(sympy.simplify)
    assert (n + n.T).applyfunc(sympy.simplify) == sympy.zeros(2, 2)


def test_two_link_latex(two_link_eom):
    text = two_link_eom.latex()
    assert text.startswith("\\begin{aligned}") and "\\tau_{2} &=" in text
    assert "\\ddot{q}_{1}" in text and "\\dot{q}_{2}" in text and "I_{act1}" in text
    assert "\\cos{\\left(q_{2} \\right)}" in two_link_eom.latex(two_link_eom.H[0, 1])


def test_two_link_robot_gives_the_closed_form_with_its_numbers():
    robot = models.two_link(m1=2.0, m2=1.5, l1=0.5, l2=0.5, motor_inertia=(0.25, 0.125))
    eom = equations_of_motion(robot)
    values = {m1: 2, m2: sympy.Rational(3, 2), l: sympy.Rational(1, 2), g: sympy.Rational(981, 100), I1: sympy.Rational(1, 4), I2: sympy.Rational(1, 8)}
    expected = chapter_two_link_tau(eom.q, eom.qd, eom.qdd).subs(values)
    assert [sympy.simplify(d) for d in eom.tau() - expected] == [0, 0]


def cart_pendulum_links(M, m, length, gravity_value):
    """Ex. 4.2 as a DH chain: the cart slides along z₀ (horizontal), the pendulum swings in the
    x₀z₀ plane about z₁ = −y₀ with gravity along +x₀ (q₂ = 0 hanging down)."""
    return [
        DHLink(joint="prismatic", alpha=sympy.pi / 2, mass=M),
        DHLink(a=length, mass=m),
    ], (gravity_value, 0, 0)


def test_cart_pendulum_closed_form():
    M, m, L = sympy.symbols("M m L", positive=True)
    links, gravity = cart_pendulum_links(M, m, L, g)
    eom = equations_of_motion(links, gravity=gravity)
    (x, th), (xd, thd), (xdd, thdd) = eom.q, eom.qd, eom.qdd
    expected = sympy.Matrix([
        (M + m) * xdd + m * L * sympy.cos(th) * thdd - m * L * sympy.sin(th) * thd**2,
        m * L * sympy.cos(th) * xdd + m * L**2 * thdd + m * g * L * sympy.sin(th),
    ])
    assert [sympy.simplify(d) for d in eom.tau() - expected] == [0, 0]


def test_cart_pendulum_lambdified_equals_the_numeric_model():
    links, gravity = cart_pendulum_links(2.0, 0.5, 0.8, 9.81)
    num = equations_of_motion(links, gravity=gravity).lambdify()
    robot = models.cart_pendulum(cart_mass=2.0, mass=0.5, length=0.8)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, qd = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2)
        np.testing.assert_allclose(num.H(q), robot.mass_matrix(q), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(num.C(q, qd) @ qd, robot.coriolis_matrix(q, qd) @ qd, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(num.G(q), robot.gravity_torques(q), rtol=1e-12, atol=1e-12)


def double_pendulum_links(a1, a2, b1, b2):
    """Ex. 4.3: θ₁ from the downward vertical (offset −π/2 from x₀), point masses at the ends."""
    return [DHLink(a=a1, offset=-sympy.pi / 2, mass=b1), DHLink(a=a2, mass=b2)]


def test_double_pendulum_closed_form_and_numeric_model():
    L1, L2 = sympy.symbols("L1 L2", positive=True)
    eom = equations_of_motion(double_pendulum_links(L1, L2, m1, m2), "newton-euler", gravity=(0, -g, 0))
    (q1, q2), (qd1, qd2), (qdd1, qdd2) = eom.q, eom.qd, eom.qdd
    c2, s2 = sympy.cos(q2), sympy.sin(q2)
    expected = sympy.Matrix([
        ((m1 + m2) * L1**2 + m2 * L2**2 + 2 * m2 * L1 * L2 * c2) * qdd1
        + (m2 * L2**2 + m2 * L1 * L2 * c2) * qdd2
        - m2 * L1 * L2 * s2 * (2 * qd1 * qd2 + qd2**2)
        + (m1 + m2) * g * L1 * sympy.sin(q1)
        + m2 * g * L2 * sympy.sin(q1 + q2),
        (m2 * L2**2 + m2 * L1 * L2 * c2) * qdd1
        + m2 * L2**2 * qdd2
        + m2 * L1 * L2 * s2 * qd1**2
        + m2 * g * L2 * sympy.sin(q1 + q2),
    ])
    assert [sympy.simplify(d) for d in eom.tau() - expected] == [0, 0]
    values = {L1: sympy.Rational(7, 10), L2: sympy.Rational(1, 2), m1: 1, m2: sympy.Rational(3, 2), g: sympy.Rational(981, 100)}
    num = eom.lambdify(values)
    robot = models.double_pendulum(m1=1.0, m2=1.5, l1=0.7, l2=0.5)
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, qd, qdd = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        np.testing.assert_allclose(num.tau(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("method", ["lagrange", "newton-euler"])
@pytest.mark.filterwarnings("ignore::robodyn.PhysicalConsistencyWarning")  # Corke's tensors
def test_puma_first_three_links_lambdified_equal_the_numeric_algorithms(method):
    puma = models.puma560()
    convention, puma_links = puma.dh_convention, puma.dh_table()
    robot = Robot.from_dh(puma_links[:3], convention=convention)
    eom = equations_of_motion(robot, method, simplify=False)
    num = eom.lambdify()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, qd = rng.uniform(-2, 2, 3), rng.uniform(-1, 1, 3)
        np.testing.assert_allclose(num.H(q), robot.mass_matrix(q), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(num.C(q, qd), robot.coriolis_matrix(q, qd), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(num.G(q), robot.gravity_torques(q), rtol=1e-10, atol=1e-10)
        qdd = rng.uniform(-1, 1, 3)
        np.testing.assert_allclose(num.tau(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd), rtol=1e-10, atol=1e-10)


def test_modified_dh_and_base_follow_the_robot():
    links = [
        DHLink(a=0.0, alpha=0.0, mass=1.0, com=(0.1, 0.0, 0.2), inertia=(0.01, 0.02, 0.03)),
        DHLink(joint="prismatic", a=0.1, alpha=np.pi / 2, mass=0.5, com=(0.0, 0.0, -0.1), inertia=(0.01, 0.01, 0.005)),
    ]
    from robodyn import DHLink as NumericDHLink

    numeric = [
        NumericDHLink(a=0.0, alpha=0.0, mass=1.0, com=(0.1, 0.0, 0.2), inertia=(0.01, 0.02, 0.03)),
        NumericDHLink(joint="prismatic", a=0.1, alpha=np.pi / 2, mass=0.5, com=(0.0, 0.0, -0.1), inertia=(0.01, 0.01, 0.005)),
    ]
    c, s = np.cos(0.3), np.sin(0.3)
    base = np.array([[1, 0, 0, 0.2], [0, c, -s, 0], [0, s, c, 0.1], [0, 0, 0, 1]])
    robot = Robot.from_dh(numeric, convention="modified", base=base)
    from_links = equations_of_motion(links, convention="modified", base=base, simplify=False).lambdify()
    from_robot = equations_of_motion(robot, "newton-euler", simplify=False).lambdify()
    q, qd = np.array([0.3, 0.2]), np.array([0.5, -0.4])
    for num in (from_links, from_robot):
        np.testing.assert_allclose(num.H(q), robot.mass_matrix(q), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(num.C(q, qd) @ qd, robot.coriolis_matrix(q, qd) @ qd, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(num.G(q), robot.gravity_torques(q), rtol=1e-10, atol=1e-12)


def test_numbers_become_exact():
    assert symbolic.exact(0.4318) == sympy.Rational(2159, 5000)
    assert symbolic.exact(np.pi / 2, angle=True) == sympy.pi / 2
    assert symbolic.exact(-np.pi, angle=True) == -sympy.pi
    assert symbolic.exact(0.3, angle=True) == sympy.Rational(3, 10)
    assert symbolic.exact(2 * 0.25 / 12) == sympy.Rational(1, 24)
    assert symbolic.exact(0.1 + 0.2) == sympy.Rational("0.30000000000000004")
    link = DHLink(a=0.25, alpha=np.pi / 2, mass=2)
    assert link.a == sympy.Rational(1, 4) and link.alpha == sympy.pi / 2 and link.mass == 2


def test_bad_input_is_refused_with_clear_errors():
    with pytest.raises(ValueError, match='method: expected "lagrange" or "newton-euler", got \'rnea\''):
        equations_of_motion(two_link_links(), "rnea")
    with pytest.raises(ValueError, match="not built from a DH table"):
        equations_of_motion(models.cart_pendulum())
    with pytest.raises(ValueError, match='joint: expected "revolute" or "prismatic", got \'ball\''):
        DHLink(joint="ball")
    with pytest.raises(ValueError, match="inertia: expected a symmetric tensor"):
        DHLink(inertia=[[1, 2, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match="com: expected 3 values, got 2"):
        DHLink(com=(0, 1))
    with pytest.raises(ValueError, match="expected a finite number, got nan"):
        DHLink(a=float("nan"))
    with pytest.raises(TypeError, match=r"robot_or_links\[1\]: expected a robodyn.symbolic.DHLink, got str"):
        equations_of_motion([DHLink(a=1), "link"])
    eom = equations_of_motion(two_link_links(), gravity=(0, -g, 0), simplify=False)
    with pytest.raises(ValueError, match=r"subs: expected values for every symbol besides q and qd, got none for \['I_act1', 'I_act2', 'g', 'l'"):
        eom.lambdify({m1: 1, m2: 1})
    num = eom.lambdify({m1: 1, m2: 1, l: 1, g: 9.81, I1: 0, I2: 0})
    with pytest.raises(ValueError, match=r"q: expected shape \(2,\) or \(N, 2\), got \(3,\)"):
        num.H([0, 0, 0])


def test_module_docstring_example_runs():
    import doctest

    result = doctest.testmod(symbolic, verbose=False)
    assert result.attempted >= 4 and result.failed == 0


def test_a_robot_whose_model_differs_from_its_table_is_refused():
    robot = models.two_link(m1=1.0, m2=1.0)
    heavier = equations_of_motion([DHLink(a=1, mass=2, com=(-0.5, 0, 0)), DHLink(a=1, mass=1, com=(-0.5, 0, 0))], gravity=(0, -9.81, 0))
    with pytest.raises(ValueError, match="inertial or drive parameters differ from the table"):
        symbolic._check_against(heavier, robot)
    symbolic._check_against(equations_of_motion(robot), robot)  # its own table passes


def test_lambdified_functions_take_batches():
    robot = models.two_link(m1=1.0, m2=2.0)
    num = equations_of_motion(robot).lambdify()
    rng = np.random.default_rng(5)
    Q, QD, QDD = rng.uniform(-1, 1, (3, 4, 2))
    assert num.H(Q).shape == (4, 2, 2) and num.C(Q, QD).shape == (4, 2, 2) and num.G(Q).shape == (4, 2)
    np.testing.assert_allclose(num.tau(Q, QD, QDD), robot.inverse_dynamics(Q, QD, QDD), rtol=1e-12, atol=1e-12)
    for k in range(4):
        np.testing.assert_array_equal(num.H(Q)[k], num.H(Q[k]))
    with pytest.raises(ValueError, match=r"qd: expected 4 rows like the first argument, got 3"):
        num.C(Q, QD[:3])
    with pytest.raises(ValueError, match=r"qd: expected shape \(N, n\) like the first argument, got \(2,\)"):
        num.C(Q, QD[0])
    with pytest.raises(ValueError, match="q: expected finite numbers, got nan"):
        num.G([np.nan, 0.0])
