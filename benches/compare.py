#!/usr/bin/env python3
"""Side-by-side timings of robodyn and Pinocchio on the same machine, in one run.

    python benches/compare.py [--robots ur5 panda talos_left_arm] [--pinocchio-bench DIR]

Sections, each skipped with a note when what it needs is missing:

1. Pinocchio C++: builds (once) benches/pinocchio's timings binary into
   target/pinocchio-timings with that directory's build.sh (needs `pin` in this Python,
   g++ and libeigen3-dev), exports each robot with its export_model.py and runs it, before
   section 2 and again after each of its rounds (each timing the fastest of the runs: the
   host drifts).
2. robodyn Rust: `cargo bench --bench dynamics -- --noplot` with ROBODYN_URDF_DIR set to
   example-robot-data's robots directory, `--rounds` times (default 1), then the criterion
   results of `<algorithm>/<robot>`, each the fastest over the rounds.
3. Python, one call: robodyn vs `pin` (rnea, crba, aba), timeit, the minimum over rounds of
   the median of repeats, the two libraries interleaved.
4. Python, a batch of states (10,000 by default): robodyn's batched call vs a Python loop
   over pin, and the Robotics Toolbox for Python's Puma 560 `rne` when it is importable.
5. Inverse kinematics: robodyn's `inverse_kinematics` against the Toolbox's `ik_LM` on the
   same random reachable targets (Puma 560 and Panda DH): time per solve and success rate.

The Markdown report is printed and written to benches/results/latest.md (with the raw
numbers in latest.json beside it). Benchmarks measure; nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import glob
import json
import math
import os
import platform
import shlex
import shutil
import statistics
import subprocess
import sys
import sysconfig
import timeit
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# robot name -> URDF path relative to example-robot-data's robots/ directory
URDFS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "talos_left_arm": "talos_data/robots/talos_left_arm.urdf",
    "double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "allegro_right_hand": "allegro_hand_description/urdf/allegro_right_hand.urdf",
    "anymal": "anymal_b_simple_description/robots/anymal.urdf",
    # on a free joint (Pinocchio: JointModelFreeFlyer; robodyn: floating_base=True)
    "solo12": "solo_description/robots/solo12.urdf",
    "anymal_c": "anymal_c_simple_description/urdf/anymal.urdf",
    "talos": "talos_data/robots/talos_reduced.urdf",
}
FLOATING = {"solo12", "anymal_c", "talos"}
# contacts of the constrained-dynamics timings (as benches/dynamics.rs sets them)
CONTACTS = {
    "solo12": ["3D:FL_FOOT", "3D:FR_FOOT", "3D:HL_FOOT", "3D:HR_FOOT"],
    "talos": ["6D:leg_left_6_link", "6D:leg_right_6_link"],
}

# our algorithm name -> the name the Pinocchio C++ timings binary prints
CPP_NAMES = {
    "rnea": "rnea",
    "crba": "crba",
    "aba": "aba",
    "forward_kinematics": "forward_kinematics",
    "jacobian": "joint_jacobians",  # computeJointJacobians: every joint's Jacobian, not one tool's
    "gravity": "gravity",  # computeGeneralizedGravity; shown if a gravity/<robot> bench exists
    "jacobian_dot": "jacobians_time_variation",  # computeJointJacobiansTimeVariation: every joint's J and J̇
    "regressor": "torque_regressor",  # computeJointTorqueRegressor
    "rnea_derivatives": "rnea_derivatives",  # computeRNEADerivatives
    "aba_derivatives": "aba_derivatives",  # computeABADerivatives
    "minverse": "minverse",  # computeMinverse
    "center_of_mass": "center_of_mass",  # centerOfMass
    "com_jacobian": "com_jacobian",  # jacobianCenterOfMass
    "centroidal_map": "centroidal_map",  # ccrba (A_g and h_g)
    "constrained_dynamics": "constrained_dynamics",  # constraintDynamics, proximal mu = 0, 1 iteration
    "constrained_dynamics_derivatives": "constrained_dynamics_derivatives",  # constraintDynamics + computeConstraintDynamicsDerivatives
    "impulse_dynamics": "impulse_dynamics",  # impulseDynamics, likewise
}
RUST_ALGORITHMS = ["rnea", "crba", "aba", "forward_kinematics", "jacobian", "gravity", "jacobian_dot"]
RUST_ALGORITHMS += ["regressor"]
RUST_ALGORITHMS += ["rnea_derivatives", "aba_derivatives", "minverse"]
RUST_ALGORITHMS += ["center_of_mass", "com_jacobian", "centroidal_map"]
RUST_ALGORITHMS += ["constrained_dynamics", "impulse_dynamics", "constrained_dynamics_derivatives"]
RUST_BATCHED = ["rnea", "crba", "aba", "gravity", "jacobian"]  # `<algorithm>_batch/<robot>`: time per state
RUST_BATCHED += ["regressor"]
RUST_BATCHED += ["rnea_derivatives", "aba_derivatives", "minverse"]
RUST_BATCHED += ["center_of_mass", "com_jacobian", "centroidal_map"]
RUST_BATCHED += ["constrained_dynamics"]
PY_ALGORITHMS = ["rnea", "crba", "aba"]
PY_ALGORITHMS += ["rnea_derivatives", "aba_derivatives"]
PY_ALGORITHMS += ["gravity", "bias", "forward_kinematics", "jacobian", "jacobian_dot", "minverse", "regressor"]
PY_BATCHED = ["rnea", "crba", "aba", "rnea_derivatives", "aba_derivatives"]
# The frame the Python Jacobians and the tool pose are taken at, for robots that load
# without a tool (a tree): as in benches/dynamics.rs.
TOOL_LINKS = {"panda": "panda_hand_tcp"}

GOAL_RUST = 0.5  # robodyn Rust time / Pinocchio C++ time, at most (floating bases)
GOAL_RUST_BATCH = 0.3  # robodyn batched time per state (one thread) / Pinocchio C++ one call, at most
# The fixed-base arms' goals, tighter: their kernels have had longer.
GOAL_RUST_ARM = 0.35
GOAL_RUST_BATCH_ARM = 0.2


def goal_rust(robot: str, batch: bool = False) -> float:
    if robot in FLOATING:
        return GOAL_RUST_BATCH if batch else GOAL_RUST
    return GOAL_RUST_BATCH_ARM if batch else GOAL_RUST_ARM
GOAL_PY_CALL = 0.5  # robodyn Python time / pin Python time, at most
GOAL_PY_BATCH = 25.0  # robodyn batched throughput / Python loop over pin, at least


def note(msg: str) -> None:
    print(f"[compare] {msg}", file=sys.stderr, flush=True)


# --------------------------------------------------------------------------------------
# locating things


def robots_dir() -> str | None:
    """example-robot-data's robots/ directory, or None."""
    probe = URDFS["ur5"]
    candidates = []
    if os.environ.get("ROBODYN_URDF_DIR"):
        candidates.append(os.environ["ROBODYN_URDF_DIR"])
    try:  # the Python module comes with PyPI's example-robot-data-loaders
        from example_robot_data.utils import getModelPath

        candidates.append(getModelPath(probe))
    except Exception:
        pass
    for p in list(sys.path) + [sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]:
        candidates.append(os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots"))
        candidates.append(os.path.join(p, "..", "..", "..", "share", "example-robot-data", "robots"))
    candidates.append(os.path.join(sys.prefix, "share", "example-robot-data", "robots"))
    for c in candidates:
        if c and os.path.isfile(os.path.join(c, probe)):
            return os.path.realpath(c)
    return None


def target_dir() -> Path:
    return Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))


