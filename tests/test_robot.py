"""The robot stage on the simulated reality: perception, the planner's blindness to the hidden world,
the safety envelope, and an evaluation through the robot interface (real PyBullet, real renders)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import paper_files, require
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate

from more.evaluation.episode import TrialSetup
from more.evaluation.trials import RunLog, TrialPlan
from more.planning.planners import TreePlanner
from more.robot.check import check_perception
from more.robot.evaluation import evaluate_robot
from more.robot.perception import PerceptionConfig, perceive, to_case, yaw_error
from more.robot.safety import SafetyEnvelope, SafetyError
from more.robot.scene import PERCEPTION_COLUMNS, BeliefWorld, PerceivedScene, perception_summary, score
from more.robot.sim_real import Perturbation, SimRealRobot, TrueObject
from more.search import SearchConfig
from more.world.analytic_grasp import AnalyticGrasp
from more.world.arrangements import generate_adversarial
from more.world.blocks import GENERATED_SHAPES, PALETTE, SHAPES, TARGET_RGB
from more.world.camera import REALSENSE_D455
from more.world.cases import Case, CaseObject, load
from more.world.config import SimConfig
from more.world.frame import Frame
from more.world.world import World

CONF = str(Path(__file__).resolve().parents[1] / "conf")
RGB = [tuple(c / 255 for c in col) for col in PALETTE]


@pytest.fixture(scope="module")
def robot():
    r = SimRealRobot()
    yield r
    r.close()


def _clutter(k: int, n: int = 9) -> Case:
    return generate_adversarial(np.random.default_rng(100 + k), n, name=f"clutter-{k}")


def test_each_shape_alone_is_recovered_exactly(robot):
    exact = SimRealRobot(perturbation=Perturbation.none())
    try:
        for k, shape in enumerate(GENERATED_SHAPES):
            yaw = 0.3 + 0.7 * k
            case = Case((CaseObject(shape, RGB[0], (0.47 + 0.01 * k, -0.03, 0.0235), (0, 0, yaw)),))
            exact.reset(case, k)
            (found,) = perceive(exact.observe())
            (true,) = exact.hidden_truth()
            assert found.shape == shape and found.is_target
            assert math.hypot(found.x - true.x, found.y - true.y) < 0.0015, shape
            if shape != "cylinder":
                assert math.degrees(yaw_error(shape, found.yaw, true.yaw)) < 2.5, shape
    finally:
        exact.close()


def test_perception_on_tight_clutter_within_tolerance(robot):
    rows = check_perception([_clutter(k) for k in range(3)], robot, seed=5)
    s = perception_summary(rows)
    assert s["frames"] == 3 and s["shape_accuracy"] >= 0.95
    assert s["position_error_mm_median"] <= 3.0 and s["yaw_error_deg_median"] <= 3.0
    assert s["missed_per_frame"] <= 0.5 and s["spurious_per_frame"] <= 0.5


def test_touching_blocks_of_one_colour_come_apart(robot):
    # a cylinder against a cube, both green: one colour region that no single block explains
    case = Case((CaseObject("rect", RGB[0], (0.42, 0.10, 0.0235), (0, 0, 0)),
                 CaseObject("cube", RGB[1], (0.50, 0.0, 0.0235), (0, 0, 0.2)),
                 CaseObject("cylinder", RGB[1], (0.50, 0.0455, 0.0235), (0, 0, 0))))
    robot.reset(case, 3)
    green = sorted((d.shape, round(d.y, 2)) for d in perceive(robot.observe()) if d.rgb == PALETTE[1])
    assert [s for s, _ in green] == ["cube", "cylinder"]


def test_pose_error_on_the_paper_cases_meets_the_target(robot):
    files = paper_files("train")
    require(files)
    rows = check_perception([load(f) for f in files[::6]], robot, seed=0)
    s = perception_summary(rows)
    assert s["position_error_mm_median"] <= 5.0 and s["yaw_error_deg_median"] <= 5.0
    assert s["shape_accuracy"] >= 0.95


def test_score_matches_by_colour_and_flags_misses():
    truth = [TrueObject(0, "cube", TARGET_RGB, 0.5, 0.0, 0.1), TrueObject(1, "rect", PALETTE[1], 0.6, 0.1, 0.0)]
    from more.robot.perception import Detection
    found = [Detection("cube", TARGET_RGB, 0.502, 0.0, 0.1 + math.pi / 2 + 0.01, 0.9),  # cube: 90 deg symmetric
             Detection("rect", PALETTE[2], 0.6, 0.1, 0.0, 0.9)]  # wrong colour: no match
    rows = score(found, truth, step=4)
    assert [r["object"] for r in rows] == [0, 1, -1]
    assert rows[0]["position_error_mm"] == pytest.approx(2.0) and rows[0]["yaw_error_deg"] == pytest.approx(0.573, 1e-2)
    assert rows[1]["shape_est"] == "" and math.isnan(rows[1]["position_error_mm"])
    s = perception_summary(rows)
    assert s["missed_per_frame"] == 1 and s["spurious_per_frame"] == 1 and s["shape_accuracy"] == 1


def test_frames_carry_no_poses_and_the_belief_is_the_camera_only():
    assert {f.name for f in dataclasses.fields(Frame)} == {"rgb", "depth", "intrinsics", "world_from_camera"}
    case = _clutter(0)
    a = SimRealRobot(perturbation=Perturbation(mass=0.0, friction=0.0))
    b = SimRealRobot(perturbation=Perturbation(mass=0.5, friction=0.5))  # invisible to the camera
    try:
        snaps = []
        for r in (a, b):
            with BeliefWorld(SimConfig()) as belief:
                scene = PerceivedScene(r, belief, seed=9)
                scene.load(case)
                snaps.append(scene.snapshot().state)
                # the belief holds the estimate, not the truth: off by the perception error, never 0
                true = np.array([[t.x, t.y] for t in r.hidden_truth()])
                est = snaps[-1][:, :2]
                err = np.min(np.linalg.norm(est[:, None] - true[None], axis=2), axis=1)
                assert err.max() < 0.01 and err.min() > 0
        np.testing.assert_array_equal(snaps[0], snaps[1])  # same frames -> the same belief, bit for bit
    finally:
        a.close()
        b.close()


def test_belief_world_never_takes_the_true_layout():
    case = _clutter(1)
    with BeliefWorld(SimConfig()) as belief:
        belief.load(case)
        assert belief.n_objects == 0
        belief.believe(case)
        assert belief.n_objects == len(case.objects)


def test_commands_outside_the_envelope_are_refused_before_anything_moves(robot):
    env = SafetyEnvelope()
    with pytest.raises(SafetyError, match=r"y=0\.4000.*robot\.envelope\.y"):
        env.check_push((0.5, 0.3), (0.5, 0.4))
    with pytest.raises(SafetyError, match="max_push"):
        env.check_push((0.4, 0.0), (0.6, 0.0))
    with pytest.raises(SafetyError, match=r"z=-0\.0100.*robot\.envelope\.z"):
        env.check_grasp((0.5, 0.0, -0.01), 0.0)
    with pytest.raises(SafetyError, match="max_speed"):
        env.check_motion("push", 1.0)
    with pytest.raises(ValueError, match="low < high"):
        SafetyEnvelope(x=(0.8, 0.2))
    case = _clutter(2)
    robot.reset(case, 1)
    before, steps = robot.hidden_truth(), robot._world.steps
    with pytest.raises(SafetyError, match="push end"):
        robot.push((0.5, 0.0), (0.5, 0.5))
    with pytest.raises(SafetyError, match="grasp"):
        robot.grasp((0.9, 0.0, 0.02), 0.0)
    assert robot._world.steps == steps and robot.hidden_truth() == before


def test_resized_blocks_are_built_at_their_size():
    big = SHAPES["cube"].scaled(1.1, 0.9)
    assert big.name == "cube" and np.allclose(big.half_extents[:2], [0.02475, 0.02025])
    assert SHAPES["cylinder"].scaled(1.1, 0.9).half_extents[0] == pytest.approx(0.022)
    case = Case((CaseObject("concave", RGB[0], (0.5, 0.0, 0.0235), (0, 0, 0)),
                 CaseObject("cube", RGB[1], (0.6, 0.1, 0.0235), (0, 0, 0))))
    from more.world.bullet import p

    def widths(w: World) -> np.ndarray:
        boxes = [p.getAABB(b.body, physicsClientId=w.client) for b in w.blocks]
        return np.array([np.subtract(hi, lo)[:2] for lo, hi in boxes])

    with World() as w:
        w.load(case)
        nominal = widths(w)
        w.load(case, [SHAPES["concave"].scaled(1.05, 1.0), big])
        grown = widths(w) - nominal  # the collision margin cancels
        np.testing.assert_allclose(grown, [[0.0045, 0.0], [0.0045, -0.0045]], atol=3e-4)
        with pytest.raises(ValueError, match="2 objects"):
            w.load(case, [big])


def test_to_case_puts_the_target_first():
    from more.robot.perception import Detection
    found = [Detection("rect", PALETTE[3], 0.4, 0.0, 0.2, 1.0), Detection("cube", TARGET_RGB, 0.5, 0.1, 0.0, 1.0)]
    case = to_case(found, "x")
    assert case.objects[0].shape == "cube" and case.target.rgb == pytest.approx(tuple(c / 255 for c in TARGET_RGB))


def test_evaluation_through_the_robot_writes_the_csvs_and_resumes(tmp_path, robot):
    cases = [_clutter(3, 6)]
    planner = TreePlanner(budget=3, search=SearchConfig(budget=3))
    grasp = AnalyticGrasp()
    out = tmp_path / "run"
    setup = TrialSetup(planner, SimConfig(), grasp)
    table = evaluate_robot(cases, setup, robot, TrialPlan(1, 0, "none"), RunLog(out))
    assert len(table) == 1 and (out / "summary.csv").is_file()
    per = pd.read_csv(out / "perception.csv")
    assert list(per.columns) == PERCEPTION_COLUMNS
    assert per["step"].nunique() == table["num_actions"].iloc[0] + 1  # the initial frame + one per action
    assert per["position_error_mm"].median() < 5
    assert json.loads((out / "perception.json").read_text())["frames"] == per["step"].nunique()
    lines = (out / "episodes.jsonl").read_text()
    again = evaluate_robot(cases, setup, robot, TrialPlan(1, 0, "none"), RunLog(out))
    assert (out / "episodes.jsonl").read_text() == lines  # nothing replayed
    pd.testing.assert_frame_equal(again, table)
    pd.testing.assert_frame_equal(pd.read_csv(out / "perception.csv"), per)


@pytest.mark.parametrize("overrides", [[], ["robot/perturbation=none"], ["robot=ur5e"]])
def test_real_eval_config_composes(overrides):
    with initialize_config_dir(CONF, version_base="1.3"):
        cfg = compose("real_eval", overrides=overrides)
    robot = instantiate(cfg.robot, _convert_="all")
    try:
        assert isinstance(robot.envelope, SafetyEnvelope) and robot.envelope.x == (0.17, 0.83)
        if overrides == ["robot/perturbation=none"]:
            assert robot.perturbation == Perturbation.none()
        if overrides != ["robot=ur5e"]:
            assert robot.camera == REALSENSE_D455  # the calibrated camera: docs/REFERENCE.md §4's D455
    finally:
        robot.close()
    assert isinstance(instantiate(cfg.perception, _convert_="all"), PerceptionConfig)
    assert int(cfg.limit) == 6


def test_robot_stage_recording_shows_the_camera_and_the_believed_blocks(tmp_path, robot):
    from rerun.chunk import RrdReader

    cases = [_clutter(2, 5)]
    planner = TreePlanner(budget=2, search=SearchConfig(budget=2))
    evaluate_robot(cases, TrialSetup(planner, SimConfig(), AnalyticGrasp()), robot, TrialPlan(1, 0, "first"),
                   RunLog(tmp_path))
    (rrd,) = tmp_path.glob("*.rrd")
    seen: dict[str, set[str]] = {}
    for c in RrdReader(rrd).stream():
        seen.setdefault(c.entity_path.lstrip("/"), set()).update(c.to_record_batch().schema.names)
    assert {"Pinhole:image_from_camera", "Transform3D:translation"} <= seen["world/camera"]
    assert any(n.startswith(("EncodedImage:", "Image:")) for n in seen["world/camera/image"])
    blocks = [e for e in seen if e.startswith("world/blocks/")]
    assert blocks and all("Mesh3D:vertex_positions" in seen[e] for e in blocks)  # the belief, in 3-D
