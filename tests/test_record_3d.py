"""The recordings' 3-D view, read back from real ``.rrd`` files: blocks of a real PyBullet world as
their prisms (static, once) at their poses (per step), the table and workspace (static), the push and
grasp paths, the robot camera as a pinhole with its image, the height colormap; ``record=live``
streams to a running viewer (a real ``rerun`` server saving what it receives)."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rerun_server import headless_server, listening

from more.viz import Recorder
from more.viz.recorder3d import PUSH_ARROW_Z
from more.viz.scene3d import pad_boxes, prism_mesh
from more.viz.view import live_url
from more.world.blocks import SHAPES
from more.world.camera import Intrinsics
from more.world.frame import Frame
from more.world.suites import training_suite
from more.world.world import World

RERUN = Path(sys.executable).parent / "rerun"


def chunks(path: Path) -> list:
    from rerun.chunk import RrdReader

    return list(RrdReader(path).stream())


def columns(cs: list, entity: str, static: bool | None = None) -> dict[str, list]:
    """Every column of ``entity``'s chunks (static only, temporal only, or both), rows concatenated."""
    out: dict[str, list] = {}
    for c in cs:
        if c.entity_path.lstrip("/") != entity or (static is not None and c.is_static != static):
            continue
        batch = c.to_record_batch()
        for name in batch.schema.names:
            out.setdefault(name, []).extend(batch.column(name).to_pylist())
    return out


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_prism_meshes_are_closed_and_face_outwards(name):
    shape = SHAPES[name]
    v, t = prism_mesh(shape)
    a, b, c = (v[t[:, k]].astype(float) for k in range(3))
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6  # > 0 only when every face points out
    assert volume == pytest.approx(shape.footprint_area * shape.height, rel=1e-4)
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert (counts == 2).all()  # closed: each edge shared by exactly two triangles


def test_pads_straddle_the_grasp_point_across_the_closing_axis():
    centres, half, yaw = pad_boxes((0.5, 0.0), 0.0, 0.01, gap=0.05)  # angle 0 closes along world y
    np.testing.assert_allclose(centres[:, :2], [[0.5, -0.025], [0.5, 0.025]])
    assert centres[0, 2] == pytest.approx(0.01 + half[0, 2]) and yaw == 0.0


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    """A recording of a real world's state, a push, a grasp and a camera frame, and the blocks logged."""
    case = training_suite(seed=3, n_cases=1, min_objects=5, max_objects=5)[0]
    path = tmp_path_factory.mktemp("rec3d") / "scene.rrd"
    with World() as world:
        world.load(case)
        blocks = world.placed_blocks()
        k = Intrinsics(width=64, height=48, fx=60.0, fy=60.0, cx=32.0, cy=24.0)
        pose = np.eye(4)
        pose[:3, 3] = (0.5, 0.0, 0.7)
        frame = Frame(rgb=np.full((48, 64, 3), 90, np.uint8), depth=np.zeros((48, 64), np.float32),
                      intrinsics=k, world_from_camera=pose)
        with Recorder(path) as rec:
            rec.log_blocks(blocks, 0)
            rec.log_push_path((0.45, 0.0), (0.55, 0.0), 0.01, 0)
            rec.log_blocks(blocks, 1)  # the same blocks again: no second mesh
            rec.log_grasp_path((0.5, 0.05), 0.3, 0.005, 0.2, 1, success=True)
            rec.log_camera(frame, 1)
    return chunks(path), blocks


def test_blocks_are_static_prisms_at_their_poses_per_step(scene):
    cs, blocks = scene
    for b in blocks:
        entity = f"world/blocks/{b.label}"
        mesh = columns(cs, entity, static=True)
        assert len(mesh["Mesh3D:vertex_positions"]) == 1  # logged once, static
        assert len(mesh["Mesh3D:vertex_positions"][0]) == len(prism_mesh(b.shape)[0])
        pose = columns(cs, entity, static=False)
        assert pose["episode"] == [0, 1]
        np.testing.assert_allclose(pose["Transform3D:translation"][0][0], b.position, atol=1e-6)
        np.testing.assert_allclose(np.asarray(pose["Transform3D:mat3x3"][0][0]).reshape(3, 3).T, b.rotation,
                                   atol=1e-6)  # rerun stores the matrix column-major
    assert not columns(cs, "world/blocks/99")


