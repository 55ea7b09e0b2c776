"""What a check of the paper's claims says: the :class:`Verdict` words and the :class:`Claim` record.

A verdict is ``"yes"`` only where the paper's claim holds in direction and within the tolerance stated
in :mod:`.tolerances`; ``"partly"`` where the direction holds but not the size (or holds for some of the
claim's parts); ``"no"`` where it does not hold; ``"not tested"`` where the runs cannot tell.
"""

from __future__ import annotations

from typing import TypedDict

from weaver_sandbox.core.enums import WordEnum


class Verdict(WordEnum):
    """A check's verdict; ``str()``, format and JSON are the bare word, so reproduce.json and the report
    read exactly as with plain strings (and are read back as such; :class:`~weaver_sandbox.core.enums.WordEnum`)."""

    YES = "yes"
    PARTLY = "partly"
    NO = "no"
    NOT_TESTED = "not tested"


YES, PARTLY, NO, NOT_TESTED = Verdict.YES, Verdict.PARTLY, Verdict.NO, Verdict.NOT_TESTED
VERDICTS: tuple[Verdict, ...] = tuple(Verdict)


class Claim(TypedDict):
    """One of the paper's claims judged against the runs, as written to reproduce.json (keys in this
    order): ``paper`` cites the paper's result, ``sandbox`` what the runs show, ``tolerance`` when the
    verdict is "yes". Read back from JSON the verdict is a plain ``str`` equal to the :class:`Verdict`."""

    id: str
    claim: str
    paper: str
    sandbox: str
    verdict: Verdict | str
    tolerance: str


def claim(id_: str, claim: str, paper_text: str, sandbox: str, verdict: Verdict, tolerance: str) -> Claim:
    """A :class:`Claim` with its keys in the reproduce.json order."""
    return {"id": id_, "claim": claim, "paper": paper_text, "sandbox": sandbox, "verdict": verdict,
            "tolerance": tolerance}


def graded(direction: bool, within: bool, some: bool = False) -> Verdict:
    """``yes`` if the direction holds and the size is within tolerance; ``partly`` if only the direction
    holds (or ``some`` part of the claim does); ``no`` otherwise."""
    if direction and within:
        return YES
    return PARTLY if direction or some else NO
