"""Pictures: rendered with the Agg backend to files; checked by shape, content and the
number of artists, never by pixels."""

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

from robodyn import Robot, SimulationResult, control, models, trajectory  # noqa: E402

TREE_URDF = """<robot name="tree">
  <link name="base"/>
  <link name="trunk"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="left"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="right"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="hand"/>
  <joint name="j0" type="revolute"><parent link="base"/><child link="trunk"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="jl" type="revolute"><parent link="trunk"/><child link="left"/><origin xyz="0 0.3 0.2"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="jr" type="prismatic"><parent link="trunk"/><child link="right"/><origin xyz="0 -0.3 0.2"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <joint name="fix" type="fixed"><parent link="left"/><child link="hand"/><origin xyz="0 0 0.4"/></joint>
</robot>"""


def rendered(fig, path):
    fig.savefig(path)
    image = matplotlib.image.imread(path)
    plt.close(fig)
    return image


def assert_picture(image, min_shape=(100, 100)):
    assert image.ndim == 3 and image.shape[0] >= min_shape[0] and image.shape[1] >= min_shape[1]
    # Not blank: more than one colour, and a good share of non-white pixels.
    rgb = image[..., :3]
    assert np.unique(rgb.reshape(-1, 3), axis=0).shape[0] > 10
    assert (rgb.min(axis=2) < 0.9).mean() > 0.005


@pytest.mark.parametrize("name", ["two_link", "puma560", "stanford", "panda", "cart_pendulum"])
def test_robot_plot_draws_one_line_per_joint_link_and_axis(name, tmp_path):
    robot = models.by_name(name)
    q = np.linspace(0.1, 0.6, robot.n)
    ax = robot.plot(q)
    moving_links = sum(1 for j in robot._skeleton(q)[4] if j is not None)
    assert len(ax.lines) == robot.n + moving_links + robot.n  # joint segments, link segments, joint axes
    assert len(ax.collections) == len(robot.link_names)  # one arrow set per link frame
    assert_picture(rendered(ax.figure, tmp_path / "robot.png"))


def test_robot_plot_of_a_two_link_arm_puts_the_tip_where_forward_kinematics_does():
    robot = models.two_link()
    q = np.array([0.3, 0.9])
    ax = robot.plot(q, frames=False, joint_axes=False)
    ends = np.array([line.get_data_3d() for line in ax.lines])  # (lines, 3, 2)
    tip = robot.forward_kinematics(q)[:3, 3]
    assert min(np.linalg.norm(ends[:, :, 1] - tip, axis=1)) < 1e-12
    assert len(ax.lines) == 4 and len(ax.collections) == 0
    plt.close(ax.figure)


def test_robot_plot_of_a_urdf_tree(tmp_path):
    robot = Robot.from_urdf_string(TREE_URDF, tip="hand")
    q = np.array([0.4, 0.5, 0.1])
    out = tmp_path / "tree.png"
    ax = robot.plot(q, filename=out)
    assert out.stat().st_size > 0
    assert len(ax.lines) == 3 + sum(1 for j in robot._skeleton(q)[4] if j is not None) + 3
    assert len(ax.collections) == len(robot.link_names)
    # Both branches hang from the trunk: their segments start at the trunk's frame.
    poses = robot.link_poses(q)
    trunk = poses[robot.link_names.index("trunk")][:3, 3]
    starts = [np.array(line.get_data_3d())[:, 0] for line in ax.lines[:3]]
    assert np.allclose(starts[1], trunk) and np.allclose(starts[2], trunk)
    assert_picture(rendered(ax.figure, tmp_path / "tree2.png"))


def test_robot_plot_into_given_axes_and_errors():
    robot = models.puma560()
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    assert robot.plot(np.zeros(6), ax) is ax
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\), got \(5,\)"):
        robot.plot(np.zeros(5))
    with pytest.raises(ValueError, match="ax: expected a 3-D axes"):
        robot.plot(np.zeros(6), fig.add_subplot(2, 2, 1))
    plt.close("all")


def simulated(duration=0.5):
    robot = models.two_link()
    traj = trajectory.quintic([0.0, 0.0], [1.0, -0.5], duration)
    ctrl = control.ComputedTorque(robot, traj, kp=50.0, kd=10.0)
    res = robot.simulate([0.1, 0.0], [0.0, 0.0], duration, dt=0.01, torque=ctrl, method="rk4")
    return robot, traj, res


def test_result_plot_draws_q_qd_tau_and_the_tracking_error(tmp_path):
    robot, traj, res = simulated()
    assert isinstance(res, SimulationResult)
    fig = res.plot()
    assert len(fig.axes) == 3 and all(len(ax.lines) == robot.n for ax in fig.axes)
    np.testing.assert_array_equal(fig.axes[2].lines[1].get_ydata(), res.tau[:, 1])
    assert_picture(rendered(fig, tmp_path / "result.png"))
    fig = res.plot(traj, filename=tmp_path / "tracking.png")
    assert len(fig.axes) == 4
    q_ref = traj.sample(res.t)[0]
    np.testing.assert_allclose(fig.axes[3].lines[0].get_ydata(), q_ref[:, 0] - res.q[:, 0])
    # The controller starts 0.1 rad off and converges: the error shrinks.
    err = np.abs(fig.axes[3].lines[0].get_ydata())
    assert err[-1] < 0.2 * err[0]
    assert_picture(matplotlib.image.imread(tmp_path / "tracking.png"))
    plt.close("all")
    with pytest.raises(ValueError, match=r"reference: expected reference positions of shape \(51, 2\)"):
        res.plot(np.zeros((3, 2)))


def test_animate_saves_a_gif_with_one_frame_per_sample(tmp_path):
    pytest.importorskip("PIL")
    from PIL import Image

    robot, _, res = simulated(0.2)
    out = tmp_path / "arm.gif"
    anim = robot.animate(res, out, every=5)
    assert out.stat().st_size > 0
    with Image.open(out) as gif:
        assert gif.n_frames == len(range(0, len(res.t), 5))
        assert gif.size[0] >= 100 and gif.size[1] >= 100
    assert anim is not None
    plt.close("all")
    with pytest.raises(ValueError, match=r"result: expected configurations of shape \(N, 2\)"):
        robot.animate(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="filename: expected a \".gif\" or \".mp4\" file"):
        robot.animate(res, tmp_path / "arm.avi")
    with pytest.raises(ValueError, match="every: expected a positive integer"):
        robot.animate(res, every=0)
    plt.close("all")


def test_demo_saves_a_picture_and_names_it(tmp_path):
    import subprocess
    import sys

    path = tmp_path / "demo.png"
    out = subprocess.run(
        [sys.executable, "-m", "robodyn", "demo", "--picture", str(path)], capture_output=True, text=True, check=True, timeout=300
    ).stdout
    assert f"saved to {path}" in out
    assert_picture(matplotlib.image.imread(path), min_shape=(400, 900))
    out = subprocess.run([sys.executable, "-m", "robodyn", "demo", "--picture", "none"], capture_output=True, text=True, check=True, timeout=300).stdout
    assert "saved to" not in out
