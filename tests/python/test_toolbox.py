# Agreement with the Robotics Toolbox for Python (Corke & Haviland) on its DH models.
#
# Install the Toolbox (CPython 3.11, numpy 2 works; 35-50 s in a fresh venv, no pin of numpy needed):
#     pip install "roboticstoolbox-python==1.5.0"
# It brings numpy, scipy, matplotlib and spatialmath-python; verified with
# roboticstoolbox-python 1.5.0, spatialmath-python 1.1.19, numpy 2.4.6, scipy 1.17.1.
# Without it the whole module is skipped.
#
# Toolbox conventions the comparisons rely on (each checked in test_toolbox_conventions):
# - Its DH robots include the reflected motor inertia G²·Jm in rne() and inertia(), as robodyn does.
# - Its rne() adds joint friction. robot.nofriction() removes only Coulomb friction by default
#   (viscous=False!), so every comparison uses robot.nofriction(coulomb=True, viscous=True).
#   inertia(), coriolis() and gravload() carry no friction.
# - Its default gravity is (0, 0, -9.81), as ours; gravload(q) = rne(q, 0, 0) is the torque that
#   holds the arm still.
# - jacob0() rows are [v; ω] at the tool point (tool transform included), base frame, as ours.
# - coriolis() is the Christoffel-symbol matrix (Ḣ − 2C skew), as ours.
# - rne(fext=W) takes W = [f; m] exerted by the end effector on its environment (τ = +JᵀW), but
#   expressed in the last DH frame and about its origin, ignoring the tool transform.
# - Puma560 and Stanford have identity base and tool. Panda has tool Tz(0.103)·Rz(-π/4) and puts
#   the 0.107 m flange into its last DH row; robodyn's Panda keeps Franka's frame 7 and puts the
#   flange into its tool instead (src/models/dh_data.rs), which gives the same pose, Jacobian and
#   dynamics.

import math
import re
from pathlib import Path

import pytest

rtb = pytest.importorskip("roboticstoolbox")

import numpy as np  # noqa: E402  (after the skip: numpy comes with the Toolbox)

N_SAMPLES = 20
DH_DATA = Path(__file__).resolve().parents[2] / "src" / "models" / "dh_data.rs"

# robot name -> (robodyn factory name, Toolbox class name, DH-data constant)
ROBOTS = {
    "puma560": ("puma560", "Puma560", "PUMA560"),
    "stanford": ("stanford", "Stanford", "STANFORD"),
    "panda": ("panda", "Panda", "PANDA"),
}


# ---------------------------------------------------------------------------------------------
# helpers


def assert_close(actual, expected, rtol=1e-9, atol=None, what=""):
    """Element-wise |a - b| <= atol + rtol·|b|, with atol = 1e-9·scale by default, where scale is
    the largest magnitude in `expected` (at least 1), so near-zero entries are judged against
    the size of the quantity rather than against themselves."""
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    if atol is None:
        scale = max(1.0, float(np.max(np.abs(expected)))) if expected.size else 1.0
        atol = 1e-9 * scale
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=atol, err_msg=what)


def toolbox_robot(name):
    """The Toolbox's model with all friction removed (Coulomb and viscous)."""
    robot = getattr(rtb.models.DH, ROBOTS[name][1])()
    return robot.nofriction(coulomb=True, viscous=True)


def samples(tb, seed, n=N_SAMPLES):
    """Seeded random states: q within the joint limits, qd in ±2, qdd in ±5."""
    rng = np.random.default_rng(seed)
    lo, hi = tb.qlim
    q = rng.uniform(lo, hi, size=(n, tb.n))
    qd = rng.uniform(-2.0, 2.0, size=(n, tb.n))
    qdd = rng.uniform(-5.0, 5.0, size=(n, tb.n))
    return q, qd, qdd


@pytest.fixture(scope="module")
def robodyn():
    return pytest.importorskip("robodyn")


@pytest.fixture(params=list(ROBOTS), scope="module")
def pair(request, robodyn):
    """(name, robodyn robot, frictionless Toolbox robot)."""
    name = request.param
    ours = getattr(robodyn.models, ROBOTS[name][0])()
    return name, ours, toolbox_robot(name)