def run_text(cmd: list[str]) -> str | None:
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
        text = (out.stdout or out.stderr).strip()
        return text.splitlines()[0] if out.returncode == 0 and text else None
    except (OSError, subprocess.SubprocessError):
        return None


def import_or_none(name: str):
    try:
        return __import__(name)
    except Exception as exc:  # ImportError, or a broken install
        note(f"cannot import {name}: {exc.__class__.__name__}: {exc}")
        return None


# --------------------------------------------------------------------------------------
# 1. Pinocchio C++


def cpp_timings(args, robots: list[str], urdf_dir: str | None, skipped: list[str]) -> dict:
    """{robot: {cpp algorithm: (median_ns, min_ns)}}"""
    if args.skip_cpp:
        skipped.append("Pinocchio C++: skipped (--skip-cpp).")
        return {}
    bench = Path(args.pinocchio_bench).resolve()
    build_sh, export_py, source = bench / "build.sh", bench / "export_model.py", bench / "timings.cpp"
    if not (build_sh.is_file() and export_py.is_file() and source.is_file()):
        skipped.append(f"Pinocchio C++: no build.sh/export_model.py/timings.cpp in {bench} (use --pinocchio-bench DIR).")
        return {}
    if urdf_dir is None:
        skipped.append("Pinocchio C++: example-robot-data's URDFs not found.")
        return {}
    if import_or_none("pinocchio") is None:
        skipped.append(f"Pinocchio C++: `pin` is not importable in {sys.executable} (pip install pin).")
        return {}
    binary = target_dir() / "pinocchio-timings"
    # the binary links the `pin` wheel's libraries by rpath: rebuild when that wheel moves
    prefix = os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix")
    stamp = binary.with_name(binary.name + ".prefix")
    stale = binary.is_file() and (
        binary.stat().st_mtime < max(source.stat().st_mtime, build_sh.stat().st_mtime)
        or not stamp.is_file()
        or stamp.read_text().strip() != prefix
    )
    if not binary.is_file() or stale:
        binary.parent.mkdir(parents=True, exist_ok=True)
        note(f"building {binary} with {build_sh} (about 2-3 minutes)")
        env = dict(os.environ, PYTHON=sys.executable)
        try:
            out = subprocess.run(["bash", str(build_sh), str(binary)], env=env, capture_output=True, text=True)
        except OSError as exc:
            skipped.append(f"Pinocchio C++: could not run build.sh: {exc}.")
            return {}
        if out.returncode != 0 or not binary.is_file():
            msg = (out.stderr or out.stdout).strip().splitlines()[-3:]
            skipped.append(
                "Pinocchio C++: build failed (needs g++, `apt-get install -y libeigen3-dev` and `pin`): "
                + " / ".join(msg)
            )
            return {}
        stamp.write_text(prefix + "\n")
    models = target_dir() / "pinocchio-models"
    models.mkdir(parents=True, exist_ok=True)
    results = {}
    for robot in robots:
        urdf = os.path.join(urdf_dir, URDFS[robot])
        model_bin = models / f"{robot}.bin"
        flags = ["--free-flyer"] if robot in FLOATING else []
        out = subprocess.run([sys.executable, str(export_py), urdf, str(model_bin), *flags], capture_output=True, text=True)
        if out.returncode != 0:
            skipped.append(f"Pinocchio C++ {robot}: export_model.py failed: {out.stderr.strip()[-300:]}")
            continue
        note(f"Pinocchio C++ timings: {robot}")
        out = subprocess.run(
            [str(binary), str(model_bin), str(args.cpp_calls), *CONTACTS.get(robot, [])], capture_output=True, text=True
        )
        if out.returncode != 0:
            skipped.append(f"Pinocchio C++ {robot}: timings binary failed: {out.stderr.strip()[-300:]}")
            continue
        rows = {}
        for line in out.stdout.splitlines():
            parts = line.split()
            if len(parts) == 3:
                try:
                    rows[parts[0]] = (float(parts[1]), float(parts[2]))
                except ValueError:
                    pass
        results[robot] = rows
    return results


# --------------------------------------------------------------------------------------
# 2. robodyn Rust (criterion)


def criterion_medians(criterion_dir: Path) -> dict:
    """{full_id: (median ns, mtime, fastest sample ns)} for every benchmark criterion has results for."""
    found = {}
    for bj in glob.glob(str(criterion_dir / "**" / "new" / "benchmark.json"), recursive=True):
        est = Path(bj).with_name("estimates.json")
        try:
            meta = json.loads(Path(bj).read_text())
            full_id = meta["full_id"]
            median = float(json.loads(est.read_text())["median"]["point_estimate"])
            # The fastest sample (time per iteration): on a shared machine noise only adds.
            sample = json.loads(Path(bj).with_name("sample.json").read_text())
            best = min(t / i for t, i in zip(sample["times"], sample["iters"]))
            # Batched benchmarks declare their states per iteration: report time per state.
            elements = (meta.get("throughput") or {}).get("Elements")
            if elements:
                median /= float(elements)
                best /= float(elements)
            found[full_id] = (median, est.stat().st_mtime, best)
        except (OSError, KeyError, ValueError, TypeError):
            continue
    return found


