"""Tests of more.world.camera and more.world.render: the pinhole model, and real PyBullet TinyRenderer
frames against the rasterised heightmap."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from more.world import cases
from more.world.bullet import p
from more.world.camera import LOOKING_DOWN, ORACLE, ORACLE_FAST, REALSENSE_D455, Camera, Intrinsics, euler_to_matrix
from more.world.cases import Case, CaseObject
from more.world.gripper import PAD_GAP_OPEN
from more.world.render import RGBD, heightmap_from_rgbd, observe_camera, pointcloud, render, zbuffer_to_depth
from more.world.workspace import WORKSPACE
from more.world.world import World

PAPER = Path(__file__).resolve().parents[2] / "shared" / "paper-cases"


def _paper_files() -> list[Path]:
    if not PAPER.is_dir():
        return []
    return sorted((PAPER / "simple").glob("*.txt")) + sorted((PAPER / "train").glob("*.txt"))[:10]


def _params(files: list[Path]) -> list:
    if not files:
        return [pytest.param(None, marks=pytest.mark.skip(reason=f"{PAPER} absent"), id="no-paper-cases")]
    return [pytest.param(f, id=f"{f.parent.name}/{f.stem}") for f in files]


PAPER_FILES = _paper_files()


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


@pytest.fixture(scope="module")
def world():
    w = World()
    yield w
    w.close()


def _single_cube_case(x: float, y: float, yaw: float) -> Case:
    return Case((CaseObject("cube", (0.8, 0.2, 0.2), (x, y, 0.0235), (0.0, 0.0, yaw)),), name="one-cube")


def _body_ids(world: World) -> set[int]:
    return {b.body for b in world.blocks}


# --- camera model ------------------------------------------------------------------------------------
def test_looking_down_matches_pybullet_euler_and_axes():
    rot = euler_to_matrix(LOOKING_DOWN)
    ref = np.array(p.getMatrixFromQuaternion(p.getQuaternionFromEuler(LOOKING_DOWN))).reshape(3, 3)
    np.testing.assert_allclose(rot, ref, atol=1e-12)
    for cam in (ORACLE, REALSENSE_D455):
        np.testing.assert_allclose(cam.R, ref, atol=1e-12)
        np.testing.assert_allclose(cam.R[:, 2], (0, 0, -1), atol=1e-12)  # optical axis straight down
        np.testing.assert_allclose(cam.R[:, 1], (1, 0, 0), atol=1e-12)  # image rows follow world x
        np.testing.assert_allclose(cam.R[:, 0], (0, 1, 0), atol=1e-12)  # image columns follow world y
    k = ORACLE.intrinsics
    assert k.width == 640 and k.height == 480 and k.fx == k.fy == 63e4
    assert (REALSENSE_D455.intrinsics.width, REALSENSE_D455.intrinsics.height) == (1280, 720)
    assert REALSENSE_D455.rgb_std == 3.0 and REALSENSE_D455.depth_std == 0.003
    assert math.isclose(k.fov_y, 2 * math.atan(240 / 63e4)) and math.isclose(k.aspect, 4 / 3)


def test_matrices_match_pybullet_for_a_centred_camera():
    # cx = W/2, cy = H/2 - 1 is the symmetric frustum in this module's pixel-sample convention.
    cam = Camera.from_euler(Intrinsics(64, 48, 50.0, 50.0, 32.0, 23.0), (0.5, 0.0, 0.7), near=0.01, far=2.0)
    fov = p.computeProjectionMatrixFOV(math.degrees(cam.intrinsics.fov_y), cam.intrinsics.aspect, cam.near, cam.far)
    np.testing.assert_allclose(cam.projection_matrix(), np.array(fov).reshape(4, 4).T, rtol=1e-5, atol=1e-6)
    up = -cam.R[:, 1]
    view = p.computeViewMatrix(cam.position, cam.t + cam.R[:, 2], up)
    np.testing.assert_allclose(cam.view_matrix(), np.array(view).reshape(4, 4).T, atol=1e-6)


def test_project_back_project_round_trip_and_depth_conversion():
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(0.3, 0.7, 50), rng.uniform(-0.2, 0.2, 50), rng.uniform(0, 0.1, 50)])
    for cam in (ORACLE, REALSENSE_D455):
        u, v, d = cam.project(pts)
        np.testing.assert_allclose(cam.back_project(u, v, d), pts, atol=1e-9)
        np.testing.assert_allclose(d, cam.position[2] - pts[:, 2], atol=1e-9)
    n, f = 0.01, 2.0
    d = np.array([0.01, 0.3, 0.7, 2.0])
    zb = 0.5 * ((f + n) / (f - n) - 2 * f * n / ((f - n) * d)) + 0.5  # OpenGL's depth of d
    np.testing.assert_allclose(zbuffer_to_depth(zb, n, f), d, rtol=1e-9)


def test_camera_rejects_bad_parameters():
    with pytest.raises(ValueError):
        Intrinsics(0, 10, 1.0, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        Intrinsics(10, 10, 0.0, 1.0, 0.0, 0.0)
    k = Intrinsics(10, 10, 1.0, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        Camera(k, (0, 0, 1), near=1.0, far=0.5)
    with pytest.raises(ValueError):
        Camera(k, (0, 0, 1), rotation=((1, 0, 0), (0, 1, 0), (0, 0, 2)))
    assert not REALSENSE_D455.without_noise().has_noise and REALSENSE_D455.has_noise


# --- oracle vs rasterised, paper cases ---------------------------------------------------------------
@pytest.mark.parametrize("path", _params(PAPER_FILES))
def test_oracle_heightmap_matches_rasterised(world, path):
    world.load(cases.load(path))
    ras = world.observe()
    cam = observe_camera(world)
    assert cam.shape == ras.shape and cam.target_label == ras.target_label == world.target_index + 1
    assert cam.height.dtype == np.float32 and cam.seg.dtype == np.int32 and cam.color.dtype == np.uint8
    assert iou(ras.object_mask, cam.object_mask) >= 0.85
    assert iou(ras.target_mask, cam.target_mask) >= 0.8
    for label in range(1, world.n_objects + 1):
        assert iou(ras.seg == label, cam.seg == label) >= 0.75, label
    # Same centre: the camera's binning and the rasteriser are not shifted against each other.
    rc_ras, rc_cam = np.argwhere(ras.target_mask).mean(0), np.argwhere(cam.target_mask).mean(0)
    assert np.abs(rc_ras - rc_cam).max() < 1.0
    both = ras.object_mask & (ras.seg == cam.seg)
    assert np.median(np.abs(ras.height[both] - cam.height[both])) < 0.003
    # Nothing but blocks in the oracle heightmap: no floor, no gripper; bare cells are black and flat.
    assert (cam.height[~cam.object_mask] == 0).all() and (cam.color[~cam.object_mask] == 0).all()
    assert 0.04 < float(cam.height.max()) <= float(ras.height.max()) + 0.001


def test_oracle_fast_gives_the_oracle_heightmap(world):
    world.load(cases.load(PAPER_FILES[0]) if PAPER_FILES else _single_cube_case(0.45, -0.1, 0.3))
    full, fast = observe_camera(world, ORACLE), observe_camera(world, ORACLE_FAST)
    assert (full.seg == fast.seg).mean() > 0.995
    assert (np.abs(full.height - fast.height) < 1e-4).mean() > 0.995


# --- RealSense-like camera ---------------------------------------------------------------------------
@pytest.mark.parametrize("path", _params(PAPER_FILES[:3]))
def test_realsense_sees_the_scene(world, path):
    world.load(cases.load(path))
    ras = world.observe()
    noisy = observe_camera(world, REALSENSE_D455, np.random.default_rng(0))
    assert iou(ras.object_mask, noisy.object_mask) >= 0.7
    assert iou(ras.target_mask, noisy.target_mask) >= 0.7
    for label in range(1, world.n_objects + 1):
        assert iou(ras.seg == label, noisy.seg == label) >= 0.6, label
    # Heights: each cell keeps its highest of a few noisy samples, about +1 sigma (3 mm) high.
    both = ras.object_mask & (ras.seg == noisy.seg)
    diff = noisy.height[both] - ras.height[both]
    assert 0.0 < np.median(diff) < 0.005 and np.median(np.abs(diff)) < 0.005
    # Noisy depth lifts some floor points into the box: they are height, never label, and stay black.
    bare = ~noisy.object_mask
    assert (noisy.height[bare] > 0).mean() > 0.3 and (noisy.color[bare] == 0).all()
    clean = observe_camera(world, REALSENSE_D455)
    assert (clean.height[~clean.object_mask] == 0).all()


def test_realsense_noise_only_with_rng(world):
    world.load(_single_cube_case(0.52, 0.03, 0.2))
    a = render(world.client, REALSENSE_D455)
    b = render(world.client, REALSENSE_D455)
    clean = render(world.client, REALSENSE_D455.without_noise())
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.depth, clean.depth)
    np.testing.assert_array_equal(a.rgb, clean.rgb)
    noisy = render(world.client, REALSENSE_D455, np.random.default_rng(1))
    np.testing.assert_array_equal(noisy.seg, clean.seg)
    dd = (noisy.depth - clean.depth).astype(np.float64)
    assert abs(dd.mean()) < 1e-4 and 0.0028 < dd.std() < 0.0032
    mid = (clean.rgb > 20) & (clean.rgb < 235)  # away from clipping at 0 and 255
    dc = noisy.rgb.astype(np.float64)[mid] - clean.rgb[mid]
    assert 2.7 < dc.std() < 3.3
    assert render(world.client, ORACLE, np.random.default_rng(1)).depth.tolist() == \
        render(world.client, ORACLE).depth.tolist()  # a noiseless camera ignores rng


# --- geometry of one cube ----------------------------------------------------------------------------
@pytest.mark.parametrize("camera", [ORACLE, REALSENSE_D455.without_noise(), REALSENSE_D455],
                         ids=["oracle", "realsense", "realsense-noisy"])
def test_cube_top_back_projects_to_its_true_position(world, camera):
    world.load(_single_cube_case(0.55, 0.06, 0.3))
    body = world.blocks[0].body
    pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=world.client)
    rot = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    top = np.array(pos) + rot @ (0, 0, 0.0225)  # true centre of the top face
    rgbd = render(world.client, camera, np.random.default_rng(2) if camera.has_noise else None)
    # The pixel nearest the projected top centre sees the cube and back-projects onto it.
    u, v, d = camera.project(top)
    ui, vi = int(round(float(u))), int(round(float(v)))
    assert rgbd.seg[vi, ui] == body
    point = camera.back_project(ui, vi, rgbd.depth[vi, ui])
    tol = 0.003 if camera.has_noise else 0.002
    assert np.linalg.norm(point - top) < tol
    if not camera.has_noise:
        assert abs(rgbd.depth[vi, ui] - d) < 2e-4
    # The whole top face: its points lie on the face and are centred on the true centre.
    pts, _, ids = pointcloud(rgbd)
    face = pts[(ids == body) & (np.abs(pts[:, 2] - top[2]) < 0.012)]
    local = (face - top) @ rot
    assert len(face) > 500
    assert np.abs(local[:, :2]).max() < 0.0225 + 0.002
    assert np.linalg.norm(face.mean(0)[:2] - top[:2]) < 0.001
    assert abs(np.median(face[:, 2]) - top[2]) < (0.001 if camera.has_noise else 2e-4)


def test_oracle_pixels_are_exactly_the_projected_cube_footprint(world):
    world.load(_single_cube_case(0.47, -0.04, 0.0))
    body = world.blocks[0].body
    pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=world.client)
    rot = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    rgbd = render(world.client, ORACLE)
    v, u = np.mgrid[0:ORACLE.intrinsics.height, 0:ORACLE.intrinsics.width]
    top_z = pos[2] + (rot @ (0, 0, 0.0225))[2]
    world_pts = ORACLE.back_project(u, v, np.full(u.shape, ORACLE.position[2] - top_z))
    local = (world_pts - np.array(pos)) @ rot
    inside = (np.abs(local[..., 0]) < 0.0225) & (np.abs(local[..., 1]) < 0.0225)
    seen = rgbd.seg == body
    assert inside.sum() > 700
    assert (inside != seen).sum() <= 4  # exact up to pixel centres lying on an edge


# --- heightmap details, gripper ----------------------------------------------------------------------
def test_heightmap_labels_come_only_from_the_mapping(world):
    world.load(_single_cube_case(0.5, 0.0, 0.0))
    rgbd = render(world.client, ORACLE_FAST)
    body = world.blocks[0].body
    unlabelled = heightmap_from_rgbd(rgbd, world.workspace, {})
    labelled = heightmap_from_rgbd(rgbd, world.workspace, {body: 7}, target_label=7)
    assert (unlabelled.seg == 0).all() and unlabelled.height.max() > 0.04
    assert set(np.unique(labelled.seg)) == {0, 7} and labelled.target_mask.sum() > 400
    np.testing.assert_array_equal(labelled.height, unlabelled.height)
    # The cube's cells: top colour, about the cube's area (22.5 x 22.5 cells).
    assert 22 ** 2 <= labelled.target_mask.sum() <= 24 ** 2
    assert labelled.color[labelled.target_mask].mean(0)[0] > 100


def test_gripper_is_invisible_when_parked_and_seen_over_the_workspace(world):
    world.load(_single_cube_case(0.45, 0.1, 0.0))
    pads = set(world.gripper.pads)
    for cam in (ORACLE, REALSENSE_D455.without_noise()):
        seen = set(np.unique(render(world.client, cam).seg).tolist())
        assert not seen & pads, cam
        assert _body_ids(world) <= seen
    # Over the workspace the same pads are seen (so the check above can fail), with label 0.
    world.gripper.teleport((0.6, -0.1, 0.1), 0.0, PAD_GAP_OPEN)
    try:
        assert pads <= set(np.unique(render(world.client, ORACLE).seg).tolist())
        obs = observe_camera(world)
        assert obs.height[obs.seg == 0].max() > 0.1
    finally:
        world.gripper.park()
    obs = observe_camera(world)
    assert (obs.height[obs.seg == 0] == 0).all()


def test_highest_point_wins_each_cell_and_the_box_crops():
    # A synthetic frame: 1 mm pixels at 1 m depth, so 2x2 pixels share each 2 mm cell.
    cam = Camera.from_euler(Intrinsics(8, 8, 1000.0, 1000.0, 3.5, 3.5), (0.5, 0.0, 1.0), near=0.1, far=2.0)
    depth = np.full((8, 8), 1.0 + 0.0004, np.float32)  # the floor, 0.4 mm below the table: cropped
    seg = np.full((8, 8), 9, np.int32)
    rgb = np.full((8, 8, 3), 200, np.uint8)
    depth[0, 0], seg[0, 0] = 1.0 - 0.030, 5  # two bodies in one cell: the higher one must win
    depth[0, 1], seg[0, 1] = 1.0 - 0.020, 6
    depth[1, 0], seg[1, 0] = 1.0 - 0.025, 5
    depth[7, 7], seg[7, 7] = 1.0 - 0.6, 5  # above the workspace box (z 0.6 > 0.4): cropped
    depth[7, 6], seg[7, 6] = 1.0 - 0.010, -1  # nothing drawn here: dropped
    frame = RGBD(rgb=rgb, depth=depth, seg=seg, camera=cam)
    obs = heightmap_from_rgbd(frame, body_to_label={5: 1, 6: 2}, table_ids=(9,))
    r, c = WORKSPACE.world_to_pix(cam.back_project(1, 0, depth[0, 1])[:2])
    assert (WORKSPACE.world_to_pix(cam.back_project(0, 1, depth[1, 0])[:2]) == (r, c)).all()
    occupied = np.argwhere(obs.height > 0)
    assert [tuple(x) for x in occupied] == [(r, c)]
    assert obs.seg[r, c] == 1 and obs.target_mask.sum() == 1
    assert math.isclose(float(obs.height[r, c]), 0.030 + 0.0001, abs_tol=1e-6)
    assert (obs.color[obs.height == 0] == 0).all() and (obs.color[r, c] == 200).all()
    # Lift the floor into the box: it counts as surface (height, label 0) but is painted black.
    frame2 = RGBD(rgb=rgb, depth=np.where(seg == 9, np.float32(1.0 - 0.002), depth), seg=seg, camera=cam)
    obs2 = heightmap_from_rgbd(frame2, body_to_label={5: 1, 6: 2}, table_ids=(9,))
    floor = (obs2.seg == 0) & (obs2.height > 0)
    assert floor.sum() >= 9 and np.allclose(obs2.height[floor], 0.0021, atol=1e-6)
    assert (obs2.color[floor] == 0).all()
