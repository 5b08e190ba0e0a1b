#!/usr/bin/env python3
"""robodyn against MuJoCo on MuJoCo's own models (dm_control's suite).

    python benches/mujoco_compare.py [--models acrobot cheetah ...] [--repeat 7] [--pinocchio]

For each model (loaded with `Robot.from_mujoco`, MuJoCo's contacts, constraints, passive
forces and actuators disabled, one thread on both sides, the same random state):

The models: dm_control's suite models made of hinges and slides, its humanoid, quadruped
(without the ball of its fetch task) and CMU humanoid on their free joints (`FLOATING`:
robodyn's step Jacobians are then `mujoco_step_derivatives`, in MuJoCo's coordinates), and
two larger hinge-only walkers of dm_control's locomotion package (`LOCOMOTION`).

1. the Jacobians of one semi-implicit Euler step (dt = the model's timestep): robodyn's
   analytical `step_derivatives(q, v, tau, dt, "euler")` against `mujoco.mjd_transitionFD`
   (forward differences, eps = 1e-6, MuJoCo's integrator set to Euler), which gives A and
   B (B with respect to ctrl; the actuators' torque at a random ctrl is applied as
   qfrc_applied with actuation disabled, so that τ is constant over the step on both sides);
2. one call of inverse dynamics: robodyn's `inverse_dynamics(q, v, a)` against
   `mj_kinematics + mj_comPos + mj_comVel + mj_rne` (everything from qpos, as robodyn does);
3. one call of the mass matrix: robodyn's `mass_matrix(q)` against
   `mj_kinematics + mj_comPos + mj_crb + mj_fullM`.

Times are the fastest of `--repeat` repeats of the mean over a batch of calls, both sides
called from Python. The table also gives the largest difference of the step Jacobian A
relative to its largest entry (finite differences are accurate to about 1e-6).

`--pinocchio` also counts, over the MJCF files of the gymnasium and dm_control wheels that
the sweep of tests/python/test_mujoco.py loads (hinge/slide, no equality constraints), on
how many `pinocchio.buildModelFromMJCF` gives a mass matrix different (1e-9 relative) from
MuJoCo's at random states, and on how many it fails to load. It measures and asserts
nothing about speed; run it on an idle machine with a release build installed.
"""

from __future__ import annotations

import argparse
import glob
import os
import sysconfig
import timeit
import warnings

import numpy as np

SUITE = ["acrobot", "pendulum", "cartpole", "reacher", "finger", "swimmer", "hopper", "cheetah", "walker"]
# Models on a free joint (robodyn's FloatingRobot): their step Jacobians are
# `mujoco_step_derivatives`, in MuJoCo's coordinates. The quadruped's file carries a ball
# on a free joint of its own (for the fetch task): it is removed before compiling.
FLOATING = ["humanoid", "quadruped", "humanoid_CMU"]
# dm_control's dog has ball joints (not loaded yet) and fish's actuators are tendon servos.
NOT_COMPARED = ["dog", "fish"]


# Hinge-only models of dm_control's locomotion walkers (tendons and contacts left out), to
# show larger trees: the CMU humanoid's 56 hinges without its free joint, the rodent's 67.
LOCOMOTION = {
    "humanoid_CMU_V2020": "locomotion/walkers/assets/humanoid_CMU_V2020.xml",
    "rodent": "locomotion/walkers/assets/rodent.xml",
}


def suite_path(name: str) -> str:
    import dm_control

    root = os.path.dirname(dm_control.__file__)
    if name in LOCOMOTION:
        return os.path.join(root, LOCOMOTION[name])
    return os.path.join(root, "suite", f"{name}.xml")


def rigid_only(mujoco) -> int:
    bits = 0
    for n in (
        "mjDSBL_CONSTRAINT", "mjDSBL_CONTACT", "mjDSBL_LIMIT", "mjDSBL_EQUALITY", "mjDSBL_FRICTIONLOSS",
        "mjDSBL_PASSIVE", "mjDSBL_SPRING", "mjDSBL_DAMPER",
    ):
        bits |= int(getattr(mujoco.mjtDisableBit, n, 0))
    return bits


def fastest(fn, repeat: int) -> float:
    t = timeit.Timer(fn)
    n, elapsed = t.autorange()
    number = max(1, int(n * 0.05 / max(elapsed, 1e-9)))
    return min(t.repeat(repeat=repeat, number=number)) / number


