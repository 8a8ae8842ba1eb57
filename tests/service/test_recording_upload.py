"""The recording upload path (issue 18, items 1, 9 and 12): one stated sign convention with an
explicit ``sign`` on upload, CSV delimiters and the decimal comma, gzip-compressed uploads and
the recordings route's own body limit (the 2 MB limit stays on every other route)."""

from __future__ import annotations

import gzip
import json
from typing import Any

import numpy as np
import pytest

LINE: dict[str, Any] = {
    "id": "U1",
    "name": "upload line",
    "track": "zhai-2004",
    "sections": [{"id": "A", "start_m": 0, "end_m": 1000}],
}
DX = 0.25


def _detail(r) -> list[dict[str, Any]]:
    body = r.json()
    assert isinstance(body["detail"], list), body
    return body["detail"]


def _profile(length_m: float = 1000.0) -> tuple[np.ndarray, np.ndarray]:
    """A 10 m sine of 2 mm and one 20 mm dip (negative: low) of 8 m at 300 m, in mm."""
    x = np.arange(0.0, length_m + DX / 2, DX)
    y = 2.0 * np.sin(2 * np.pi * x / 10.0)
    u = (x - 300.0) / 8.0
    y -= np.where(np.abs(u) <= 0.5, 10.0 * (1 + np.cos(2 * np.pi * u)), 0.0)
    return x, np.round(y, 4)


def _csv(x, y, sep: str = ",", decimal: str = ".") -> bytes:
    def num(v: float) -> str:
        return f"{v:.8g}".replace(".", decimal)

    rows = [f"{num(a)}{sep}{num(b)}" for a, b in zip(x, y, strict=True)]
    return "\n".join([f"chainage_m{sep}longitudinal_level_mm", *rows, ""]).encode()


@pytest.fixture
def line(client):
    r = client.post("/lines", json=LINE)
    assert r.status_code == 201, r.text
    return r.json()


@pytest.fixture(scope="module")
def line_module_client(make_module_client):
    """One client with the line, for the module's refused uploads (they store nothing)."""
    c = make_module_client()
    r = c.post("/lines", json=LINE)
    assert r.status_code == 201, r.text
    return c


def _upload_csv(client, content: bytes, filename: str = "run.csv", **data: str):
    return client.post(
        f"/lines/{LINE['id']}/recordings",
        files={"file": (filename, content, "text/csv")},
        data={"name": "run", **data},
    )


def _stored(client, rec: dict) -> dict:
    return client.get(f"/recordings/{rec['id']}/profile").json()


# ---- item 1: the sign convention ------------------------------------------------------------


@pytest.mark.parametrize("how", ["csv", "json"])
def test_down_positive_and_down_negative_uploads_of_mirrored_data_store_the_same_profile(
    client, line, how
):
    """The stored convention is down_negative (a dip is negative): a down_positive upload of
    the mirrored values is stored negated, so both give one profile and one quality."""
    x, y = _profile()
    recs = []
    for sign, values in (("down_negative", y), ("down_positive", -y), (None, y)):
        extra = {} if sign is None else {"sign": sign}
        if how == "csv":
            r = _upload_csv(client, _csv(x, values), **extra)
        else:
            body = {
                "name": "run",
                "chainage_m": x.tolist(),
                "longitudinal_level_mm": values.tolist(),
            }
            r = client.post(f"/lines/{LINE['id']}/recordings", json={**body, **extra})
        assert r.status_code == 201, r.text
        recs.append(r.json())
    assert [r["sign"] for r in recs] == ["down_negative", "down_positive", "down_negative"]
    profiles = [_stored(client, r) for r in recs]
    for p in profiles:
        assert np.allclose(p["longitudinal_level_mm"], y, atol=1e-9)
        assert p["sign"] == "down_negative"
    assert profiles[1]["d1_mm"] == profiles[0]["d1_mm"]
    # the quality reads the stored convention: the 20 mm dip at 300 m is a negative D1 peak
    q0, q1 = recs[0]["quality"], recs[1]["quality"]
    assert q0["sd"] == q1["sd"] and q0["isolated_defects"] == q1["isolated_defects"]
    dips = [d for d in q0["isolated_defects"] if abs(d["chainage_m"] - 300.0) < 2.0]
    assert dips and all(d["signed_mm"] < 0 for d in dips), q0["isolated_defects"]


