"""A real UR5e (``ur_rtde``) with a Robotiq 2F-85 (URCap socket, port 63352) and a fixed RealSense D455.

Frames and units: metres, radians; world = robot base frame (z up, table top z = 0). Tool poses are
``[x, y, z, rx, ry, rz]`` of the **fingertip centre** (the controller TCP is set ``tcp_offset`` m along
the flange z axis), rotation as a rotation vector; the tool z axis points down.

Yaw. ``grasp(yaw)``: the closing axis (the line the fingers travel on) is at world angle ``yaw`` from +x
towards +y, taken modulo pi (the gripper is symmetric; this keeps the wrist near its middle). ``push``: the
closed fingers sit side by side *across* the push, i.e. the closing axis is at ``atan2(dy, dx) + pi/2``
(docs/REFERENCE.md §5 PUSH step 2). A closing axis at ``a`` means the tool rotation
``Rz(a + yaw_offset) @ diag(1, -1, -1)``: ``yaw_offset`` is the closing axis' angle in the tool's own x-y
plane (0: the fingers close along tool x; pi/2: along tool y). Check it by jogging before real grasps.

Safety: a primitive computes its whole path first and checks every waypoint and speed against the
``SafetyEnvelope``; a refusal raises ``SafetyError`` before anything is sent or recorded. Home and drop
are joint poses taught on the pendant (outside the box by design: out of view / off the table), their
joint speed capped by ``MAX_JOINT_SPEED``.

``dry_run=True`` touches no hardware and imports neither ``ur_rtde`` nor ``pyrealsense2``. Every command
is appended to ``commands`` as ``Command(name, args)`` (in real mode too) and printed when ``echo``:
``set_tcp (offset6,)``, ``move_l (pose6, speed, acceleration, guarded)``, ``move_j (q6, speed,
acceleration)``, ``zero_ft ()``, ``gripper_activate ()``, ``gripper_move (position, speed, force)``
(Robotiq units 0-255, 255 = closed), ``gripper_holding ()``, ``capture ()``, ``prompt (text,)``, ``close ()``.
Real arm: ``robot.dry_run=false robot.host=<ip> robot.calibration=<file>``.
"""

from __future__ import annotations

import logging
import math
import socket
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from more.robot.base import PushResult
from more.robot.calibration import CalibrationError, load_calibration, nominal_calibration
from more.robot.rotations import rotation_vector
from more.robot.safety import SafetyEnvelope, SafetyError
from more.world.camera import Intrinsics
from more.world.frame import Frame

if TYPE_CHECKING:
    from more.world.cases import Case

MAX_JOINT_SPEED, MAX_JOINT_ACCELERATION = 1.05, 1.4  # rad/s, rad/s^2: joint paths are not box-checked
INSTALL_HINT = "the real UR5e backend needs ur_rtde and pyrealsense2: pip install -e '.[robot]'"
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Command:
    """One command sent (dry run: that would be sent): ``name`` and ``args`` (module docstring)."""

    name: str
    args: tuple = ()

    def __str__(self) -> str:
        fmt = [str(tuple(round(v, 6) for v in a)) if isinstance(a, tuple) else repr(a) for a in self.args]
        return f"{self.name} {', '.join(fmt)}".rstrip()


def _wrap(a: float, period: float = 2 * math.pi) -> float:
    """``a`` into [-period/2, period/2)."""
    return (a + period / 2) % period - period / 2


Leg = tuple[str, tuple[float, float, float], float, bool]  # name, fingertip xyz (m), speed (m/s), force-guarded