def compile_model(name: str, mujoco):
    """The compiled model (the quadruped without its ball)."""
    path = suite_path(name)
    if name != "quadruped":
        return mujoco.MjModel.from_xml_path(path)
    spec = mujoco.MjSpec.from_file(path)
    for body in list(spec.bodies):
        if body.name == "ball":
            spec.delete(body)
    return spec.compile()


def bench_model(name: str, repeat: int, mujoco, robodyn) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = compile_model(name, mujoco)
        robot = robodyn.Robot.from_mujoco(model)
    floating = isinstance(robot, robodyn.FloatingRobot)
    model.opt.disableflags |= rigid_only(mujoco)
    model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_EULER)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    nv, nu = model.nv, model.nu
    qpos = model.qpos0 + rng.uniform(-0.5, 0.5, model.nq)
    if floating:
        quat = rng.standard_normal(4)
        qpos[3:7] = quat / np.linalg.norm(quat)
    qvel = rng.uniform(-1, 1, nv)
    qacc = rng.uniform(-1, 1, nv)
    ctrl = rng.uniform(-0.5, 0.5, nu)
    data.qpos[:], data.qvel[:], data.ctrl[:] = qpos, qvel, ctrl
    mujoco.mj_forward(model, data)
    # The joint torque of the actuators at this ctrl, then applied as qfrc_applied with the
    # actuators off: robodyn holds τ constant over the step, while a tendon actuator's
    # joint torque changes with q (its moment arm) and would enter MuJoCo's ∂/∂q.
    tau = data.qfrc_actuator.copy()
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
    data.qfrc_applied[:] = tau
    dt = float(model.opt.timestep)
    q, v = robot.from_mujoco_state(qpos, qvel)

    nx = 2 * nv + model.na  # MuJoCo's state has the actuators' activations after [q; v]
    A = np.zeros((nx, nx))
    B = np.zeros((nx, nu))

    def mj_step_jacobians():
        mujoco.mjd_transitionFD(model, data, 1e-6, False, A, B, None, None)

    if floating:
        # MuJoCo's coordinates (a free joint's linear velocity in world axes, its rotation
        # stepped apart from its position): robodyn's own Euler step is another map.
        qpos_now, qvel_now = data.qpos.copy(), data.qvel.copy()

        def rd_step_jacobians():
            return robot.mujoco_step_derivatives(qpos_now, qvel_now, tau, dt)
    else:

        def rd_step_jacobians():
            return robot.step_derivatives(q, v, tau, dt, "euler")

    mj_step_jacobians()
    Ad, _ = rd_step_jacobians()
    A2 = A[: 2 * nv, : 2 * nv]
    agreement = float(np.max(np.abs(Ad - A2)) / np.max(np.abs(A2)))

    result = np.zeros(nv)
    data.qacc[:] = qacc

    def mj_id():
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_comVel(model, data)
        mujoco.mj_rne(model, data, 1, result)

    M = np.zeros((nv, nv))
    try:
        mujoco.mj_fullM(model, data, M)
        full_m = lambda: mujoco.mj_fullM(model, data, M)  # noqa: E731
    except TypeError:
        full_m = lambda: mujoco.mj_fullM(model, M, data.qM)  # noqa: E731

    def mj_mass():
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_crb(model, data)
        full_m()

    return {
        "model": name,
        "nv": nv,
        "step_rd": fastest(rd_step_jacobians, repeat),
        "step_mj": fastest(mj_step_jacobians, repeat),
        "id_rd": fastest(lambda: robot.inverse_dynamics(q, v, qacc), repeat),
        "id_mj": fastest(mj_id, repeat),
        "m_rd": fastest(lambda: robot.mass_matrix(q), repeat),
        "m_mj": fastest(mj_mass, repeat),
        "agreement": agreement,
    }


def table(rows: list[dict]) -> str:
    us = 1e6
    lines = [
        "| model | nv | step Jacobians: robodyn (μs) | mjd_transitionFD (μs) | speed-up | ID: robodyn (μs) | mj_rne (μs) | H: robodyn (μs) | mj_crb + mj_fullM (μs) | max ΔA / max A |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['model']} | {r['nv']} | {r['step_rd'] * us:.2f} | {r['step_mj'] * us:.1f} | "
            f"{r['step_mj'] / r['step_rd']:.0f}× | {r['id_rd'] * us:.2f} | {r['id_mj'] * us:.2f} | "
            f"{r['m_rd'] * us:.2f} | {r['m_mj'] * us:.2f} | {r['agreement']:.1e} |"
        )
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# Pinocchio's MJCF parser against MuJoCo


