"""Where a study's check puts its worst value: the first largest envelope value inside the
section, found from the envelope arrays (``settle._chainage_of``), against a walk along the
lists written out here."""

from __future__ import annotations

import numpy as np

from trackvib.service.studies import settle


def _walk(env: dict, channel: str, start: float, end: float) -> float | None:
    best, where = None, None
    for x, v in zip(env["x_m"], env[channel], strict=True):
        if v is not None and start <= x < end and (best is None or v > best):
            best, where = v, x
    return where


def test_chainage_is_the_first_largest_value_inside_the_section():
    quantity, channel = next(iter(settle.ENVELOPE_OF.items()))
    rng = np.random.default_rng(3)
    x = np.round(np.arange(0.0, 300.0, 0.6), 6).tolist()
    values = np.round(rng.uniform(0.0, 1.0, len(x)), 2).tolist()  # rounded: ties occur
    for i in rng.choice(len(x), 80, replace=False):
        values[i] = None
    values[100:140] = [None] * 40  # a stretch not assessed
    env = {"x_m": x, channel: values}
    numeric = settle.numeric_envelopes(env)
    sections = [(0.0, 50.0), (60.0, 84.0), (59.9, 60.0), (250.0, 300.0), (299.5, 320.0)]
    for start, end in [*sections, (x[100], x[139])]:
        sec = {"start_m": start, "end_m": end}
        assert settle._chainage_of(quantity, sec, numeric) == _walk(env, channel, start, end)
    # a section with no value at all: no chainage
    assert settle._chainage_of(quantity, {"start_m": x[101], "end_m": x[139]}, numeric) is None
    # the section's own key wins where the quantity has one
    if settle.AT_KEYS:
        q, key = next(iter(settle.AT_KEYS.items()))
        assert settle._chainage_of(q, {"start_m": 0.0, "end_m": 1.0, key: 12.5}, numeric) == 12.5