# ---------------------------------------------------------------------------------------------
# the built-in parameter tables (src/models/dh_data.rs) against the Toolbox's model files


_RUST_NAMES = {
    "PI": math.pi,
    "FRAC_PI_2": math.pi / 2,
    "FRAC_PI_4": math.pi / 4,
    "DEG": math.pi / 180.0,
    "INCH": 0.0254,
}


def _rust_value(expr):
    """Evaluate a constant expression from dh_data.rs: number literals, the names above,
    + - * / and brackets; `[x; n]` arrays and `[a, b, ...]` lists."""
    expr = expr.strip()
    m = re.fullmatch(r"\[(.*);\s*(\d+)\]", expr, re.S)
    if m:
        return [_rust_value(m.group(1))] * int(m.group(2))
    if expr.startswith("["):
        return [_rust_value(x) for x in expr[1:-1].split(",") if x.strip()]
    for word in re.findall(r"[A-Za-z_]\w*", expr):
        if word not in _RUST_NAMES and not re.fullmatch(r"e\d*", word):
            raise ValueError(f"unexpected name {word!r} in {expr!r}")
    if not re.fullmatch(r"[\w\s.+\-*/()]+", expr):
        raise ValueError(f"unexpected expression {expr!r}")
    return float(eval(expr, {"__builtins__": {}}, dict(_RUST_NAMES)))


def _rust_source():
    if not DH_DATA.exists():
        pytest.skip(f"{DH_DATA} not found")
    text = DH_DATA.read_text()
    return re.sub(r"//[^\n]*", "", text)  # drop comments


def rust_rows(const):
    body = re.search(rf"const {const}: \[DhRow; \d+\] = \[(.*?)\];", _rust_source(), re.S)
    assert body, f"{const} not found in {DH_DATA}"
    rows = []
    for row in re.findall(r"DhRow\s*\{(.*?)\}", body.group(1), re.S):
        fields = re.findall(r"(\w+):\s*(\[[^\]]*\]|[^,]+)", row)
        rows.append({k: _rust_value(v) for k, v in fields})
    return rows


def rust_const(const):
    m = re.search(rf"const {const}: [^=]+=\s*(.*?);\n", _rust_source(), re.S)
    assert m, f"{const} not found in {DH_DATA}"
    return _rust_value(m.group(1))


@pytest.mark.parametrize("name", list(ROBOTS))
def test_dh_data_matches_toolbox(name):
    tb = getattr(rtb.models.DH, ROBOTS[name][1])()  # with friction: check b and Tc too
    rows = rust_rows(ROBOTS[name][2])
    assert len(rows) == tb.n
    assert bool(tb.mdh) == (name == "panda")
    for j, (row, link) in enumerate(zip(rows, tb.links)):
        I = link.I
        d, com = link.d, np.array(link.r, dtype=float)
        if name == "panda" and j == tb.n - 1:
            # the Toolbox folds the flange into d7 and shifts link 7's COM by the same amount
            flange = rust_const("PANDA_FLANGE_D")
            d -= flange
            com[2] += flange
        expect = {
            "a": link.a, "alpha": link.alpha, "d": d, "theta": link.theta, "offset": link.offset,
            "sigma": 1 if link.isprismatic else 0, "mass": link.m, "com": com,
            "inertia": [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[1, 2], I[0, 2]],
            "jm": link.Jm, "gear": link.G, "b": link.B, "tc": link.Tc, "qlim": link.qlim,
        }
        assert set(row) == set(expect), f"{name} row {j}: fields {sorted(row)}"
        for key, value in expect.items():
            assert_close(row[key], value, rtol=1e-14, atol=1e-15, what=f"{name} row {j} {key}")

    configs = {
        "puma560": {"QZ": "qz", "QR": "qr", "QN": "qn", "QS": "qs"},
        "stanford": {"QZ": "qz"},
        "panda": {"QZ": "qz", "QR": "qr"},
    }[name]
    for suffix, attr in configs.items():
        assert_close(rust_const(f"{ROBOTS[name][2]}_{suffix}"), getattr(tb, attr), rtol=1e-15,
                     atol=1e-15, what=f"{name}.{attr}")

    # base and tool transforms of the Toolbox models, as documented in dh_data.rs
    assert_close(tb.base.A, np.eye(4), what=f"{name} base")
    if name == "panda":
        c, s = math.cos(rust_const("PANDA_HAND_ROTZ")), math.sin(rust_const("PANDA_HAND_ROTZ"))
        tool = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, rust_const("PANDA_HAND_D")],
                         [0, 0, 0, 1]])
        assert_close(tb.tool.A, tool, what="panda tool")
    else:
        assert_close(tb.tool.A, np.eye(4), what=f"{name} tool")