@pytest.mark.parametrize("how", ["csv", "json"])
def test_an_unknown_sign_is_a_422_naming_the_field(line_module_client, how):
    client = line_module_client  # a 422: nothing stored
    x, y = _profile()
    if how == "csv":
        r = _upload_csv(client, _csv(x, y), sign="up")
    else:
        r = client.post(
            f"/lines/{LINE['id']}/recordings",
            json={
                "name": "r",
                "chainage_m": x.tolist(),
                "longitudinal_level_mm": y.tolist(),
                "sign": "up",
            },
        )
    assert r.status_code == 422, r.text
    item = _detail(r)[0]
    assert item["loc"] == ["body", "sign"]
    assert "down_negative" in item["msg"] and "down_positive" in item["msg"], item["msg"]
    assert client.get(f"/lines/{LINE['id']}/recordings").json()["items"] == []


def test_the_recording_format_is_served_for_the_form(client):
    r = client.get("/recording-format")
    assert r.status_code == 200, r.text
    fmt = r.json()
    assert [s["value"] for s in fmt["signs"]] == ["down_negative", "down_positive"]
    assert fmt["default_sign"] == "down_negative" and fmt["stored_sign"] == "down_negative"
    assert fmt["delimiters"] == [",", ";", "\t"]
    assert fmt["max_upload_bytes"] > 6_000_000 and fmt["gzip"] is True
    assert fmt["columns"][:2] == ["chainage_m", "longitudinal_level_mm"]


# ---- item 12: delimiters and the decimal comma ---------------------------------------------


@pytest.mark.parametrize("sep", [";", "\t"], ids=["semicolon", "tab"])
@pytest.mark.parametrize("decimal", [".", ","], ids=["point", "comma"])
def test_semicolon_and_tab_delimiters_with_a_decimal_point_or_comma(client, line, sep, decimal):
    x, y = _profile()
    r = _upload_csv(client, _csv(x, y, sep, decimal))
    assert r.status_code == 201, r.text
    rec = r.json()
    assert rec["samples"] == x.size and (rec["from_m"], rec["to_m"]) == (0, 1000)
    p = _stored(client, rec)
    assert np.allclose(p["chainage_m"], x, atol=1e-9)
    assert np.allclose(p["longitudinal_level_mm"], y, atol=1e-9)


def test_the_example_row_of_the_issue_is_read_right(client, line):
    """``12000,25;-1,5``: chainage 12000.25 m, level -1.5 mm."""
    x = 12000.0 + np.arange(0.0, 100.0 + DX / 2, DX)
    y = np.round(2.0 * np.sin(2 * np.pi * x / 10.0), 4)
    y[1] = -1.5
    y[0], y[2] = -1.0, -1.0
    content = _csv(x, y, ";", ",")
    assert b"\n12000,25;-1,5\n" in content
    sections = [{"id": "A", "start_m": 12000, "end_m": 12100}]
    r = client.put("/lines/U1", json={**LINE, "sections": sections})
    assert r.status_code == 200, r.text
    r = _upload_csv(client, content)
    assert r.status_code == 201, r.text
    p = _stored(client, r.json())
    assert p["chainage_m"][1] == 12000.25 and p["longitudinal_level_mm"][1] == -1.5


def test_a_decimal_comma_with_a_comma_delimiter_is_a_422_naming_the_fix(line_module_client):
    client = line_module_client  # a 422: nothing stored
    x, y = _profile()
    r = _upload_csv(client, _csv(x, y, ",", ","))
    assert r.status_code == 422, r.text
    msg = _detail(r)[0]["msg"]
    assert "decimal comma" in msg and "semicolon" in msg, msg
    assert client.get(f"/lines/{LINE['id']}/recordings").json()["items"] == []


@pytest.mark.parametrize(
    "header, word",
    [
        ("chainage_m longitudinal_level_mm", "delimiter"),  # spaces: no delimiter found
        ("chainage_m;longitudinal_level_mm,longitudinal_level_right_mm", "mixes"),
        ("chainage_m|longitudinal_level_mm", "delimiter"),
    ],
)
def test_a_header_without_a_known_delimiter_is_a_422_naming_the_fix(
    line_module_client, header, word
):
    r = _upload_csv(line_module_client, f"{header}\n0 1\n".encode())
    assert r.status_code == 422, r.text
    item = _detail(r)[0]
    assert word in item["msg"] and "semicolon" in item["msg"] and "tab" in item["msg"], item
    assert item["loc"][0] == "body"


# ---- item 9: large recordings, gzip and the body limit --------------------------------------


def _long_csv(length_m: float) -> tuple[bytes, np.ndarray, np.ndarray]:
    x = np.arange(0.0, length_m + DX / 2, DX)
    y = np.round(1.5 * np.sin(2 * np.pi * x / 10.0) + 0.8 * np.sin(2 * np.pi * x / 23.0), 3)
    rows = "\n".join(f"{a:.2f},{b:.3f}" for a, b in zip(x, y, strict=True))
    return ("chainage_m,longitudinal_level_mm\n" + rows + "\n").encode(), x, y


