"""The UR5e backend in dry run: command sequences, tool orientation, the safety envelope, calibration files
and the Hydra config (no hardware; ``more/robot/ur5e.py`` documents the conventions)."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from more.robot.base import PushResult
from more.robot.calibration import (
    Calibration,
    CalibrationError,
    load_calibration,
    nominal_calibration,
    save_calibration,
)
from more.robot.rotations import rotation_matrix, rotation_vector
from more.robot.safety import SafetyEnvelope, SafetyError
from more.robot.ur5e import Command, UR5eRobot
from more.world.cases import Case, CaseObject
from more.world.frame import Frame

CONF = Path(__file__).resolve().parents[1] / "conf" / "robot"


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rodrigues(axis, angle: float) -> np.ndarray:
    """Independent of the module: R = I + sin K + (1 - cos) K^2."""
    x, y, z = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def new_commands(robot: UR5eRobot, action) -> list[Command]:
    n = len(robot.commands)
    action()
    return robot.commands[n:]


def check_tool(pose: tuple, closing_yaw: float, yaw_offset: float) -> None:
    """Tool z points down and the closing axis (angle ``yaw_offset`` in the tool x-y plane) lies along
    world angle ``closing_yaw`` (either sign: the gripper is symmetric)."""
    r = rodrigues(pose[3:], np.linalg.norm(pose[3:])) if np.linalg.norm(pose[3:]) > 0 else np.eye(3)
    np.testing.assert_allclose(r[:, 2], [0, 0, -1], atol=1e-9)
    axis = r @ np.array([math.cos(yaw_offset), math.sin(yaw_offset), 0.0])
    want = np.array([math.cos(closing_yaw), math.sin(closing_yaw), 0.0])
    assert abs(abs(axis @ want) - 1.0) < 1e-9, (axis, want)


def test_push_sequence_positions_speeds_and_orientation():
    robot = UR5eRobot(dry_run=True)
    assert [c.name for c in robot.commands] == ["set_tcp", "gripper_activate"]
    assert robot.commands[0].args == ((0.0, 0.0, 0.1625, 0.0, 0.0, 0.0),)
    start, end = (0.40, -0.05), (0.46, 0.03)  # 0.1 m, diagonal
    cmds = new_commands(robot, lambda: robot.push(start, end))
    assert [c.name for c in cmds] == ["gripper_move", "move_l", "zero_ft", "move_l", "move_l", "move_l", "move_l",
                                      "move_l", "move_j"]
    assert cmds[0].args == (255, robot.gripper_fast, robot.gripper_force)  # close (fast) first
    moves = [c.args for c in cmds if c.name == "move_l"]
    want = [((0.40, -0.05, 0.21), 0.2, False), ((0.40, -0.05, 0.06), 0.2, True), ((0.40, -0.05, 0.01), 0.02, True),
            ((0.46, 0.03, 0.01), 0.02, True), ((0.46, 0.03, 0.06), 0.2, False), ((0.46, 0.03, 0.21), 0.2, False)]
    for (pose, speed, acc, guarded), (xyz, want_speed, want_guard) in zip(moves, want, strict=True):
        np.testing.assert_allclose(pose[:3], xyz, atol=1e-9, rtol=0)
        assert (speed, acc, guarded) == (want_speed, robot.acceleration, want_guard)
        check_tool(pose, math.atan2(0.08, 0.06) + math.pi / 2, 0.0)  # fingers side by side across the push
    assert moves[3][1] == robot.push_speed  # the planar leg is the slow one
    assert cmds[-1].args == (robot.home_joints, robot.joint_speed, robot.joint_acceleration)
    assert robot.push(start, end) == PushResult(True)


@pytest.mark.parametrize("yaw_offset", [0.0, math.pi / 2, -0.3])
@pytest.mark.parametrize("yaw", [0.0, 0.4, math.pi / 2, 2.5, -2.0, 3 * math.pi])
def test_grasp_sequence_and_closing_axis(yaw, yaw_offset):
    robot = UR5eRobot(dry_run=True, dry_run_holding=True, yaw_offset=yaw_offset)
    held = []
    cmds = new_commands(robot, lambda: held.append(robot.grasp((0.55, 0.1, 0.015), yaw)))
    assert held == [True]
    assert [c.name for c in cmds] == ["gripper_move", "move_l", "zero_ft", "move_l", "gripper_move", "move_l",
                                      "gripper_holding", "move_j", "gripper_holding", "gripper_move", "move_j"]
    assert cmds[0].args[0] == 0 and cmds[4].args == (255, robot.gripper_slow, robot.gripper_force)
    assert cmds[9].args[0] == 0  # release over the drop pose
    assert cmds[7].args[0] == robot.drop_joints and cmds[10].args[0] == robot.home_joints
    moves = [c.args for c in cmds if c.name == "move_l"]
    want = [((0.55, 0.1, 0.215), 0.2, False), ((0.55, 0.1, 0.015), 0.02, True), ((0.55, 0.1, 0.215), 0.2, False)]
    for (pose, speed, _, guarded), (xyz, want_speed, want_guard) in zip(moves, want, strict=True):
        np.testing.assert_allclose(pose[:3], xyz, atol=1e-9, rtol=0)
        assert (speed, guarded) == (want_speed, want_guard)
        check_tool(pose, yaw, yaw_offset)


def test_grasp_not_holding_skips_the_drop():
    robot = UR5eRobot(dry_run=True)  # dry_run_holding defaults to False
    held = []
    cmds = new_commands(robot, lambda: held.append(robot.grasp((0.5, 0.0, 0.02), 0.0)))
    assert held == [False]
    assert [c.name for c in cmds][-3:] == ["gripper_holding", "gripper_move", "move_j"]
    assert robot.drop_joints not in [c.args[0] for c in cmds if c.name == "move_j"]


@pytest.mark.parametrize("action, field", [
    (lambda r: r.push((0.5, 0.35), (0.5, 0.40)), "robot.envelope.y"),
    (lambda r: r.push((0.4, 0.0), (0.6, 0.0)), "robot.envelope.max_push"),
    (lambda r: r.grasp((0.5, 0.0, -0.01), 0.0), "robot.envelope.z"),
    (lambda r: r.grasp((0.5, 0.0, 0.15), 0.0), "robot.envelope.z"),  # the point is fine, its approach is not
    (lambda r: r.grasp((0.9, 0.0, 0.02), 0.0), "robot.envelope.x"),
    (lambda r: r.grasp((0.5, 0.0, 0.02), math.nan), "yaw"),
])
def test_refused_commands_execute_nothing(action, field):
    robot = UR5eRobot(dry_run=True, dry_run_holding=True)
    before = list(robot.commands)
    with pytest.raises(SafetyError, match=field.replace(".", r"\.")):
        action(robot)
    assert robot.commands == before


@pytest.mark.parametrize("name", ["speed", "push_speed", "grasp_speed"])
def test_speed_above_the_envelope_is_refused(name):
    with pytest.raises(SafetyError, match=r"max_speed"):
        UR5eRobot(dry_run=True, **{name: 0.3})
    robot = UR5eRobot(dry_run=True)
    before = list(robot.commands)
    setattr(robot, name, 0.5)
    for action in (lambda: robot.push((0.4, 0.0), (0.5, 0.0)), lambda: robot.grasp((0.5, 0.0, 0.02), 0.0)):
        with pytest.raises(SafetyError, match=rf"robot\.{name}.*max_speed"):
            action()
    assert robot.commands == before
    with pytest.raises(SafetyError, match=r"max_acceleration"):
        UR5eRobot(dry_run=True, acceleration=2.0)
    with pytest.raises(SafetyError, match=r"joint_speed"):
        UR5eRobot(dry_run=True, joint_speed=3.0)


def test_dry_run_observe_reset_close_and_echo(capsys):
    robot = UR5eRobot(dry_run=True, echo=True)
    frame = robot.observe()
    assert isinstance(frame, Frame) and robot.commands[-1] == Command("capture")
    assert frame.rgb.shape == (720, 1280, 3) and frame.rgb.dtype == np.uint8 and not frame.rgb.any()
    assert frame.depth.dtype == np.float32
    np.testing.assert_allclose(frame.depth, 0.7, atol=1e-6)  # straight down onto the table
    np.testing.assert_allclose(frame.world_from_camera, nominal_calibration().matrix)
    case = Case((CaseObject("cube", (0, 0, 1), (0.5, 0.0, 0.025), (0, 0, 0)),), name="test01")
    robot.reset(case, seed=3)
    assert robot.commands[-2].name == "move_j" and robot.commands[-1] == Command("prompt", ("lay out case test01",))
    robot.close()
    robot.close()
    assert [c.name for c in robot.commands].count("close") == 1
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == len(robot.commands) and "lay out case test01" in lines[-2]
    assert "rtde_control" not in sys.modules and "pyrealsense2" not in sys.modules


def test_dry_run_depth_follows_a_tilted_calibration(tmp_path):
    tilt = rodrigues([1.0, 0.0, 0.0], 0.35)
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = np.array(nominal_calibration().matrix)[:3, :3] @ tilt, (0.5, 0.1, 0.6)
    path = tmp_path / "tilted.yaml"
    save_calibration(Calibration(tuple(map(tuple, m)), nominal_calibration().intrinsics), path)
    frame = UR5eRobot(dry_run=True, calibration=str(path)).observe()
    i = frame.intrinsics
    v, u = np.nonzero(frame.depth > 0)
    z = frame.depth[v, u].astype(float)
    cam = np.stack([(u - i.cx) * z / i.fx, (v - i.cy) * z / i.fy, z], axis=-1)
    world = cam @ m[:3, :3].T + m[:3, 3]
    np.testing.assert_allclose(world[:, 2], 0.0, atol=2e-6)  # every pixel lands on the table


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_calibration_round_trip(tmp_path, suffix):
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rodrigues([0.2, -0.4, 1.0], 2.9), (0.51234567891, -0.0123, 0.71)
    cal = Calibration(tuple(map(tuple, m)), nominal_calibration().intrinsics, 0.000999)
    path = tmp_path / f"calib{suffix}"
    save_calibration(cal, path)
    assert load_calibration(path) == cal
    bare = Calibration(cal.world_from_camera)
    save_calibration(bare, path)
    assert load_calibration(path) == bare


def test_example_calibration_is_the_nominal_pose():
    example = load_calibration(CONF / "calibration_example.yaml")
    nominal = nominal_calibration()
    np.testing.assert_allclose(example.matrix, nominal.matrix, atol=1e-12)
    assert example.intrinsics == nominal.intrinsics and example.depth_scale is None


@pytest.mark.parametrize("text, field", [
    ("world_from_camera: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "world_from_camera must be a 4x4 matrix"),
    ("world_from_camera: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]", "last row 0 0 0 1"),
    ("world_from_camera: [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]", "rotation"),
    ("world_from_camera: [[1, 0, 0, a], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]", "world_from_camera"),
    ("intrinsics: {width: 4, height: 3, fx: 1, fy: 1, cx: 1, cy: 1}", "world_from_camera is missing"),
    ("- 1\n- 2", "world_from_camera is missing"),
    ("world_from_camera: &I [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n"
     "intrinsics: {width: 4, height: 3, fx: -1, fy: 1, cx: 1, cy: 1}", "intrinsics.fx"),
    ("world_from_camera: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n"
     "intrinsics: {width: 4.5, height: 3, fx: 1, fy: 1, cx: 1, cy: 1}", "intrinsics.width"),
    ("world_from_camera: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n"
     "intrinsics: {width: 4, height: 3, fx: 1}", "intrinsics must be"),
    ("world_from_camera: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\ndepth_scale: 0", "depth_scale"),
    ("world_from_camera: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\nintrinsic: {}", "intrinsic"),
    ("world_from_camera: [1, 2", "not valid YAML"),
])
def test_malformed_calibration_names_file_and_field(tmp_path, text, field):
    path = tmp_path / "calib.yaml"
    path.write_text(text)
    with pytest.raises(CalibrationError) as info:
        load_calibration(path)
    assert str(path) in str(info.value) and field in str(info.value)
    assert isinstance(info.value, ValueError)
    with pytest.raises(CalibrationError, match="calib.yaml"):
        UR5eRobot(dry_run=True, calibration=str(path))


def test_from_hydra_config():
    cfg = OmegaConf.load(CONF / "ur5e.yaml")
    robot = instantiate(cfg)
    assert isinstance(robot, UR5eRobot) and robot.dry_run is True
    assert robot.envelope == SafetyEnvelope(x=(0.17, 0.83), y=(-0.33, 0.33), z=(0.002, 0.30), max_push=0.12,
                                            max_speed=0.25, max_acceleration=1.2, push_z=0.01)
    assert robot.home_joints == tuple(cfg.home_joints) and isinstance(robot.home_joints, tuple)
    assert robot.push((0.4, 0.0), (0.5, 0.0)).executed
    # the envelope as a plain mapping, with ListConfig or list ranges
    node = OmegaConf.create({k: v for k, v in OmegaConf.to_container(cfg.envelope).items() if k != "_target_"})
    for env in (node, cfg.envelope, {"x": [0.3, 0.7], "push_z": 0.02}, {"y": (-0.2, 0.2)}):
        r = UR5eRobot(envelope=env)
        assert isinstance(r.envelope, SafetyEnvelope) and isinstance(r.envelope.x, tuple)
    assert UR5eRobot(envelope={"x": [0.3, 0.7], "push_z": 0.02}).envelope.x == (0.3, 0.7)


def test_rotation_vector_known_rotations():
    np.testing.assert_allclose(rotation_vector(np.eye(3)), 0.0, atol=1e-15)
    rx = rotation_vector(np.diag([1.0, -1.0, -1.0]))  # 180 deg about x (the tool pointing down)
    np.testing.assert_allclose(np.abs(rx), [math.pi, 0, 0], atol=1e-12)
    np.testing.assert_allclose(rotation_vector(rot_z(0.7)), [0, 0, 0.7], atol=1e-12)
    np.testing.assert_allclose(rotation_vector(rot_z(-2.0)), [0, 0, -2.0], atol=1e-12)
    rng = np.random.default_rng(0)
    for angle in [1e-9, 0.3, math.pi / 2, 2.0, math.pi - 1e-7, math.pi]:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        rv = rotation_vector(rodrigues(axis, angle))
        assert abs(np.linalg.norm(rv) - angle) < 1e-8
        np.testing.assert_allclose(rodrigues(rv, np.linalg.norm(rv)) if angle > 0 else np.eye(3),
                                   rodrigues(axis, angle), atol=1e-8)
        np.testing.assert_allclose(rotation_matrix(rv), rodrigues(axis, angle), atol=1e-8)


@pytest.mark.skipif(all(importlib.util.find_spec(m) for m in ("rtde_control", "rtde_receive", "pyrealsense2")),
                    reason="ur_rtde and pyrealsense2 are installed")
def test_real_mode_without_packages_says_how_to_install():
    with pytest.raises(ImportError, match=r"\.\[robot\]"):
        UR5eRobot(dry_run=False, host="127.0.0.1")


def test_command_records_are_small_frozen_values():
    cmd = Command("move_l", ((0.5, 0.0, 0.21, math.pi, 0.0, 0.0), 0.2, 0.5, False))
    assert cmd == Command("move_l", ((0.5, 0.0, 0.21, math.pi, 0.0, 0.0), 0.2, 0.5, False))
    assert str(cmd).startswith("move_l (0.5, 0.0, 0.21, 3.141593")
    with pytest.raises(AttributeError):
        cmd.name = "x"  # type: ignore[misc]
    json.dumps([c.name for c in UR5eRobot().commands])
