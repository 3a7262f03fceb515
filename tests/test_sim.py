"""The simulated world with real PyBullet: loading, pushes, grasps, snapshots, blow-ups."""

from __future__ import annotations

import math
import tempfile

import numpy as np
import pytest
from conftest import paper_files, require

from more.world import AnalyticGrasp, cases
from more.world.blocks import PALETTE, SHAPES
from more.world.bullet import p
from more.world.cases import Case, CaseObject
from more.world.suites import generated_suite
from more.world.world import Snapshot, World

BLUE = tuple(c / 255 for c in PALETTE[0])
GREY = tuple(c / 255 for c in PALETTE[5])


def obj(shape: str, x: float, y: float, yaw: float = 0.0, rgb=GREY) -> CaseObject:
    return CaseObject(shape, rgb, (x, y, 0.0235), (0.0, 0.0, yaw))


def scene(*objects: CaseObject, name: str = "hand") -> Case:
    return Case(objects, name=name)


@pytest.mark.parametrize("path", paper_files("simple") + paper_files("train"), ids=lambda q: q.stem)
def test_paper_cases_load_and_settle(world, path):
    case = cases.load(path)
    steps = world.load(case)
    assert steps < world.config.load_settle_steps, "the case did not come to rest"
    assert not world.blown_up() and world.outside() == ()
    moved = np.linalg.norm(world.positions()[:, :2] - np.array([o.position[:2] for o in case.objects]), axis=1)
    # poses at rest already, but recorded with the reference's meshes: where they interpenetrate ours
    # (train 002, 053, 054) depenetration moves a block by up to 2.6 cm; nothing flies away
    assert moved.max() < 0.03, "a paper case should settle near its recorded poses"


def test_paper_case_folder_present_or_skipped():
    require(paper_files("simple"))
    assert len(paper_files("simple")) == 10 and len(paper_files("train")) == 63


def test_every_shape_rests_upright_with_its_footprint(world):
    for name in SHAPES:
        world.load(scene(obj(name, 0.5, 0.0, rgb=BLUE)))
        obs = world.observe()
        area = obs.target_mask.sum() * world.workspace.pix_size ** 2
        assert area == pytest.approx(SHAPES[name].footprint_area, rel=0.12), name
        assert obs.height.max() == pytest.approx(SHAPES[name].height, abs=0.003), name


def test_concave_notch_exists_in_collision(world):
    world.load(scene(obj("concave", 0.5, 0.0, rgb=BLUE)))
    # a ray down the notch (object +y side, centre) reaches the floor; one through the bar hits the block
    notch = p.rayTest((0.5, 0.012, 0.2), (0.5, 0.012, -0.01), physicsClientId=world.client)[0][0]
    bar = p.rayTest((0.5, -0.012, 0.2), (0.5, -0.012, -0.01), physicsClientId=world.client)[0][0]
    assert notch != world.bodies[0] and bar == world.bodies[0]


def test_observation_follows_the_pixel_convention(world):
    world.load(scene(obj("cube", 0.40, 0.10, rgb=BLUE)))
    obs = world.observe()
    rows, cols = np.nonzero(obs.target_mask)
    r, c = world.workspace.world_to_pix_float((0.40, 0.10))
    assert rows.mean() + 0.5 == pytest.approx(r, abs=0.6) and cols.mean() + 0.5 == pytest.approx(c, abs=0.6)
    assert tuple(obs.color[int(rows.mean()), int(cols.mean())]) == PALETTE[0]


def test_push_moves_the_pushed_object_and_not_distant_ones(world):
    world.load(scene(obj("cube", 0.50, 0.00, rgb=BLUE), obj("rect", 0.40, 0.15), obj("cylinder", 0.62, -0.15)))
    before = world.positions()
    out = world.push((0.50, 0.08), (0.50, -0.02))  # from +y toward the cube: pushes it along -y
    assert out.valid and out.outside == ()
    moved = world.positions() - before
    assert moved[0, 1] < -0.03 and abs(moved[0, 0]) < 0.01
    assert np.linalg.norm(moved[1:, :2], axis=1).max() < 1e-3


def test_push_starting_inside_an_object_is_invalid(world):
    world.load(scene(obj("cube", 0.50, 0.00, rgb=BLUE)))
    before = world.positions()
    out = world.push((0.50, 0.0), (0.50, -0.1))
    assert not out.valid and out.reason == "start_in_collision"
    assert np.allclose(world.positions(), before)


def test_target_pushed_out_of_the_workspace_is_reported(world):
    world.load(scene(obj("cube", 0.50, -0.205, rgb=BLUE)))
    out = world.push((0.50, -0.13), (0.50, -0.23))
    assert out.valid and 0 in out.outside


def test_blowup_is_an_invalid_action(world):
    world.load(scene(obj("cube", 0.50, 0.0, rgb=BLUE), obj("cube", 0.40, 0.0)))
    # sink a block through the table, as a solver explosion would
    p.resetBasePositionAndOrientation(world.bodies[1], (0.4, 0.0, -0.5), (0, 0, 0, 1), physicsClientId=world.client)
    out = world.push((0.60, 0.0), (0.55, 0.0))
    assert not out.valid and out.reason == "blowup"
    assert world.blown_up()


