"""The viewer layout a recording opens on (stored in every ``.rrd`` as its default blueprint)."""

from __future__ import annotations

from typing import Any

from more.viz.telemetry import disable_rerun_analytics

EYE = {"position": (1.08, 0.0, 0.45), "look_target": (0.5, 0.0, 0.0), "eye_up": (0.0, 0.0, 1.0)}
"""The 3-D view's starting eye: beyond the workspace's far edge (x > 0.724) and above it, looking back at
its centre, so that the view is oriented as the heightmap (rows = +x down the screen, columns = +y to
the right)."""


def default_blueprint(
    obs_path: str = "episode/obs",
    scalars_path: str = "episode/scalars",
    search_path: str = "search",
    world_path: str = "world",
) -> Any:
    """The layout a recording opens on, three columns side by side: the 3-D scene (blocks at their
    poses, the gripper's paths, the robot's camera); the heightmap with the actions (viridis, table
    to block top) above tabs of the colour image with the target tint and the segmentation; the
    search tree (tabs: search state, each simulated state's heightmap on the ``search`` timeline)
    above the scalar time series and the text notes. The time panel starts on the ``episode``
    timeline."""
    disable_rerun_analytics()
    import rerun.blueprint as rrb

    scene = rrb.Spatial3DView(name="Scene", origin=world_path, eye_controls=rrb.EyeControls3D(**EYE),
                              line_grid=False)
    images = rrb.Vertical(
        rrb.Spatial2DView(name="Height + actions", origin=obs_path,
                          contents=["$origin/height", "$origin/actions/**"]),
        rrb.Tabs(
            rrb.Spatial2DView(name="Colour + actions", origin=obs_path,
                              contents=["$origin/color", "$origin/target", "$origin/actions/**"]),
            rrb.Spatial2DView(name="Segmentation", origin=obs_path, contents=["$origin/seg", "$origin/actions/**"]),
        ),
        row_shares=[1, 1],
    )
    search = rrb.Vertical(
        rrb.Tabs(
            rrb.Spatial2DView(name="Search tree", origin=f"{search_path}/tree"),
            rrb.Spatial2DView(name="Search state", origin=f"{search_path}/state"),
            rrb.Spatial2DView(name="Simulated states", origin=f"{search_path}/sim",
                              contents=["$origin/height", "$origin/target"]),
        ),
        rrb.TimeSeriesView(name="Scalars", origin=scalars_path),
        rrb.TextDocumentView(name="Notes", origin="/", contents=["/episode/text/**", "/search/text/**"]),
        row_shares=[4, 2, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(scene, images, search, column_shares=[5, 3, 4]),
        rrb.TimePanel(timeline="episode"),
        collapse_panels=False,
    )
