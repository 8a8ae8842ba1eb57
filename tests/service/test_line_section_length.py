"""A line section shorter than one sleeper bay is refused (issue 18 item 4): kilometres typed
as decimals ("12.000" to "12.400") arrive as metres, so the 422 names the field and suggests
km+m. The bay is the line's track sleeper spacing (with the section's own override)."""

from __future__ import annotations

from trackvib.solver.presets import track_preset


def _spacing(preset: str) -> float:
    return float(track_preset(preset)["sleeper"]["spacing_m"])


def _line(sections: list[dict]) -> dict:
    return {"id": "LS", "name": "short sections", "track": "zhai-2004", "sections": sections}


def test_a_section_shorter_than_a_sleeper_bay_is_refused_naming_the_field(client):
    bay = _spacing("zhai-2004")
    short = round(bay / 2, 3)  # 12 to 12.3 m: "12.000-12.300" read as metres
    r = client.post(
        "/lines",
        json=_line(
            [
                {"id": "A", "start_m": 0, "end_m": 12},
                {"id": "B", "start_m": 12, "end_m": 12 + short},
            ]
        ),
    )
    assert r.status_code == 422, r.text
    detail = r.json()["detail"]
    assert [d["loc"] for d in detail] == [["body", "sections", 1, "end_m"]], detail
    msg = detail[0]["msg"]
    assert f"{bay:g} m" in msg and "sleeper" in msg, msg
    assert "km+m" in msg and "12+000" in msg, msg  # 12 m as km is 12+000
    assert client.get("/lines/LS").status_code == 404  # nothing half-written


def test_the_bay_is_the_sections_own_sleeper_spacing(client):
    # a section whose override widens the sleeper spacing to 0.9 m: 0.7 m is now too short,
    # while the same 0.7 m on the preset's 0.6 m bay is accepted
    assert _spacing("zhai-2004") < 0.7 < 0.9
    wide = {"sleeper": {"spacing_m": 0.9}}
    r = client.post(
        "/lines",
        json=_line([{"id": "A", "start_m": 100, "end_m": 100.7, "track": wide}]),
    )
    assert r.status_code == 422, r.text
    assert r.json()["detail"][0]["loc"] == ["body", "sections", 0, "end_m"]
    assert "0.9 m" in r.json()["detail"][0]["msg"]
    ok = client.post("/lines", json=_line([{"id": "A", "start_m": 100, "end_m": 100.7}]))
    assert ok.status_code == 201, ok.text