@pytest.fixture(scope="module")
def hundred_km() -> tuple[bytes, np.ndarray, np.ndarray]:
    """A 100 km recording at 0.25 m: about 6 MB of CSV."""
    content, x, y = _long_csv(100_000.0)
    assert 5_500_000 < len(content) < 8_000_000, len(content)
    return content, x, y


@pytest.mark.slow  # a 100 km recording, twice (75 s on the loaded box)
def test_a_100_km_recording_uploads_plain_and_gzipped(client, hundred_km):
    content, x, y = hundred_km
    r = client.post(
        "/lines",
        json={**LINE, "id": "U100", "sections": [{"id": "A", "start_m": 0, "end_m": 100_000}]},
    )
    assert r.status_code == 201, r.text
    packed = gzip.compress(content)
    assert len(packed) < len(content) / 2
    for name, data in (("long.csv", content), ("long.csv.gz", packed)):
        r = client.post(
            "/lines/U100/recordings",
            files={"file": (name, data, "application/octet-stream")},
            data={"name": name},
        )
        assert r.status_code == 201, (name, r.text[:500])
        rec = r.json()
        assert rec["samples"] == x.size and rec["to_m"] == 100_000.0
        p = _stored(client, rec)
        assert np.allclose(p["longitudinal_level_mm"][::997], y[::997], atol=1e-9)


def test_a_gzip_content_encoded_json_body_is_read(client, line):
    x, y = _profile()
    body = {"name": "gz", "chainage_m": x.tolist(), "longitudinal_level_mm": y.tolist()}
    r = client.post(
        f"/lines/{LINE['id']}/recordings",
        content=gzip.compress(json.dumps(body).encode()),
        headers={"content-type": "application/json", "content-encoding": "gzip"},
    )
    assert r.status_code == 201, r.text
    assert np.allclose(_stored(client, r.json())["longitudinal_level_mm"], y, atol=1e-9)
    r = client.post(
        f"/lines/{LINE['id']}/recordings",
        content=b"not gzip at all",
        headers={"content-type": "application/json", "content-encoding": "gzip"},
    )
    assert r.status_code == 422 and "gzip" in _detail(r)[0]["msg"], r.text
    r = client.post(
        f"/lines/{LINE['id']}/recordings",
        content=json.dumps(body).encode(),
        headers={"content-type": "application/json", "content-encoding": "br"},
    )
    assert r.status_code == 415 and "gzip" in _detail(r)[0]["msg"], r.text


def test_an_over_limit_recording_gets_the_limit_and_what_to_do(make_client):
    """The recordings route's own limit (here lowered to 1 MB), named with the setting, and the
    advice to gzip the file; the 2 MB limit stays on other routes."""
    c = make_client(max_recording_body_bytes=1_000_000)
    assert c.post("/lines", json=LINE).status_code == 201
    content, _, _ = _long_csv(20_000.0)  # about 1.2 MB
    assert len(content) > 1_000_000
    r = _upload_csv(c, content)
    assert r.status_code == 413, r.text[:300]
    msg = _detail(r)[0]["msg"]
    assert "1 MB" in msg and "TRACKVIB_MAX_RECORDING_BODY_BYTES" in msg and "gzip" in msg, msg
    # gzipped, the same recording fits
    r = _upload_csv(c, gzip.compress(content), filename="run.csv.gz")
    assert r.status_code == 201, r.text[:300]
    # the 2 MB limit of every other route is kept
    big = {**LINE, "id": "U2", "description": "x" * 2_100_000}
    r = c.post("/lines", json=big)
    assert r.status_code == 413 and "TRACKVIB_MAX_BODY_BYTES" in _detail(r)[0]["msg"], r.text


def test_a_gzip_that_unpacks_beyond_the_limit_is_refused(line_module_client):
    client = line_module_client  # a 413: nothing stored
    from trackvib.geometry.recording import MAX_CSV_BYTES

    head = b"chainage_m,longitudinal_level_mm\n"  # level 1: quick to pack, ~0.4 MB
    bomb = gzip.compress(head + b"0" * (MAX_CSV_BYTES + 10), compresslevel=1)
    r = _upload_csv(client, bomb, filename="bomb.csv.gz")
    assert r.status_code == 413, r.text[:300]
    msg = _detail(r)[0]["msg"]
    assert f"{MAX_CSV_BYTES / 1e6:g} MB" in msg and "decompress" in msg, msg
    assert client.get(f"/lines/{LINE['id']}/recordings").json()["items"] == []
