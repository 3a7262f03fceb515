"""The case API under its contract name (docs/DESIGN.md §4): ``more.cases.load(path) -> Case``, ``save``,
``CaseError``. The code lives in ``more.world.cases``; the project itself imports it from there."""

from more.world.cases import Case, CaseError, CaseObject, dumps, load, load_dir, loads, save

__all__ = ["Case", "CaseError", "CaseObject", "dumps", "load", "load_dir", "loads", "save"]