def wheel_models() -> list[str]:
    site = sysconfig.get_paths()["purelib"]
    found = []
    for package in ("gymnasium", "dm_control"):
        found += glob.glob(os.path.join(site, package, "**", "*.xml"), recursive=True)
    return sorted(found)


def pinocchio_sweep(mujoco, pin) -> None:
    site = sysconfig.get_paths()["purelib"]
    free_or_ball = (int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_BALL))
    swept = loaded = differ = 0
    notes = []
    for path in wheel_models():
        rel = os.path.relpath(path, site)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                model = mujoco.MjModel.from_xml_path(path)
        except ValueError:
            continue
        if model.neq or model.nv == 0 or any(int(t) in free_or_ball for t in model.jnt_type):
            continue
        swept += 1
        try:
            pm = pin.buildModelFromMJCF(path)
        except Exception as e:  # Pinocchio's parser raises several kinds
            notes.append(f"{rel}: Pinocchio does not load it ({type(e).__name__}: {str(e).splitlines()[0][:80]})")
            continue
        names = [model.joint(j).name for j in range(model.njnt)]
        # MuJoCo joint -> (Pinocchio's q index, nq, v index); several joints of one body are
        # one JointModelComposite named after the first.
        where: dict[int, tuple[int, int, int]] = {}
        for i in range(1, pm.njoints):
            pj, pname = pm.joints[i], pm.names[i]
            if pj.shortname() == "JointModelComposite" and pname.startswith("Composite_"):
                first = names.index(pname[len("Composite_"):]) if pname[len("Composite_"):] in names else None
                if first is None:
                    continue
                for k, sub in enumerate(pj.extract().joints):
                    where[first + k] = (sub.idx_q, sub.nq, sub.idx_v)  # absolute indices
            elif pname in names:
                where[names.index(pname)] = (pj.idx_q, pj.nq, pj.idx_v)
        loaded += 1
        missing = [names[j] for j in range(model.njnt) if j not in where]
        if missing or pm.nv != model.nv:
            differ += 1
            notes.append(f"{rel}: Pinocchio's model leaves out joints {missing} (nv {pm.nv}, MuJoCo's {model.nv})")
            continue
        pd = pm.createData()
        data = mujoco.MjData(model)
        rng = np.random.default_rng(0)
        worst = 0.0
        iv = [where[j][2] for j in range(model.njnt)]
        for _ in range(3):
            qpos = rng.uniform(-1, 1, model.nq)
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            M = np.zeros((model.nv, model.nv))
            try:
                mujoco.mj_fullM(model, data, M)
            except TypeError:
                mujoco.mj_fullM(model, M, data.qM)
            qp = pin.neutral(pm)
            for j in range(model.njnt):
                iq, nq, _ = where[j]
                x = qpos[model.jnt_qposadr[j]]
                if nq == 2:  # an unbounded revolute joint: (cos, sin)
                    qp[iq], qp[iq + 1] = np.cos(x), np.sin(x)
                else:
                    qp[iq] = x
            Mp = pin.crba(pm, pd, qp)
            Mp = np.triu(Mp) + np.triu(Mp, 1).T
            Mp = Mp[np.ix_(iv, iv)]
            worst = max(worst, float(np.max(np.abs(Mp - M)) / np.max(np.abs(M))))
        if worst > 1e-9:
            differ += 1
            notes.append(f"{rel}: Pinocchio's mass matrix differs from MuJoCo's by {worst:.1e} relative")
    print(f"\nPinocchio {pin.__version__}: {swept} models swept, {loaded} loaded by buildModelFromMJCF, "
          f"{differ} with a mass matrix that differs from MuJoCo's (> 1e-9 relative)")
    for n in notes:
        print(f"- {n}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--models", nargs="*", default=SUITE + FLOATING + list(LOCOMOTION))
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--pinocchio", action="store_true", help="count Pinocchio's MJCF mismatches")
    args = parser.parse_args()
    import mujoco

    import robodyn

    robodyn.set_num_threads(1)
    rows = [bench_model(name, args.repeat, mujoco, robodyn) for name in args.models]
    print(f"robodyn {robodyn.__version__}, MuJoCo {mujoco.__version__}, one thread, fastest of {args.repeat}\n")
    print(table(rows))
    print(f"\nNot compared: {', '.join(NOT_COMPARED)} (ball joints; tendon servos).")
    if args.pinocchio:
        import pinocchio

        pinocchio_sweep(mujoco, pinocchio)


if __name__ == "__main__":
    main()