# ---------------------------------------------------------------------------------------------
# the Toolbox conventions listed at the top (guards against a Toolbox release changing them)


@pytest.mark.parametrize("name", list(ROBOTS))
def test_toolbox_conventions(name):
    full = getattr(rtb.models.DH, ROBOTS[name][1])()
    tb = toolbox_robot(name)
    q, qd, qdd = samples(tb, seed=99, n=3)
    zero = np.zeros(tb.n)
    assert_close(tb.gravity, [0.0, 0.0, -9.81], what="default gravity")
    for k in range(3):
        # gravload is the holding torque, rne with zero velocity and acceleration
        assert_close(tb.gravload(q[k]), tb.rne(q[k], zero, zero), what="gravload")
        # the reflected motor inertia G²·Jm sits on the diagonal of inertia()
        nojm = toolbox_robot(name)
        for link in nojm.links:
            link.Jm = 0.0
        reflected = np.array([link.G**2 * link.Jm for link in tb.links])
        assert_close(tb.inertia(q[k]) - nojm.inertia(q[k]), np.diag(reflected), what="G²Jm")
        # jacob0 rows [v; ω]: v by central differences of the tool position
        h = 1e-6
        v = np.column_stack([
            (tb.fkine(q[k] + h * e).t - tb.fkine(q[k] - h * e).t) / (2 * h) for e in np.eye(tb.n)
        ])
        assert_close(tb.jacob0(q[k])[:3], v, rtol=1e-6, atol=1e-6, what="jacob0 [v; ω]")
        # Christoffel form: Ḣ - 2C is skew-symmetric
        Hdot = (tb.inertia(q[k] + h * qd[k]) - tb.inertia(q[k] - h * qd[k])) / (2 * h)
        S = Hdot - 2 * tb.coriolis(q[k], qd[k])
        assert_close(S + S.T, np.zeros_like(S), rtol=0, atol=1e-6 * max(1, np.abs(Hdot).max()),
                     what="coriolis Christoffel")
        # rne(q, qd, qdd) = H q̈ + C q̇ + G
        tau = tb.inertia(q[k]) @ qdd[k] + tb.coriolis(q[k], qd[k]) @ qd[k] + tb.gravload(q[k])
        assert_close(tb.rne(q[k], qd[k], qdd[k]), tau, what="rne = Hq̈ + Cq̇ + G")
    if any(np.any(link.B) for link in full.links):
        # nofriction() keeps viscous friction unless told otherwise
        assert not np.allclose(full.nofriction().rne(q[0], qd[0], qdd[0]),
                               tb.rne(q[0], qd[0], qdd[0]))


# ---------------------------------------------------------------------------------------------
# robodyn against the Toolbox


def test_same_robot(pair):
    name, ours, tb = pair
    assert ours.n == tb.n
    assert_close(ours.gravity, [0.0, 0.0, -9.81], what="gravity")


def test_forward_kinematics(pair):
    name, ours, tb = pair
    q, _, _ = samples(tb, seed=1)
    for k in range(len(q)):
        assert_close(ours.forward_kinematics(q[k]), tb.fkine(q[k]).A, what=f"{name} fkine {k}")


def test_jacobian(pair):
    name, ours, tb = pair
    q, _, _ = samples(tb, seed=2)
    for k in range(len(q)):
        assert_close(ours.jacobian(q[k]), tb.jacob0(q[k]), what=f"{name} jacob0 {k}")
        assert_close(ours.jacobian(q[k], frame="tool"), tb.jacobe(q[k]),
                     what=f"{name} jacobe {k}")