def rust_timings(args, robots: list[str], urdf_dir: str | None, skipped: list[str]) -> dict:
    """{robot: {algorithm: fastest-sample ns, "algorithm:median": median ns}}"""
    if args.skip_rust:
        skipped.append("robodyn Rust: skipped (--skip-rust).")
        return {}
    criterion_dir = Path(os.environ.get("CRITERION_HOME", target_dir() / "criterion"))
    started = _dt.datetime.now().timestamp()
    ran = False
    if not args.reuse_rust:
        if shutil.which("cargo") is None:
            skipped.append("robodyn Rust: `cargo` not found; reading any earlier criterion results.")
        elif not (REPO / "benches" / "dynamics.rs").is_file():
            skipped.append("robodyn Rust: benches/dynamics.rs does not exist yet; reading any earlier criterion results.")
        elif urdf_dir is None:
            skipped.append("robodyn Rust: example-robot-data's URDFs not found (ROBODYN_URDF_DIR); not run.")
        else:
            log = target_dir() / "compare-cargo-bench.log"
            log.parent.mkdir(parents=True, exist_ok=True)
            cmd = ["cargo", "bench", "--bench", "dynamics", "--", "--noplot", *shlex.split(args.criterion_args)]
            note(f"running {' '.join(cmd)} (log: {log}); the first build takes minutes")
            env = dict(os.environ, ROBODYN_URDF_DIR=urdf_dir)
            with open(log, "w") as fh:
                rc = subprocess.run(cmd, cwd=REPO, env=env, stdout=fh, stderr=subprocess.STDOUT).returncode
            if rc != 0:
                tail = log.read_text(errors="replace").strip().splitlines()[-5:]
                skipped.append(f"robodyn Rust: cargo bench failed (exit {rc}): " + " / ".join(tail))
            else:
                ran = True
    medians = criterion_medians(criterion_dir)
    if not medians:
        skipped.append(f"robodyn Rust: no criterion results under {criterion_dir}.")
        return {}
    results, old = {}, []
    for robot in robots:
        row = {}
        for alg in RUST_ALGORITHMS + [f"{a}_batch" for a in RUST_BATCHED]:
            if f"{alg}/{robot}" in medians:
                ns, mtime, best = medians[f"{alg}/{robot}"]
                row[alg] = best
                row[f"{alg}:median"] = ns
                if not ran or mtime < started:
                    old.append((f"{alg}/{robot}", mtime))
        if row:
            results[robot] = row
        else:
            skipped.append(f"robodyn Rust: no criterion result named <algorithm>/{robot}.")
    if old:
        when = _dt.datetime.fromtimestamp(min(m for _, m in old)).strftime("%Y-%m-%d %H:%M")
        skipped.append(
            f"robodyn Rust: {len(old)} criterion results were not measured in this run (oldest from {when}): "
            + ", ".join(i for i, _ in old[:8]) + (" ..." if len(old) > 8 else "")
        )
    return results


# --------------------------------------------------------------------------------------
# 3-4. Python


class PinStates:
    """Pinocchio's model plus the same random states in both libraries' coordinates."""

    def __init__(self, pin, np, urdf: str, joint_names, count: int, seed: int):
        self.model = pin.buildModelFromUrdf(urdf)
        self.data = self.model.createData()
        m = self.model
        rng = np.random.default_rng(seed)
        n = len(joint_names)
        ids = [m.getJointId(name) for name in joint_names]
        if any(j >= m.njoints for j in ids) or sorted(m.idx_vs[j] for j in ids) != list(range(m.nv)):
            raise ValueError(f"robodyn's joints {list(joint_names)} do not match Pinocchio's {list(m.names)[1:]}")
        lo = np.array([m.lowerPositionLimit[m.idx_qs[j]] if m.nqs[j] == 1 else -math.pi for j in ids])
        hi = np.array([m.upperPositionLimit[m.idx_qs[j]] if m.nqs[j] == 1 else math.pi for j in ids])
        bad = ~(np.isfinite(lo) & np.isfinite(hi) & (lo < hi))
        lo[bad], hi[bad] = -math.pi, math.pi
        self.Q = rng.uniform(lo, hi, size=(count, n))
        self.QD, self.QDD, self.TAU = (rng.standard_normal((count, n)) for _ in range(3))
        iv = np.array([m.idx_vs[j] for j in ids])
        self.Qp = np.zeros((count, m.nq))
        for k, j in enumerate(ids):
            if m.nqs[j] == 1:
                self.Qp[:, m.idx_qs[j]] = self.Q[:, k]
            else:  # continuous: (cos, sin)
                self.Qp[:, m.idx_qs[j]] = np.cos(self.Q[:, k])
                self.Qp[:, m.idx_qs[j] + 1] = np.sin(self.Q[:, k])

        def to_v(X):
            out = np.zeros((count, m.nv))
            out[:, iv] = X
            return out

        self.Vp, self.Ap, self.Tp = to_v(self.QD), to_v(self.QDD), to_v(self.TAU)
        self.iv = iv



def pin_loops(pin, np, model, data, st, n_states: int) -> dict:
    """Python loops over Pinocchio's one-state calls for the first `n_states` of the states
    `st` (its Qp, Vp, Ap, Tp rows), each result stored in a preallocated array: what a
    robodyn batch is timed against."""
    Qp, Vp, Ap, Tp = st.Qp, st.Vp, st.Ap, st.Tp
    nv, N = model.nv, n_states

    def rnea():
        res = np.empty((N, nv))
        for i in range(N):
            res[i] = pin.rnea(model, data, Qp[i], Vp[i], Ap[i])
        return res

    def crba():
        res = np.empty((N, nv, nv))
        for i in range(N):
            res[i] = pin.crba(model, data, Qp[i])
        return res

    def aba():
        res = np.empty((N, nv))
        for i in range(N):
            res[i] = pin.aba(model, data, Qp[i], Vp[i], Tp[i])
        return res

    def rnea_derivatives():
        res = np.empty((2, N, nv, nv))
        for i in range(N):
            pin.computeRNEADerivatives(model, data, Qp[i], Vp[i], Ap[i])
            res[0, i] = data.dtau_dq
            res[1, i] = data.dtau_dv
        return res

    def aba_derivatives():
        res = np.empty((3, N, nv, nv))
        for i in range(N):
            pin.computeABADerivatives(model, data, Qp[i], Vp[i], Tp[i])
            res[0, i] = data.ddq_dq
            res[1, i] = data.ddq_dv
            res[2, i] = data.Minv
        return res

    def minverse():
        res = np.empty((N, nv, nv))
        for i in range(N):
            res[i] = pin.computeMinverse(model, data, Qp[i])
        return res

    return {"rnea": rnea, "crba": crba, "aba": aba, "rnea_derivatives": rnea_derivatives,
            "aba_derivatives": aba_derivatives, "minverse": minverse}

def fastest_interleaved(timers: dict, rounds: int, repeat: int, seconds: float = 0.005) -> dict:
    """timers: {label: timeit.Timer}; each round runs every label's `repeat` repeats of about
    `seconds` each, label after label, and each label keeps its fastest repeat over all
    rounds: on a shared host whose speed drifts, both sides meet the quiet phases alike.
    Seconds per call."""
    numbers = {}
    for label, t in timers.items():
        n, elapsed = t.autorange()
        numbers[label] = max(1, int(n * seconds / max(elapsed, 1e-9)))
    best = {label: math.inf for label in timers}
    for _ in range(rounds):
        for label, t in timers.items():
            best[label] = min(best[label], min(t.repeat(repeat=repeat, number=numbers[label])) / numbers[label])
    return best


def min_of_medians(timers: dict, rounds: int, repeat: int) -> dict:
    """timers: {label: timeit.Timer}; rounds interleave the labels. Seconds per call."""
    numbers = {}
    for label, t in timers.items():
        n, elapsed = t.autorange()
        numbers[label] = max(1, int(n * 0.05 / max(elapsed, 1e-9)))  # about 50 ms a repeat
    best = {label: math.inf for label in timers}
    for _ in range(rounds):
        for label, t in timers.items():
            med = statistics.median(t.repeat(repeat=repeat, number=numbers[label])) / numbers[label]
            best[label] = min(best[label], med)
    return best


