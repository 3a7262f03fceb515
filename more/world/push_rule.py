"""The one rule that judges a push, for planning, execution, the PPN baseline and the robot stage.

A push is *faulty* when the simulator (or the robot) refused it, when the world blew up, or when a
block whose centre was on the table before it is off the table after it. Planning prunes a faulty
push from the search (docs/REFERENCE.md §5 rejects a push when *any* block is outside afterwards;
here only the blocks the push itself sends off count, so a block lost earlier does not make every
later push invalid); execution carries it out and reports the same verdict: ``target_off_table``
ends the episode, ``block_off_table`` is recorded. Because both sides call ``push_fault`` on the
same outcome, a push that planning rejects is exactly one that execution would call faulty.
"""

from __future__ import annotations

from collections.abc import Iterable

FAULTS = ("start_in_collision", "blowup", "refused", "target_off_table", "block_off_table")
"""Every verdict but ``""`` (a valid push), most severe first after the simulator's own refusals."""


def push_fault(valid: bool, reason: str, before: Iterable[int], after: Iterable[int], target: int) -> str:
    """The verdict on one push: ``""`` when valid, else one of ``FAULTS``.

    Args:
        valid: the push was carried out and the world did not blow up.
        reason: the refusal's reason when not ``valid`` (``start_in_collision``, ``blowup``, or a
            robot's own); an empty or unknown reason reads ``refused``.
        before / after: indices of the blocks whose centre is off the table before / after the push.
        target: the target's index.
    """
    if not valid:
        return reason if reason in FAULTS else "refused"
    sent_off = set(after) - set(before)
    if target in sent_off:
        return "target_off_table"
    return "block_off_table" if sent_off else ""