class UR5eRobot:
    """``Robot`` on a UR5e + Robotiq 2F-85 + RealSense D455 (conventions in the module docstring).

    Speeds m/s (``speed`` transit, ``push_speed`` the planar push leg, ``grasp_speed`` the last descents),
    ``acceleration`` m/s^2, joint speeds rad/s, joint poses rad; heights metres above the leg's target.
    ``guard_force``: the sum of |F| (N) and |M| (N m) at the wrist that stops a guarded leg (after which the
    arm backs off 2 cm and returns home; the push reports ``force_guard``, the grasp False).
    Holding (real): Robotiq ``GET OBJ`` says the fingers stopped on an object (1 or 2) and ``GET POS`` is at
    most ``holding_max_position`` (0-255): a closure on nothing reads OBJ 3 at about 227.
    """

    def __init__(self, envelope: SafetyEnvelope | Mapping[str, Any] | None = None, dry_run: bool = True,
                 echo: bool = False, calibration: str | None = None, host: str = "192.168.1.10",
                 gripper_port: int = 63352, serial: str | None = None, speed: float = 0.2,
                 push_speed: float = 0.02, grasp_speed: float = 0.02, acceleration: float = 0.5,
                 joint_speed: float = 0.6, joint_acceleration: float = 0.8, tcp_offset: float = 0.1625,
                 yaw_offset: float = 0.0, approach_height: float = 0.2, push_clearance: float = 0.05,
                 guard_force: float = 40.0, gripper_force: int = 100, gripper_fast: int = 255,
                 gripper_slow: int = 64, holding_max_position: int = 215,
                 home_joints: Sequence[float] = (0.0, -2.513274, 1.570796, -0.628319, -1.570796, 0.0),
                 drop_joints: Sequence[float] = (3.141593, -1.570796, 1.570796, -1.570796, -1.570796, 0.0),
                 dry_run_holding: bool = False, confirm: bool = True) -> None:
        if not isinstance(envelope, SafetyEnvelope):  # None, a dict or a DictConfig (lists as ListConfig)
            envelope = SafetyEnvelope(**{str(k): v if isinstance(v, str | int | float) else tuple(v)
                                         for k, v in (envelope or {}).items() if k != "_target_"})
        self.envelope: SafetyEnvelope = envelope
        self.dry_run, self.echo, self.confirm, self.dry_run_holding = dry_run, echo, confirm, dry_run_holding
        self.speed, self.push_speed, self.grasp_speed, self.acceleration = speed, push_speed, grasp_speed, acceleration
        self.joint_speed, self.joint_acceleration = joint_speed, joint_acceleration
        self.yaw_offset, self.guard_force = yaw_offset, guard_force
        self.approach_height, self.push_clearance = approach_height, push_clearance
        self.gripper_force, self.gripper_fast, self.gripper_slow = gripper_force, gripper_fast, gripper_slow
        self.holding_max_position = holding_max_position
        self.home_joints, self.drop_joints = tuple(map(float, home_joints)), tuple(map(float, drop_joints))
        self.calibration = nominal_calibration() if calibration is None else load_calibration(calibration)
        self.commands: list[Command] = []
        self._closed = False
        self._check_speeds()
        if not dry_run:
            try:
                import pyrealsense2 as rs
                import rtde_control
                import rtde_receive
            except ImportError as e:
                raise ImportError(f"{INSTALL_HINT} ({e})") from e
            self._ctrl = rtde_control.RTDEControlInterface(host)
            self._recv = rtde_receive.RTDEReceiveInterface(host)
            self._grip = socket.create_connection((host, gripper_port), timeout=5.0)
            self._grip_in = self._grip.makefile("r")
            self._start_camera(rs, serial)
        self._send("set_tcp", (0.0, 0.0, float(tcp_offset), 0.0, 0.0, 0.0))
        self._send("gripper_activate")

    # --- command plumbing ----------------------------------------------------------------------------------
    def _send(self, name: str, *args: Any) -> Any:
        """Record (and echo) one command, then, on a real arm, run ``_real_<name>``."""
        cmd = Command(name, tuple(args))
        self.commands.append(cmd)
        if self.echo:  # the asked-for command trace: stdout, whatever logging is configured
            print(f"[ur5e{' dry-run' if self.dry_run else ''}] {cmd}")
        return None if self.dry_run else getattr(self, f"_real_{name}")(*args)

    def _check_speeds(self) -> None:
        for name in ("speed", "push_speed", "grasp_speed"):
            self.envelope.check_motion(f"robot.{name}", getattr(self, name), self.acceleration)
        if not (0 < self.joint_speed <= MAX_JOINT_SPEED and 0 < self.joint_acceleration <= MAX_JOINT_ACCELERATION):
            raise SafetyError(f"robot.joint_speed {self.joint_speed} rad/s or robot.joint_acceleration "
                              f"{self.joint_acceleration} rad/s^2 outside (0, {MAX_JOINT_SPEED}], "
                              f"(0, {MAX_JOINT_ACCELERATION}]")

    def _tool(self, closing_yaw: float) -> tuple[float, ...]:
        """Rotation vector of the tool (z down) whose closing axis lies at world angle ``closing_yaw``."""
        a = _wrap(_wrap(closing_yaw, math.pi) + self.yaw_offset)
        c, s = math.cos(a), math.sin(a)
        return tuple(float(v) for v in rotation_vector(np.array([[c, s, 0], [s, -c, 0], [0, 0, -1.0]])))

    def _checked(self, legs: list[Leg]) -> list[Leg]:
        """Check every leg before any is sent."""
        self._check_speeds()
        for name, xyz, speed, _ in legs:
            self.envelope.check_point(name, xyz)
            self.envelope.check_motion(name, speed, self.acceleration)
        return legs

    def _run(self, legs: list[Leg], rot: tuple[float, ...]) -> bool:
        """Send checked legs, zeroing the F/T sensor (in free air, still) before the first guarded one.
        False: a guard stopped the arm, which then backed off and went home."""
        zeroed = False
        for _, xyz, speed, guarded in legs:
            if guarded and not zeroed:
                self._send("zero_ft")
                zeroed = True
            if self._send("move_l", (*xyz, *rot), speed, self.acceleration, guarded) is False:
                pose = self._recv.getActualTCPPose()  # only a real arm trips the guard
                (x, y, z), rot = pose[:3], tuple(pose[3:])
                self._run(self._checked([("back off", (x, y, z + 0.02), self.grasp_speed, False),
                                         ("back up", (x, y, max(z + 0.02, self.approach_height)), self.speed,
                                          False)]), rot)
                self.home()
                return False
        return True

    # --- the Robot protocol --------------------------------------------------------------------------------
    def reset(self, case: Case, seed: int) -> None:
        """Go home, then have the operator lay out ``case`` (``seed`` unused: reality brings its own noise)."""
        self.home()
        if not self.dry_run:  # the operator's instructions (stdout, before input()), not logs
            for i, o in enumerate(case.objects):
                print(f"  {o.shape:12s} rgb {o.rgb} x={o.position[0]:.3f} y={o.position[1]:.3f} "
                      f"yaw={math.degrees(o.euler[2]):.1f} deg{'  <- target' if i == case.target_index else ''}")
        self._send("prompt", f"lay out case {case.name}")

    def observe(self) -> Frame:
        """One RGB-D frame, depth aligned to colour, metres; dry run: the empty table (the z = 0 plane)."""
        if self.dry_run:
            self._send("capture")
            intr, m = self.calibration.intrinsics, self.calibration.matrix
            assert intr is not None, "a dry run needs calibration intrinsics"
            u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
            down = ((u - intr.cx) / intr.fx * m[2, 0] + (v - intr.cy) / intr.fy * m[2, 1] + m[2, 2])  # dz/ddepth
            with np.errstate(divide="ignore", invalid="ignore"):
                depth = np.where(down < 0, -m[2, 3] / down, 0.0)
            depth = np.where(depth > 0, depth, 0.0).astype(np.float32)  # rays missing the plane: no return
            return Frame(np.zeros((intr.height, intr.width, 3), np.uint8), depth, intr, m)
        rgb, depth, intr = self._send("capture")
        return Frame(rgb, depth, intr, self.calibration.matrix)

    def push(self, start: tuple[float, float], end: tuple[float, float]) -> PushResult:
        """§5 PUSH with the fingertips ``envelope.push_z`` above the table, the planar leg at ``push_speed``."""
        self.envelope.check_push(start, end)
        (x0, y0), (x1, y1) = tuple(map(float, start)), tuple(map(float, end))
        z, h, c = self.envelope.push_z, self.approach_height, self.push_clearance
        legs = self._checked([("push approach", (x0, y0, z + h), self.speed, False),
                              ("push descend", (x0, y0, z + c), self.speed, True),
                              ("push contact", (x0, y0, z), self.grasp_speed, True),
                              ("push", (x1, y1, z), self.push_speed, True),
                              ("push retreat", (x1, y1, z + c), self.speed, False),
                              ("push lift", (x1, y1, z + h), self.speed, False)])
        self._send("gripper_move", 255, self.gripper_fast, self.gripper_force)
        if not self._run(legs, self._tool(math.atan2(y1 - y0, x1 - x0) + math.pi / 2)):
            return PushResult(False, "force_guard")
        self.home()
        return PushResult(True)

    def grasp(self, position: tuple[float, float, float], yaw: float) -> bool:
        """§5 GRASP with the fingertip centre at ``position``; True when holding after the lift."""
        self.envelope.check_grasp(position, yaw)
        x, y, z = (float(v) for v in position)
        rot, top = self._tool(float(yaw)), (x, y, z + self.approach_height)
        down = self._checked([("grasp approach", top, self.speed, False), ("grasp descend", (x, y, z),
                                                                           self.grasp_speed, True)])
        lift = self._checked([("grasp lift", top, self.speed, False)])
        self._send("gripper_move", 0, self.gripper_fast, self.gripper_force)
        if not self._run(down, rot):
            return False
        self._send("gripper_move", 255, self.gripper_slow, self.gripper_force)
        self._run(lift, rot)
        held = self._holding()
        if held:  # nothing to drop otherwise
            self._send("move_j", self.drop_joints, self.joint_speed, self.joint_acceleration)
            if not self._holding():
                log.warning("the object fell between the lift and the drop pose")
        self._send("gripper_move", 0, self.gripper_slow, self.gripper_force)
        self.home()
        return held

    def home(self) -> None:
        """Joint move to ``home_joints`` (out of the camera's view)."""
        self._check_speeds()
        self._send("move_j", self.home_joints, self.joint_speed, self.joint_acceleration)

    def close(self) -> None:
        """Stop the control script and disconnect everything (once)."""
        if not self._closed:
            self._closed = True
            self._send("close")

    def _holding(self) -> bool:
        held = self._send("gripper_holding")
        return self.dry_run_holding if self.dry_run else bool(held)

    # --- real hardware (reached only when dry_run is False) ------------------------------------------------
    def _real_prompt(self, text: str) -> None:
        print(text)  # to the operator, like input()'s prompt
        if self.confirm:
            input("Place the blocks, clear the workspace, then press Enter ")

    def _real_set_tcp(self, offset: tuple) -> None:
        self._ctrl.setTcp(list(offset))

    def _real_zero_ft(self) -> None:
        time.sleep(0.2)  # let the arm settle: zeroing during a deceleration would bias the guard
        self._ctrl.zeroFtSensor()

    def _real_move_j(self, q: tuple, speed: float, acc: float) -> None:
        if not self._ctrl.moveJ(list(q), speed, acc):
            raise RuntimeError(f"UR5e moveJ to {q} failed (protective stop?)")

    def _real_move_l(self, pose: tuple, speed: float, acc: float, guarded: bool) -> bool:
        """Linear move; guarded: asynchronous, stopped when the wrist force sum exceeds ``guard_force``."""
        deadline = time.monotonic() + 3.0 + 2.0 * math.dist(self._recv.getActualTCPPose()[:3], pose[:3]) / speed
        if not self._ctrl.moveL(list(pose), speed, acc, guarded):
            raise RuntimeError(f"UR5e moveL to {pose} failed (protective stop?)")
        while guarded:  # done once the controller is idle *and* the tip is at the target (no start-up race)
            if sum(abs(f) for f in self._recv.getActualTCPForce()) > self.guard_force:
                self._ctrl.stopL(2.0)
                return False
            if self._ctrl.getAsyncOperationProgress() < 0 and \
                    math.dist(self._recv.getActualTCPPose()[:3], pose[:3]) < 0.002:
                break
            if time.monotonic() > deadline:
                self._ctrl.stopL(2.0)
                raise RuntimeError(f"UR5e guarded moveL to {pose} timed out")
            time.sleep(0.004)
        return True

    def _gripper(self, line: str) -> str:
        self._grip.sendall((line + "\n").encode("ascii"))
        return self._grip_in.readline().strip()  # "ack" for SET, "OBJ 2" for GET OBJ

    def _gripper_get(self, var: str) -> int:
        return int(self._gripper(f"GET {var}").split()[-1])

    def _gripper_wait(self, var: str, done: Callable[[int], bool], timeout: float = 5.0) -> int:
        deadline = time.monotonic() + timeout
        while not done(value := self._gripper_get(var)):
            if time.monotonic() > deadline:
                raise RuntimeError(f"Robotiq gripper: GET {var} still {value} after {timeout} s")
            time.sleep(0.01)
        return value

    def _real_gripper_activate(self) -> None:
        if self._gripper_get("STA") != 3:  # 3 = active; re-activating would cycle the fingers
            self._gripper("SET ACT 1")
            self._gripper_wait("STA", lambda s: s == 3, timeout=10.0)
        self._gripper("SET GTO 1")

    def _real_gripper_move(self, position: int, speed: int, force: int) -> None:
        for var, val in (("SPE", speed), ("FOR", force), ("POS", position)):  # POS last: it starts the motion
            self._gripper(f"SET {var} {int(val)}")
        self._gripper_wait("PRE", lambda p: p == int(position))  # request registered, so OBJ is fresh
        self._gripper_wait("OBJ", lambda o: o != 0)  # 0 = still moving

    def _real_gripper_holding(self) -> bool:
        return self._gripper_get("OBJ") in (1, 2) and self._gripper_get("POS") <= self.holding_max_position

    def _start_camera(self, rs: Any, serial: str | None) -> None:
        cfg = rs.config()
        if serial:
            cfg.enable_device(str(serial))
        cfg.enable_stream(rs.stream.color, 1280, 720, rs.format.rgb8, 30)
        cfg.enable_stream(rs.stream.depth, 1280, 720, rs.format.z16, 30)
        self._pipe = rs.pipeline()
        sensor = self._pipe.start(cfg).get_device().first_depth_sensor()
        self._depth_scale = self.calibration.depth_scale or sensor.get_depth_scale()
        self._align = rs.align(rs.stream.color)
        for _ in range(30):  # auto exposure settles over the first frames
            self._pipe.wait_for_frames()

    def _real_capture(self) -> tuple[np.ndarray, np.ndarray, Intrinsics]:
        frames = self._align.process(self._pipe.wait_for_frames())
        color, depth = frames.get_color_frame(), frames.get_depth_frame()
        p = color.profile.as_video_stream_profile().get_intrinsics()
        intr = self.calibration.intrinsics or Intrinsics(p.width, p.height, p.fx, p.fy, p.ppx, p.ppy)
        if (intr.width, intr.height) != (p.width, p.height):
            raise CalibrationError(f"calibration intrinsics {intr.width}x{intr.height} != stream {p.width}x{p.height}")
        depth_m = (np.asanyarray(depth.get_data()) * self._depth_scale).astype(np.float32)
        return np.asanyarray(color.get_data()).copy(), depth_m, intr

    def _real_close(self) -> None:
        for stop in (self._ctrl.stopScript, self._ctrl.disconnect, self._recv.disconnect, self._pipe.stop,
                     self._grip_in.close, self._grip.close):
            try:  # release every part even if another is already gone
                stop()
            except Exception as e:  # noqa: BLE001
                log.warning("closing the UR5e connection: %s", e)


__all__ = ["UR5eRobot", "Command"]