FLOATING_PY = {
    "rnea": ("rb.inverse_dynamics(q, v, a)", "pin.rnea(model, data, qp, vp, ap)"),
    "crba": ("rb.mass_matrix(q)", "pin.crba(model, data, qp)"),
    "aba": ("rb.forward_dynamics(q, v, tau)", "pin.aba(model, data, qp, vp, tp)"),
    "rnea_derivatives": ("rb.inverse_dynamics_derivatives(q, v, a)", "pin.computeRNEADerivatives(model, data, qp, vp, ap)"),
    "aba_derivatives": ("rb.forward_dynamics_derivatives(q, v, tau)", "pin.computeABADerivatives(model, data, qp, vp, tp)"),
    "gravity": ("rb.gravity_torques(q)", "pin.computeGeneralizedGravity(model, data, qp)"),
    "minverse": ("rb.mass_matrix_inverse(q)", "pin.computeMinverse(model, data, qp)"),
    "center_of_mass": ("rb.center_of_mass(q)", "pin.centerOfMass(model, data, qp)"),
    "com_jacobian": ("rb.com_jacobian(q)", "pin.jacobianCenterOfMass(model, data, qp)"),
    "centroidal_map": ("rb.centroidal_momentum_matrix(q)", "pin.ccrba(model, data, qp, vp)"),
}


