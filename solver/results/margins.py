"""The round-off and tie rules of every reported force and margin (docs/results.md, margins).

The margins themselves are read off a solution's forces by the compiled read-out
(solver/kernels/reader.pyx, ``Reader.contacts``), from ``t`` alone, so that a reported margin
always recomputes from the reported forces; tests/reference_readout.py is their definition in numpy.

Round-off: a reported number within ``ROUND_OFF`` of the result's largest force
(moments compared through the length scale ``L``) is reported as 0, since the
solver finds the forces to about that relative accuracy; so a contact at the
edge of its cone shows ``f_n = 0``, not ``−8e-09 N``.
"""

from __future__ import annotations

from ..kernels.reader import tie_cut

#: Relative accuracy of a solved ``t``: an interior-point answer ends a little inside the bounds it
#: meets (seen: f_n = 1.9e-7 N beside 9 N forces in paper-4.2, for a bound f_n ≥ 0).
ROUND_OFF = 1e-7

#: Margins within this of the smallest (relative, and absolute in N) tie: each is named, in input order.
TIE_TOLERANCE = 1e-6


def grasp_margin(names: list[str], margins: list[float | None]) -> tuple[float | None, list[str]]:
    """The smallest margin and every name that has it, in input order (None, [] when none has one).

    Tie rule: margins within ``TIE_TOLERANCE`` (relative, and absolute in N) of the
    smallest count as equal, and each such name is given.
    """
    given = [v for v in margins if v is not None]
    if not given:
        return None, []
    smallest = min(given)
    if smallest != smallest:
        raise ValueError(f"no smallest margin among {margins!r} (a NaN?)")
    cut = tie_cut(smallest, TIE_TOLERANCE)
    return smallest, [name for name, v in zip(names, margins, strict=True) if v is not None and v <= cut]
