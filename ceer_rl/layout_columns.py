"""Where one observation layout's terms sit inside another's: the columns a policy reads.

A layout (``CeerVectorEnv.observation_layout()``) lists per group its terms with ``start``,
``stop``, ``width``, ``history`` (newest first, ``width`` values per step) and ``scale``. A policy
trained on layout ``narrow`` can read an env laid out as ``wide`` when every term it reads is
there with the same width and scale and at least its history: its columns are then the first
``history * width`` of that term's (the newest values), in ``narrow``'s order.
"""

from __future__ import annotations

import numpy as np


def layout_columns(wide: dict, narrow: dict, groups) -> dict[str, np.ndarray] | None:
    """Per group of ``groups``, the columns of ``wide`` that hold ``narrow``'s terms in ``narrow``'s
    order; None if a term is missing from ``wide``, has another width or scale, or less history."""
    view = {}
    for g in groups:
        have = {t["term"]: t for t in wide.get(g, [])}
        cols: list[int] = []
        for t in narrow.get(g, []):
            w = have.get(t["term"])
            if (w is None or w["width"] != t["width"] or w["scale"] != t["scale"]
                    or w["history"] < t["history"]):
                return None
            cols += range(w["start"], w["start"] + t["history"] * t["width"])
        view[g] = np.array(cols, dtype=np.int64)
    return view