def floating_python_calls(pin, np, robodyn, urdf: str, rounds: int, skipped: list[str], robot: str) -> dict:
    """One-call timings of a floating-base robot from Python: robodyn's FloatingRobot against
    pin on the same URDF with a free-flyer root. Each side draws its own random state (a
    unit quaternion; joint orders differ between the two), so the results are not compared
    here (tests/python/test_floating.py does that)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rb = robodyn.Robot.from_urdf(urdf, floating_base=True)
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    data = model.createData()
    rng = np.random.default_rng(11)
    q = rb.random_configuration(seed=11)
    v, a, tau = (rng.standard_normal(rb.nv) for _ in range(3))
    qp = pin.integrate(model, pin.neutral(model), rng.standard_normal(model.nv))
    vp, ap, tp = (rng.standard_normal(model.nv) for _ in range(3))
    g = {"pin": pin, "model": model, "data": data, "qp": qp, "vp": vp, "ap": ap, "tp": tp,
         "rb": rb, "q": q, "v": v, "a": a, "tau": tau}
    note(f"Python one-call timings: {robot} (floating base)")
    call = {}
    for alg, (s_rb, s_pin) in FLOATING_PY.items():
        try:
            call[alg] = fastest_interleaved(
                {"robodyn": timeit.Timer(s_rb, globals=g), "pin": timeit.Timer(s_pin, globals=g)}, rounds, 3
            )
        except Exception as exc:
            skipped.append(f"Python one call {robot} {alg}: {exc.__class__.__name__}: {exc}")
    return call


def python_timings(args, robots: list[str], urdf_dir: str | None, skipped: list[str]) -> dict:
    out = {"call": {}, "batch": {}, "agreement": {}, "rtb": {}}
    if args.skip_python:
        skipped.append("Python: skipped (--skip-python).")
        return out
    np = import_or_none("numpy")
    robodyn = import_or_none("robodyn")
    pin = import_or_none("pinocchio")
    if np is None:
        skipped.append("Python: numpy is not importable.")
        return out
    if robodyn is None:
        skipped.append("Python: robodyn is not importable (maturin develop --release, or pip install .).")
    if pin is None:
        skipped.append("Python: `pin` is not importable (pip install pin); no Pinocchio columns.")
    if robodyn is not None and pin is not None and urdf_dir is not None:
        rounds, repeat = (2, 3) if args.quick else (5, 7)
        call_rounds = 3 if args.quick else 20
        for robot in robots:
            if robot in FLOATING:
                try:
                    out["call"][robot] = floating_python_calls(
                        pin, np, robodyn, os.path.join(urdf_dir, URDFS[robot]), call_rounds, skipped, robot
                    )
                except Exception as exc:
                    skipped.append(f"Python {robot}: {exc.__class__.__name__}: {exc}")
                continue
            urdf = os.path.join(urdf_dir, URDFS[robot])
            try:
                rb = robodyn.Robot.from_urdf(urdf)
                st = PinStates(pin, np, urdf, rb.joint_names, args.batch, seed=7)
            except Exception as exc:
                skipped.append(f"Python {robot}: could not load: {exc.__class__.__name__}: {exc}")
                continue
            model, data = st.model, st.data
            q, qd, qdd, tau = st.Q[0].copy(), st.QD[0].copy(), st.QDD[0].copy(), st.TAU[0].copy()
            qp, vp, ap, tp = st.Qp[0].copy(), st.Vp[0].copy(), st.Ap[0].copy(), st.Tp[0].copy()
            # same state, same answer? (a sanity check, not a test)
            iv = st.iv
            diffs = {}
            try:
                M = np.array(pin.crba(model, data, qp))
                M = np.triu(M) + np.triu(M, 1).T
                pairs = {
                    "rnea": (rb.inverse_dynamics(q, qd, qdd), np.array(pin.rnea(model, data, qp, vp, ap))[iv]),
                    "crba": (rb.mass_matrix(q), M[np.ix_(iv, iv)]),
                    "aba": (rb.forward_dynamics(q, qd, tau), np.array(pin.aba(model, data, qp, vp, tp))[iv]),
                }
                for alg, (a, b) in pairs.items():
                    diffs[alg] = float(np.max(np.abs(np.asarray(a) - b)) / max(np.max(np.abs(b)), 1e-300))
            except Exception as exc:
                skipped.append(f"Python {robot}: agreement check failed: {exc.__class__.__name__}: {exc}")
            out["agreement"][robot] = diffs
            # The tool frame (robodyn's tool link) for the frame Jacobians; the link's own
            # frame on both sides when robodyn's tool has no offset from it.
            tool = TOOL_LINKS.get(robot)
            fid = model.getFrameId(tool or rb.tool_link)
            g = {"pin": pin, "model": model, "data": data, "qp": qp, "vp": vp, "ap": ap, "tp": tp,
                 "rb": rb, "q": q, "qd": qd, "qdd": qdd, "tau": tau, "fid": fid,
                 "LWA": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED}
            at = f", link={tool!r}" if tool else ""
            stmts = {
                "rnea": ("rb.inverse_dynamics(q, qd, qdd)", "pin.rnea(model, data, qp, vp, ap)"),
                "crba": ("rb.mass_matrix(q)", "pin.crba(model, data, qp)"),
                "aba": ("rb.forward_dynamics(q, qd, tau)", "pin.aba(model, data, qp, vp, tp)"),
                "rnea_derivatives": (
                    "rb.inverse_dynamics_derivatives(q, qd, qdd)",
                    "pin.computeRNEADerivatives(model, data, qp, vp, ap)",
                ),
                "aba_derivatives": (
                    "rb.forward_dynamics_derivatives(q, qd, tau)",
                    "pin.computeABADerivatives(model, data, qp, vp, tp)",
                ),
                "gravity": ("rb.gravity_torques(q)", "pin.computeGeneralizedGravity(model, data, qp)"),
                "bias": ("rb.bias_torques(q, qd)", "pin.nonLinearEffects(model, data, qp, vp)"),
                # The tool's pose as an array on both sides: pin places the joints, then
                # the tool frame.
                "forward_kinematics": (
                    f"rb.forward_kinematics(q{at})",
                    "pin.forwardKinematics(model, data, qp); pin.updateFramePlacement(model, data, fid).homogeneous",
                ),
                "jacobian": (f"rb.jacobian(q{at})", "pin.computeFrameJacobian(model, data, qp, fid, LWA)"),
                "jacobian_dot": (
                    f"rb.jacobian_dot(q, qd{at})",
                    "pin.computeJointJacobiansTimeVariation(model, data, qp, vp); "
                    "pin.getFrameJacobianTimeVariation(model, data, fid, LWA)",
                ),
                "minverse": ("rb.mass_matrix_inverse(q)", "pin.computeMinverse(model, data, qp)"),
                "regressor": ("rb.regressor(q, qd, qdd)", "pin.computeJointTorqueRegressor(model, data, qp, vp, ap)"),
            }
            # The same calls writing into the caller's arrays (`out=`), where robodyn has it.
            outs = {"rnea": ("tau_out", (len(q),)), "crba": ("H_out", (len(q), len(q))),
                    "aba": ("tau_out", (len(q),)), "gravity": ("tau_out", (len(q),)),
                    "bias": ("tau_out", (len(q),)), "jacobian": ("J_out", (6, len(q)))}
            for alg, (name, shape) in outs.items():
                g[name] = np.empty(shape)
                s_rb, s_pin = stmts[alg]
                stmts[f"{alg} (out=)"] = (s_rb[:-1] + f", out={name})", s_pin)
            note(f"Python one-call timings: {robot}")
            call = {}
            for alg, (s_rb, s_pin) in stmts.items():
                try:
                    best = fastest_interleaved(
                        {"robodyn": timeit.Timer(s_rb, globals=g), "pin": timeit.Timer(s_pin, globals=g)},
                        call_rounds, 3,
                    )
                    call[alg] = best
                except Exception as exc:
                    skipped.append(f"Python one call {robot} {alg}: {exc.__class__.__name__}: {exc}")
            out["call"][robot] = call
            out["call_order"] = list(dict.fromkeys(out.get("call_order", []) + list(stmts)))
            note(f"Python batch of {args.batch}: {robot}")
            batch = {}
            N = args.batch
            Q, QD, QDD, TAU = st.Q, st.QD, st.QDD, st.TAU
            loops = pin_loops(pin, np, model, data, st, N)

            cases = {
                "rnea_derivatives": (lambda: rb.inverse_dynamics_derivatives(Q, QD, QDD), loops["rnea_derivatives"]),
                "aba_derivatives": (lambda: rb.forward_dynamics_derivatives(Q, QD, TAU), loops["aba_derivatives"]),
                "rnea": (lambda: rb.inverse_dynamics(Q, QD, QDD), loops["rnea"]),
                "crba": (lambda: rb.mass_matrix(Q), loops["crba"]),
                "aba": (lambda: rb.forward_dynamics(Q, QD, TAU), loops["aba"]),
            }
            brep = 2 if args.quick else 5
            for alg, (f_rb, f_pin) in cases.items():
                try:
                    f_rb()  # warm up (thread pool, caches)
                    # Interleaved, each the fastest of its runs: a slow phase of the host
                    # then meets both sides.
                    t_rb = t_pin = float("inf")
                    for _ in range(brep):
                        t_rb = min(t_rb, min(timeit.repeat(f_rb, repeat=2, number=1)))
                        t_pin = min(t_pin, timeit.timeit(f_pin, number=1))
                    batch[alg] = {"robodyn": t_rb, "pin": t_pin}
                except Exception as exc:
                    skipped.append(f"Python batch {robot} {alg}: {exc.__class__.__name__}: {exc}")
            out["batch"][robot] = batch
    elif urdf_dir is None:
        skipped.append("Python: example-robot-data's URDFs not found.")
    # Robotics Toolbox for Python, for reference
    rtb = None
    try:
        import roboticstoolbox as rtb  # noqa: F811
    except Exception as exc:
        skipped.append(f"Robotics Toolbox for Python: not importable ({exc.__class__.__name__}); no reference row.")
    if rtb is not None:
        try:
            puma = rtb.models.DH.Puma560()
            rng = np.random.default_rng(3)
            q, qd, qdd = (rng.standard_normal(6) for _ in range(3))
            timers = {"rtb": timeit.Timer(lambda: puma.rne(q, qd, qdd))}
            rb = None
            if robodyn is not None:
                try:
                    rb = robodyn.models.puma560()
                    timers["robodyn"] = timeit.Timer(lambda: rb.inverse_dynamics(q, qd, qdd))
                except Exception as exc:
                    skipped.append(f"robodyn.models.puma560(): {exc.__class__.__name__}: {exc}")
            best = min_of_medians(timers, 2 if args.quick else 5, 3 if args.quick else 7)
            out["rtb"]["call"] = best
            N = min(args.batch, 1000)  # rtb is slow: a smaller batch, scaled per state
            Q, QD, QDD = (rng.standard_normal((N, 6)) for _ in range(3))
            t_rtb = min(timeit.repeat(lambda: [puma.rne(Q[i], QD[i], QDD[i]) for i in range(N)], repeat=2, number=1))
            out["rtb"]["batch_per_state"] = {"rtb": t_rtb / N}
            if rb is not None:
                t_rb = min(timeit.repeat(lambda: rb.inverse_dynamics(Q, QD, QDD), repeat=3, number=1))
                out["rtb"]["batch_per_state"]["robodyn"] = t_rb / N
            out["rtb"]["version"] = getattr(rtb, "__version__", "?")
        except Exception as exc:
            skipped.append(f"Robotics Toolbox for Python: timing failed: {exc.__class__.__name__}: {exc}")
        if robodyn is not None:
            try:
                out["ik"] = ik_comparison(rtb, robodyn, np, 50 if args.quick else IK_TARGETS)
            except Exception as exc:
                skipped.append(f"inverse kinematics against rtb's ik_LM: {exc.__class__.__name__}: {exc}")
    return out


IK_TARGETS = 300  # random reachable targets per robot in the inverse-kinematics comparison
IK_TOL = 1e-10  # pose error (m and rad) that counts as reached, for both libraries


def _pose_error(A, B) -> float:
    """max(position distance, rotation angle) between two 4×4 poses."""
    import numpy as np

    dp = float(np.linalg.norm(A[:3, 3] - B[:3, 3]))
    R = A[:3, :3] @ B[:3, :3].T
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return max(dp, float(np.arctan2(0.5 * np.linalg.norm(v), 0.5 * (np.trace(R) - 1.0))))


def ik_comparison(rtb, robodyn, np, count: int) -> dict:
    """Inverse kinematics on the same targets (tool poses of random joint vectors within
    the limits): robodyn's `inverse_kinematics` (one call per target, and one batched call)
    against rtb's `ETS.ik_LM` (its C++ solver, the ETS built once), both judged by the same
    test, pose error ≤ IK_TOL through robodyn's forward kinematics. rtb's `tol` is on
    E = ½ eᵀe, so it is given IK_TOL²/2."""
    out = {}
    cases = [("puma560", robodyn.models.puma560(), rtb.models.DH.Puma560()),
             ("panda_dh", robodyn.models.panda(), rtb.models.DH.Panda())]
    for name, rb, tb in cases:
        ets = tb.ets()
        rng = np.random.default_rng(17)
        lo, hi = rb.qlim
        T = rb.forward_kinematics(rng.uniform(lo, hi, (count, rb.n)))
        t0 = timeit.default_timer()
        ours = [rb.inverse_kinematics(T[k], seed=k) for k in range(count)]
        t_rb = (timeit.default_timer() - t0) / count
        t0 = timeit.default_timer()
        batch = rb.inverse_kinematics(T, seed=0)
        t_batch = (timeit.default_timer() - t0) / count
        t0 = timeit.default_timer()
        theirs = [ets.ik_LM(T[k], tol=0.5 * IK_TOL**2) for k in range(count)]
        t_tb = (timeit.default_timer() - t0) / count
        lo_ok = lambda q: bool(np.all((q >= lo - 1e-12) & (q <= hi + 1e-12)))
        ok_rb = [_pose_error(rb.forward_kinematics(s.q), T[k]) <= IK_TOL and lo_ok(s.q) for k, s in enumerate(ours)]
        ok_tb = [_pose_error(rb.forward_kinematics(np.asarray(s.q)), T[k]) <= IK_TOL and lo_ok(np.asarray(s.q))
                 for k, s in enumerate(theirs)]
        out[name] = {
            "targets": count,
            "robodyn_s": t_rb,
            "robodyn_batch_s": t_batch,
            "rtb_s": t_tb,
            "robodyn_success": float(np.mean(ok_rb)),
            "robodyn_batch_success": float(np.mean(batch.success)),
            "rtb_success": float(np.mean(ok_tb)),
            "robodyn_iterations": float(np.mean([s.iterations for s in ours])),
            "rtb_iterations": float(np.mean([s.iterations for s in theirs])),
        }
    return out


# --------------------------------------------------------------------------------------
# report


def fmt(x, digits=3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{digits}g}" if abs(x) < 1000 else f"{x:,.0f}"


def machine_info() -> dict:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        cpu = platform.processor() or "?"
    info = {
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "os": platform.platform(),
        "python": platform.python_version(),
        "rustc": run_text(["rustc", "--version"]) or "not found",
        "g++": run_text(["g++", "--version"]) or "not found",
        "commit": run_text(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"]) or "uncommitted",
    }
    for mod, key in (("numpy", "numpy"), ("pinocchio", "pin"), ("robodyn", "robodyn")):
        try:
            info[key] = __import__(mod).__version__
        except Exception:
            info[key] = "not importable"
    return info


def report(args, info, robots, cpp, rust, py, skipped) -> str:
    L = [f"# robodyn vs Pinocchio, {info['date']}", ""]
    L += [
        f"- CPU: {info['cpu']}, {info['cores']} cores; {info['os']}",
        f"- Python {info['python']}, numpy {info['numpy']}, pin {info['pin']}, robodyn {info['robodyn']} (commit {info['commit']})",
        f"- {info['rustc']}; {info['g++']}",
        "",
        "## Rust vs Pinocchio C++, one call, single thread (μs)",
        "",
        f"robodyn: the fastest of criterion's samples in `cargo bench --bench dynamics`. Pinocchio: the fastest of "
        f"7 runs of {args.cpp_calls} calls over 1024 random states (`benches/pinocchio/timings.cpp`, g++ -O3 -march=native), "
        f"run before robodyn's benchmarks and again after each of their {args.rounds} round(s); each side's "
        "fastest over the runs is kept. "
        "The machine is shared and noise only adds time, so both sides are compared at their best "
        "(medians of both are in latest.json). "
        f"Ratio = robodyn / Pinocchio; goal ≤ {GOAL_RUST_ARM} for the fixed-base arms, ≤ {GOAL_RUST} for floating bases.",
        "",
        "| robot | algorithm | robodyn Rust | Pinocchio C++ | ratio | goal met |",
        "|---|---|---|---|---|---|",
    ]
    any_row = False
    for robot in robots:
        for alg in RUST_ALGORITHMS:
            r = rust.get(robot, {}).get(alg)
            c = cpp.get(robot, {}).get(CPP_NAMES[alg])
            if r is None and c is None:
                continue
            if alg in ("gravity", "jacobian_dot") and r is None:
                continue
            any_row = True
            ratio = r / c[1] if r is not None and c is not None else None
            label = {
                "jacobian": "jacobian (robodyn: tool; Pinocchio: all joints)",
                "regressor": "regressor (Pinocchio: torque_regressor)",
            }.get(alg, alg)
            met = "—" if ratio is None else ("yes" if ratio <= goal_rust(robot) else "no")
            L.append(
                f"| {robot} | {label} | {fmt(r / 1e3 if r is not None else None)} | "
                f"{fmt(c[1] / 1e3 if c is not None else None)} | {fmt(ratio, 2)} | {met} |"
            )
    if not any_row:
        L.append("| — | no Rust or C++ numbers this run | | | | |")
    L += [
        "",
        "Not quite like for like:",
        "- `jacobian`: robodyn's benchmark computes the 6×n Jacobian of the tool link (forward kinematics included); "
        "Pinocchio's `joint_jacobians` is `computeJointJacobians`, forward kinematics plus the world-frame Jacobian of "
        "every joint. A tool Jacobian needs every joint axis of its chain, so on a serial arm the work is close, but "
        "Pinocchio would still need `getFrameJacobian` (a frame shift) to give the tool's.",
        "- `jacobian_dot`: robodyn's benchmark computes J̇ (6×n) of the tool (forward kinematics and the velocity "
        "pass included); Pinocchio's `jacobians_time_variation` is `computeJointJacobiansTimeVariation`, the "
        "world-frame J and J̇ of every joint, from which `getFrameJacobianTimeVariation` reads a frame's.",
        "- `forward_kinematics`: both place every joint frame (Pinocchio's `forwardKinematics`, robodyn's "
        "`joint_poses`); link frames are a separate robodyn benchmark, `link_poses`.",
        "- `crba`: Pinocchio fills the upper triangle of H only; robodyn returns H full and symmetric.",
        "- `regressor`: both fill the n×10n joint-torque regressor Y(q, q̇, q̈) (Pinocchio's "
        "`computeJointTorqueRegressor`, robodyn's `regressor_into`), forward kinematics included.",
        "- States: Pinocchio's binary draws q in [-1, 1] and v, a uniform in [-1, 1]; robodyn's benchmark draws its own.",
        "",
        "Where one-call CRBA stands. robodyn's CRBA is the local-frame form (Fᵢ = I^cᵢSᵢ carried up the ancestors "
        "by λXⱼ*, each entry of H filled once): n(n−1)/2 force transforms and n−1 inertia transforms. Across a "
        "joint whose rotation keeps a coordinate axis they are 2×2 plane rotations, about 24 and 60 multiplies "
        "and adds instead of 42 and 140: an unrotated placement (every joint of the Talos arm), a placement "
        "turned about the joint's own axis (the UR5's shoulder-lift and first wrist joints, rpy 0 π/2 0 about y), "
        "or a quarter turn that exchanges the joint's z with another axis (the Panda's joints 2 to 7, rpy ±π/2 0 "
        "0; read as exact quarter turns, their cosines 0 rather than 6e-17). The AVX2 copy computes with fused "
        "multiply-adds, as Pinocchio's -march=native build does, and the joints' sines and cosines four at a "
        "time. Two columns walk up together wherever joint i − 1 is the parent or a leaf sibling of joint i, so "
        "each transform's rotation shape and each joint's kind is matched once for both forces, which stay in "
        "registers. Callgrind, AVX2 path, instructions per call: UR5 2,352, Panda 4,438, Talos arm 2,747, the "
        "walk storing the entries of H without bounds checks (with them: 2,458, 4,673, 2,868; column by column, "
        "with the earlier finiteness check: 2,727, 5,252, 3,265; with the sines and cosines of the six and seven "
        "joints one at a time: 2,944 and 3,545; before the own-axis and quarter-turn shapes: 3,102, 5,683, 3,501; "
        "unfused: 3,442, 6,719, 3,816). Pinocchio's `crba` (4.1; its default, local convention, moves each "
        "joint's whole block of subtree forces to the parent at once), built with -march=haswell for the same "
        "count (`benches/pinocchio/build.sh`, callgrind over 10 and 20 calls a timing run): 4,633, 7,520 and "
        "5,629 instructions. robodyn thus runs 41–51 % fewer instructions than Pinocchio's build for the same "
        "CPU. In time it takes 0.40–0.48 of Pinocchio's -march=native build on the AMD host of 2026-12-23 "
        "(0.38–0.51 there in a run before the unchecked stores) and took 0.63–0.71 on the Xeon of 2026-12-15, "
        "where that build uses AVX-512 (robodyn's copies stop at AVX2 + FMA). Of robodyn's count with the checked "
        "stores (UR5 / Panda / Talos arm), the composite inertias take 637 / 1,196 / 786 (127–150 a joint, the "
        "add included), the walk 671 / 1,654 / 877 (42–47 a (joint, ancestor) pair: 15 on the UR5, 35 on the "
        "Panda, whose nine joints include two fingers on the hand), the rest (poses, sines and cosines, the "
        "diagonal, the checks of q and H) 1,150 / 1,823 / 1,205. A base-frame form (joint poses, each body's "
        "inertia rotated to the base frame four joints per vector, subtree sums, Hⱼᵢ as 6-vector dot products) "
        "gives the same H but took 7,209 instructions on the Panda, gathering the joints into vector lanes "
        "costing more than the force transforms it saves. Carrying a whole subtree's forces across each joint at "
        "once (Pinocchio's order: the columns independent, each joint's shape and kind matched once) took 5–11 % "
        "more time than the paired walk on the AMD host (fastest of 100 runs of 2,000 calls: UR5 142 against 128 "
        "ns, Panda 252 against 239 ns, Talos arm 165 against 154 ns), the forces passing through memory between "
        "joints.",
        "",
        "## Rust, many states: time per state on one thread (μs)",
        "",
        "robodyn: `<algorithm>_batch/<robot>`, `robodyn::batch` on 60 states, four states per kernel call "
        "(SIMD across states), "
        "fastest sample. Pinocchio C++: one call, as above (its wheel has no batched kernels). "
        "Multiply by the cores for a machine's throughput.",
        "",
        f"Goal: ratio ≤ {GOAL_RUST_BATCH_ARM} for the fixed-base arms, ≤ {GOAL_RUST_BATCH} for floating bases.",
        "",
        "| robot | algorithm | robodyn batched, per state | robodyn one call | Pinocchio C++ one call | ratio to Pinocchio | goal met |",
        "|---|---|---|---|---|---|---|",
    ]
    any_row = False
    for robot in robots:
        for alg in RUST_BATCHED:
            b = rust.get(robot, {}).get(f"{alg}_batch")
            if b is None:
                continue
            any_row = True
            r = rust.get(robot, {}).get(alg)
            c = cpp.get(robot, {}).get(CPP_NAMES[alg])
            ratio = b / c[1] if c is not None else None
            met = "—" if ratio is None else ("yes" if ratio <= goal_rust(robot, batch=True) else "no")
            L.append(
                f"| {robot} | {alg} | {fmt(b / 1e3)} | {fmt(r / 1e3 if r is not None else None)} | "
                f"{fmt(c[1] / 1e3 if c is not None else None)} | {fmt(ratio, 2)} | {met} |"
            )
    if not any_row:
        L.append("| — | no batched Rust numbers this run | | | | |")
    L += [
        "",
        f"## Python, one call (μs): the fastest of 60 interleaved repeats of about 5 ms; goal ratio ≤ {GOAL_PY_CALL}",
        "",
        "Overhead: the Python call's time less the same kernel's one-call time in this run (robodyn: "
        "criterion, the fastest sample; pin: the C++ harness, the fastest run); `out=` rows write into "
        "a preallocated array.",
        "",
        "| robot | algorithm | robodyn | pin | ratio | goal met | robodyn overhead | pin overhead | rel. difference of results |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    any_row = False
    for robot in robots:
        for alg in dict.fromkeys(py.get("call_order", PY_ALGORITHMS) + list(FLOATING_PY)):
            t = py["call"].get(robot, {}).get(alg)
            if not t:
                continue
            any_row = True
            ratio = t["robodyn"] / t["pin"]
            d = py["agreement"].get(robot, {}).get(alg)
            kernel = alg.split(" ")[0]
            r = rust.get(robot, {}).get(kernel)
            c = cpp.get(robot, {}).get(CPP_NAMES.get(kernel, ""))
            over_rb = fmt(t["robodyn"] * 1e6 - r / 1e3) if r is not None else "—"
            over_pin = fmt(t["pin"] * 1e6 - c[1] / 1e3) if c is not None and kernel not in ("jacobian", "forward_kinematics") else "—"
            L.append(
                f"| {robot} | {alg} | {fmt(t['robodyn'] * 1e6)} | {fmt(t['pin'] * 1e6)} | {fmt(ratio, 2)} | "
                f"{'yes' if ratio <= GOAL_PY_CALL else 'no'} | {over_rb} | {over_pin} | {'—' if d is None else f'{d:.1e}'} |"
            )
    if not any_row:
        L.append("| — | no Python numbers this run | | | | | | | |")
    L += [
        "",
        "robodyn's `mass_matrix` returns a new full symmetric array; `pin.crba` returns Pinocchio's `data.M`, "
        "upper triangle filled.",
        "",
        f"## Python, a batch of {args.batch} states (ms); goal speed-up ≥ {GOAL_PY_BATCH:g}×",
        "",
        "robodyn: one batched call on (N, n) arrays. pin: a Python loop over `pin.rnea` / `pin.crba` / `pin.aba`, "
        "each result stored in a preallocated array. The two interleaved, each the fastest of its runs.",
        "",
        "| robot | algorithm | robodyn batched | pin loop | speed-up | goal met | robodyn states/s |",
        "|---|---|---|---|---|---|---|",
    ]
    any_row = False
    for robot in robots:
        for alg in PY_BATCHED:
            t = py["batch"].get(robot, {}).get(alg)
            if not t:
                continue
            any_row = True
            sp = t["pin"] / t["robodyn"]
            L.append(
                f"| {robot} | {alg} | {fmt(t['robodyn'] * 1e3)} | {fmt(t['pin'] * 1e3)} | {fmt(sp, 3)}× | "
                f"{'yes' if sp >= GOAL_PY_BATCH else 'no'} | {args.batch / t['robodyn']:,.0f} |"
            )
    if not any_row:
        L.append("| — | no batch numbers this run | | | | | |")
    if py.get("rtb"):
        rt = py["rtb"]
        L += [
            "",
            f"## Reference: Robotics Toolbox for Python {rt.get('version', '?')}, Puma 560 `rne` (μs per state)",
            "",
            "| case | robodyn `models.puma560()` | rtb `Puma560().rne` | ratio |",
            "|---|---|---|---|",
        ]
        c = rt.get("call", {})
        if c:
            r = c.get("robodyn")
            L.append(f"| one call | {fmt(r * 1e6 if r else None)} | {fmt(c['rtb'] * 1e6)} | {fmt(r / c['rtb'] if r else None, 2)} |")
        b = rt.get("batch_per_state", {})
        if b:
            r = b.get("robodyn")
            L.append(
                f"| batch (robodyn batched, rtb loop) | {fmt(r * 1e6 if r else None)} | {fmt(b['rtb'] * 1e6)} | "
                f"{fmt(r / b['rtb'] if r else None, 2)} |"
            )
        L.append("")
        L.append("rtb's Puma 560 includes friction and motor inertia; the row is for scale, not a like-for-like race.")
    if py.get("ik"):
        L += [
            "",
            f"## Inverse kinematics against the Robotics Toolbox's `ik_LM` (same targets, reached to {IK_TOL:g} within the limits)",
            "",
            "| robot | targets | robodyn µs/solve | rtb `ETS.ik_LM` µs/solve | ratio | goal ≤ 0.5× | robodyn reached | rtb reached | "
            "robodyn batched µs/solve (all cores) | mean iterations robodyn / rtb |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for robot, r in py["ik"].items():
            ratio = r["robodyn_s"] / r["rtb_s"]
            L.append(
                f"| {robot} | {r['targets']} | {fmt(r['robodyn_s'] * 1e6)} | {fmt(r['rtb_s'] * 1e6)} | {fmt(ratio, 2)}× | "
                f"{'yes' if ratio <= 0.5 else 'no'} | {100 * r['robodyn_success']:.1f} % | {100 * r['rtb_success']:.1f} % | "
                f"{fmt(r['robodyn_batch_s'] * 1e6)} | {r['robodyn_iterations']:.0f} / {r['rtb_iterations']:.0f} |"
            )
        L.append("")
        L.append("Both from `q0 = None` with their default restarts; rtb's `tol` (on ½ eᵀe) is set to the same "
                 "residual. robodyn's one-by-one time includes the Python call.")
    if skipped:
        L += ["", "## Skipped or missing", ""] + [f"- {s}" for s in skipped]
    L.append("")
    return "\n".join(L)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", nargs="+", default=["ur5", "panda", "talos_left_arm"], choices=sorted(URDFS))
    ap.add_argument("--pinocchio-bench", default=str(REPO / "benches" / "pinocchio"),
                    help="directory with build.sh, export_model.py and timings.cpp (default benches/pinocchio)")
    ap.add_argument("--cpp-calls", type=int, default=100000, help="calls per timing run of the C++ binary")
    ap.add_argument("--batch", type=int, default=10000, help="states in the Python batch section")
    ap.add_argument("--criterion-args", default="", help="extra arguments for criterion, e.g. '--measurement-time 3'")
    ap.add_argument("--reuse-rust", action="store_true", help="read existing criterion results, do not run cargo bench")
    ap.add_argument("--rounds", type=int, default=1,
                    help="rounds of robodyn's benchmarks, each followed by Pinocchio's; each timing is the fastest "
                    "over the rounds, so that both sides meet the host's fast and slow phases alike")
    ap.add_argument("--skip-cpp", action="store_true")
    ap.add_argument("--skip-rust", action="store_true")
    ap.add_argument("--skip-python", action="store_true")
    ap.add_argument("--quick", action="store_true", help="fewer timing repeats (a smoke run)")
    ap.add_argument("--out", default=str(REPO / "benches" / "results" / "latest.md"))
    args = ap.parse_args(argv)

    skipped: list[str] = []
    urdf_dir = robots_dir()
    if urdf_dir is None:
        skipped.append(
            "example-robot-data's URDFs not found: pip install example-robot-data (or set ROBODYN_URDF_DIR)."
        )
    else:
        note(f"URDFs from {urdf_dir}")
    if args.rounds < 1 or (args.reuse_rust and args.rounds != 1):
        ap.error(f"--rounds: expected at least 1 (and 1 with --reuse-rust), received {args.rounds}")
    cpp = cpp_timings(args, args.robots, urdf_dir, skipped)
    rust: dict = {}
    for k in range(args.rounds):
        if k:
            note(f"round {k + 1} of {args.rounds}")
        this_round = rust_timings(args, args.robots, urdf_dir, skipped if k == 0 else [])
        for robot, row in this_round.items():
            kept = rust.setdefault(robot, {})
            for key, ns in row.items():
                kept[key] = min(kept.get(key, ns), ns)
        if cpp and this_round and not args.reuse_rust:
            # The host's speed drifts over the minutes the Rust benchmarks take: Pinocchio
            # runs again after each round, and each of its timings is the fastest of the runs.
            again = cpp_timings(args, args.robots, urdf_dir, [])
            for robot, rows in again.items():
                for alg, (median, best) in rows.items():
                    old = cpp.setdefault(robot, {}).get(alg, (median, best))
                    cpp[robot][alg] = (min(old[0], median), min(old[1], best))
    py = python_timings(args, args.robots, urdf_dir, skipped)
    info = machine_info()
    text = report(args, info, args.robots, cpp, rust, py, skipped)
    print(text)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    raw = {"machine": info, "robots": args.robots, "cpp_ns": cpp, "rust_ns": rust, "python_s": py, "skipped": skipped}
    out.with_suffix(".json").write_text(json.dumps(raw, indent=2, default=str) + "\n")
    note(f"wrote {out} and {out.with_suffix('.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