def test_isolated_cube_is_grasped(world):
    world.load(scene(obj("cube", 0.5, 0.02, yaw=0.4, rgb=BLUE)))
    obs = world.observe()
    best = AnalyticGrasp().evaluate(obs)
    assert best.score > 1.0
    out = world.grasp(best.world_xy(), best.angle, best.surface_z(obs))
    assert out.valid and out.success and out.held == (0,)


def test_grasp_closing_axis_follows_the_documented_convention(world):
    # a rect at yaw 0 is 9 cm along world y and 4.5 cm along world x; the open jaw spans 8.1 cm
    rect = scene(obj("rect", 0.5, 0.0, rgb=BLUE))
    world.load(rect)
    z = world.observe().height.max()
    along_x = world.grasp((0.5, 0.0), math.pi / 2, z)  # closing axis (sin, cos)(pi/2) = world x
    world.load(rect)
    along_y = world.grasp((0.5, 0.0), 0.0, z)  # closing along world y: the rect does not fit
    assert along_x.success and not along_y.success


def test_grasping_another_object_is_not_a_success(world):
    world.load(scene(obj("cube", 0.4, 0.1, rgb=BLUE), obj("cube", 0.5, -0.05)))
    z = world.observe().height.max()
    out = world.grasp((0.5, -0.05), 0.0, z)
    assert out.valid and out.held == (1,) and not out.success


def test_packed_adversarial_target_is_not_graspable_and_its_grasp_fails(world):
    grasp = AnalyticGrasp()
    for case in generated_suite(3, 3, "adversarial", world, grasp):
        world.load(case)
        obs = world.observe()
        best = grasp.evaluate(obs)
        assert best.score <= 0.8, case.name
        # try the best-scored pose anyway, and a plain one at the target's centre
        centre = world.positions()[0, :2]
        for xy, angle in ((best.world_xy(), best.angle), (centre, 0.0)):
            world.load(case)
            out = world.grasp(xy, angle, float(obs.height.max()))
            assert not out.success, case.name


def _push_trace(world: World, snap: Snapshot, push) -> np.ndarray:
    world.restore(snap)
    out = world.push(*push)
    return np.concatenate([world.snapshot().state.ravel(), [out.steps]])


@pytest.mark.parametrize("source", ["paper", "generated"])
def test_snapshot_restore_replays_exactly(world, source):
    if source == "paper":
        files = paper_files("train")
        require(files)
        case = cases.load(files[0])
    else:
        case = generated_suite(1, 1, "adversarial", world, AnalyticGrasp())[0]
    world.load(case)
    snap = world.snapshot()
    target = snap.positions()[0, :2]
    push = (target + (0.0, 0.12), target + (0.0, 0.02))
    first = _push_trace(world, snap, push)
    other = world.push((0.35, -0.15), (0.40, -0.15))  # some unrelated history in between
    assert other.valid
    for _ in range(3):
        again = _push_trace(world, snap, push)
        np.testing.assert_allclose(again, first, rtol=0, atol=1e-6)
    world.restore(snap)
    np.testing.assert_allclose(world.snapshot().state, snap.state, rtol=0, atol=1e-12)


def test_same_case_same_outcome_in_fresh_worlds():
    case = generated_suite(5, 1, "easy", World(), AnalyticGrasp())[0]
    finals = []
    for _ in range(2):
        with World() as w:
            w.load(case)
            centre = w.positions()[0, :2]
            w.push(centre + (0.1, 0.0), centre + (0.0, 0.0))
            finals.append(w.snapshot().state)
    np.testing.assert_array_equal(finals[0], finals[1])


def test_close_removes_the_mesh_folder_the_world_wrote(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # this test's folders only, not other processes'
    world = World()
    world.load(scene(obj("triangle", 0.5, 0.0, rgb=BLUE)))  # a mesh shape: its OBJ file is written
    assert [f.name for f in tmp_path.glob("more-blocks-*/*.obj")] == ["triangle.obj"]
    world.close()
    assert list(tmp_path.iterdir()) == []
    world.close()  # again: nothing left to remove, and no error
    with World() as other:
        other.load(scene(obj("concave", 0.5, 0.0, rgb=BLUE)))
        assert len(list(tmp_path.glob("more-blocks-*"))) == 1
    assert list(tmp_path.iterdir()) == []


def test_pybullet_import_prints_nothing_on_stdout():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", "import more.world.world; more.world.world.World().close()"],
                         capture_output=True, text=True, check=True)
    assert out.stdout == ""


def test_push_candidates_on_the_paper_cases_match_the_reference_count(world):
    files = paper_files("simple")
    require(files)
    from more.world.pushes import sample_pushes

    rng = np.random.default_rng(0)
    counts = []
    for path in files:
        world.load(cases.load(path))
        counts.append(len(sample_pushes(world.observe(), rng)))
    # docs/REFERENCE.md §6: 16-38 candidates per state, mean 22.8, on the paper's test cases
    assert 12 <= min(counts) and max(counts) <= 45
    assert 16 <= np.mean(counts) <= 30