def test_table_workspace_and_axes_are_static(scene):
    cs, _ = scene
    for entity, component in (("world/table", "Boxes3D:half_sizes"), ("world/workspace", "LineStrips3D:strips"),
                              ("world", "ViewCoordinates:xyz")):
        assert columns(cs, entity, static=True)[component], entity
        assert not columns(cs, entity, static=False), entity


def test_push_grasp_and_camera_are_drawn_in_3d(scene):
    cs, _ = scene
    push = columns(cs, "world/actions/push")
    np.testing.assert_allclose(push["Arrows3D:origins"][0][0], [0.45, 0.0, PUSH_ARROW_Z])  # above the blocks
    np.testing.assert_allclose(push["Arrows3D:vectors"][0][0], [0.1, 0.0, 0.0], atol=1e-9)
    pads = columns(cs, "world/actions/push/pads")["LineStrips3D:strips"][0][0]
    np.testing.assert_allclose(pads, [[0.45, 0.0, 0.01], [0.55, 0.0, 0.01]], atol=1e-9)  # at the pads' height
    strip = columns(cs, "world/actions/grasp")["LineStrips3D:strips"][0][0]
    assert [p[2] for p in strip] == pytest.approx([0.2, 0.005, 0.2])
    assert len(columns(cs, "world/actions/grasp/pads")["Boxes3D:centers"][0]) == 2
    cam = columns(cs, "world/camera")
    np.testing.assert_allclose(cam["Transform3D:translation"][0][0], [0.5, 0.0, 0.7])
    assert cam["Pinhole:resolution"][0] == [[64.0, 48.0]]
    assert columns(cs, "world/camera/image")
    # the actions of step 0 are cleared when the state of step 1 is logged
    assert columns(cs, "world/actions")["episode"] == [0, 1]


def test_height_images_carry_a_readable_colormap(tmp_path):
    from tests.test_record import _observation

    path = tmp_path / "h.rrd"
    with Recorder(path) as rec:
        rec.log_observation(_observation(), 0)
    height = columns(chunks(path), "episode/obs/height")
    assert height["DepthImage:colormap"] and height["DepthImage:depth_range"][0][0] == pytest.approx([0.0, 0.06])


def _rows_so_far(path: Path) -> dict:
    """The scalar and text rows `path` holds now; empty while the server has not flushed them.

    The server writes its file as messages arrive, so a read can meet a frame cut off at the
    file's current end: that is "not yet", not a failure.
    """
    if not path.exists():
        return {}
    try:
        cs = chunks(path)
    except RuntimeError:
        return {}
    q, note = columns(cs, "episode/scalars/q"), columns(cs, "episode/text/note")
    return {"q": q["Scalars:scalars"], "note": note} if q and note else {}


def test_live_recording_streams_to_a_running_viewer(tmp_path):
    if not RERUN.exists():
        pytest.skip(f"no rerun executable at {RERUN}")
    received, written = tmp_path / "received.rrd", tmp_path / "file.rrd"
    with headless_server(RERUN, received) as port:  # stops the rerun script and the viewer binary it started
        with Recorder(written, live=live_url(port)) as rec:
            rec.log_scalars(0, q=0.25)
            rec.log_text("episode/text/note", "live", 0)
        got: dict = {}
        for _ in range(100):  # the server writes what it got
            got = _rows_so_far(received)
            if got:
                break
            time.sleep(0.1)
    for _ in range(100):  # the viewer binary goes too (SIGTERM to its group), not only the script that started it
        if not listening(port):
            break
        time.sleep(0.1)
    else:
        pytest.fail(f"a viewer still listens on port {port} after stop_viewer")
    assert got.get("q") == [[0.25]], f"the viewer saved {got} to {received}"  # read while it ran
    # the file written beside the stream has the same rows
    assert columns(chunks(written), "episode/scalars/q")["Scalars:scalars"] == [[0.25]]
    assert columns(chunks(written), "episode/text/note")
