"""The viewer layout a recording opens on (stored in every ``.rrd`` as its default blueprint)."""

from __future__ import annotations

from typing import Any

from more.viz.telemetry import disable_rerun_analytics


def default_blueprint(
    obs_path: str = "episode/obs",
    scalars_path: str = "episode/scalars",
    search_path: str = "search",
) -> Any:
    """The layout a recording opens on: left, the colour image with the target tint and the actions
    (large), segmentation and height below; right, the scalar time series, the search tree / search
    state / each simulated state's heightmap (tabs; the latter on the ``search`` timeline) and the
    text notes. The time panel starts on the ``episode`` timeline."""
    disable_rerun_analytics()
    import rerun.blueprint as rrb

    obs = rrb.Vertical(
        rrb.Spatial2DView(
            name="Colour + actions",
            origin=obs_path,
            contents=["$origin/color", "$origin/target", "$origin/actions/**"],
        ),
        rrb.Horizontal(
            rrb.Spatial2DView(
                name="Segmentation", origin=obs_path, contents=["$origin/seg", "$origin/actions/**"]
            ),
            rrb.Spatial2DView(
                name="Height", origin=obs_path, contents=["$origin/height", "$origin/actions/**"]
            ),
        ),
        row_shares=[3, 2],
    )
    side = rrb.Vertical(
        rrb.TimeSeriesView(name="Scalars", origin=scalars_path),
        rrb.Tabs(
            rrb.Spatial2DView(name="Search tree", origin=f"{search_path}/tree"),
            rrb.Spatial2DView(name="Search state", origin=f"{search_path}/state"),
            rrb.Spatial2DView(name="Simulated states", origin=f"{search_path}/sim",
                              contents=["$origin/height", "$origin/target"]),
        ),
        rrb.TextDocumentView(name="Notes", origin="/", contents=["/episode/text/**", "/search/text/**"]),
        row_shares=[2, 3, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(obs, side, column_shares=[3, 2]),
        rrb.TimePanel(timeline="episode"),
        collapse_panels=False,
    )