def test_inverse_dynamics(pair):
    name, ours, tb = pair
    q, qd, qdd = samples(tb, seed=3)
    expected = np.array([tb.rne(q[k], qd[k], qdd[k]) for k in range(len(q))])
    for k in range(len(q)):
        assert_close(ours.inverse_dynamics(q[k], qd[k], qdd[k]), expected[k],
                     what=f"{name} rne {k}")
    assert_close(ours.inverse_dynamics(q, qd, qdd), expected, what=f"{name} rne batch")


def test_inverse_dynamics_tip_wrench(pair):
    # ours: f_tip = [f; m] in the base frame, at the tool point, exerted by the tool on its
    # environment (tau = ... + J^T F). The Toolbox's fext: the same wrench, but in the last DH
    # frame and about its origin, which for the Panda is not the tool point.
    name, ours, tb = pair
    q, qd, qdd = samples(tb, seed=4)
    wrenches = np.random.default_rng(40).normal(size=(len(q), 6)) * [20, 20, 20, 2, 2, 2]
    for k in range(len(q)):
        T = tb.fkine(q[k]).A
        Tn = T @ np.linalg.inv(tb.tool.A)
        Rn = Tn[:3, :3]
        f, m = wrenches[k, :3], wrenches[k, 3:]
        m_n = m + np.cross(T[:3, 3] - Tn[:3, 3], f)
        fext = np.r_[Rn.T @ f, Rn.T @ m_n]
        expected = tb.rne(q[k], qd[k], qdd[k], fext=fext)
        assert_close(ours.inverse_dynamics(q[k], qd[k], qdd[k], f_tip=wrenches[k]), expected,
                     what=f"{name} rne fext {k}")


def test_mass_matrix(pair):
    name, ours, tb = pair
    q, _, _ = samples(tb, seed=5)
    expected = np.array([tb.inertia(q[k]) for k in range(len(q))])
    for k in range(len(q)):
        H = ours.mass_matrix(q[k])
        assert_close(H, expected[k], what=f"{name} inertia {k}")
        assert np.array_equal(H, H.T), f"{name}: mass matrix not exactly symmetric"
    assert_close(ours.mass_matrix(q), expected, what=f"{name} inertia batch")


def test_gravity_torques(pair):
    name, ours, tb = pair
    q, _, _ = samples(tb, seed=6)
    expected = np.array([tb.gravload(q[k]) for k in range(len(q))])
    for k in range(len(q)):
        assert_close(ours.gravity_torques(q[k]), expected[k], what=f"{name} gravload {k}")
    assert_close(ours.gravity_torques(q), expected, what=f"{name} gravload batch")


def test_coriolis_matrix(pair):
    name, ours, tb = pair
    q, qd, _ = samples(tb, seed=7)
    expected = np.array([tb.coriolis(q[k], qd[k]) for k in range(len(q))])
    for k in range(len(q)):
        assert_close(ours.coriolis_matrix(q[k], qd[k]), expected[k], what=f"{name} coriolis {k}")
    assert_close(ours.coriolis_matrix(q, qd), expected, what=f"{name} coriolis batch")


def test_forward_dynamics(pair):
    # tau from the Toolbox's rne, so the expected acceleration is known exactly; the Toolbox's
    # own accel() is checked too. cond(H) stays below 1e4 for these robots.
    name, ours, tb = pair
    q, qd, qdd = samples(tb, seed=8)
    for k in range(len(q)):
        tau = tb.rne(q[k], qd[k], qdd[k])
        qdd_ours = ours.forward_dynamics(q[k], qd[k], tau)
        assert_close(qdd_ours, qdd[k], what=f"{name} fdyn {k}")
        assert_close(qdd_ours, tb.accel(q[k], qd[k], tau), what=f"{name} accel {k}")


def test_nominal_configurations(pair):
    name, ours, tb = pair
    for attr in ("qz", "qr", "qn", "qs"):
        if hasattr(tb, attr):
            q = getattr(tb, attr)
            assert_close(ours.forward_kinematics(q), tb.fkine(q).A, what=f"{name}.{attr} fkine")
            assert_close(ours.gravity_torques(q), tb.gravload(q), what=f"{name}.{attr} gravload")
