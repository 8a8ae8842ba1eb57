"""The calibration form asks for a recording when the measurement's kind needs one (real headless
Chromium). A 600 m line has two recordings, one covering the axle-box measurement (200 to 300 m),
one too short; the service says an axle-box calibration needs a recording (GET
/measurement-kinds). The form shows the chooser with the covering recording only, and the
calibration it starts carries that recording_id (the request the page sends and the calibration
the service holds). A recording uploaded on the page (the upload in the recording box) joins the
chooser at once. The job is then cancelled: the fit itself is not waited for here (the REST
test tests/service/test_calibration_acceleration_rest.py runs one). Last the measurements'
Delete: the one the calibration uses is refused (409, the service's words shown), an unused
one leaves the table and the service's list."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.browser

LINE_ID = "BCALR"
SUB = "subgrade.stiffness_N_per_m"


def _recording(name: str, end_m: float) -> dict:
    x = np.arange(0.0, end_m + 1e-9, 0.25)
    return {
        "name": name,
        "chainage_m": [float(v) for v in x],
        "longitudinal_level_mm": [float(0.5 * np.sin(v / 7.0)) for v in x],
        "sign": "down_negative",
    }


def _setup(server) -> tuple[int, int, int, int]:
    """The line, its two recordings, an unused loaded-deflection measurement, then the axle-box
    one (the newest: the form's first choice); (covering, short, unused, axle-box) ids."""
    line = {"id": LINE_ID, "name": "axle-box form", "track": "seed-ballasted"}
    line["sections"] = [{"id": "A", "start_m": 0, "end_m": 600}]
    r = server.api.post("/lines", json=line)
    assert r.status_code == 201, r.text
    ids = []
    for name, end in (("full run", 600.0), ("short run", 250.0)):
        r = server.api.post(f"/lines/{LINE_ID}/recordings", json=_recording(name, end))
        assert r.status_code == 201, r.text
        ids.append(r.json()["id"])
    x = np.arange(400.0, 450.0 + 1e-9, 0.5)
    unused = {
        "kind": "loaded_deflection",
        "name": "spare deflections",
        "chainage_m": [float(v) for v in x],
        "deflection_mm": [1.0 + 0.1 * float(np.sin(v)) for v in x],
        "axle_load_kN": 180,
    }
    r = server.api.post(f"/lines/{LINE_ID}/measurements", json=unused)
    assert r.status_code == 201, r.text
    ids.append(r.json()["id"])
    x = np.arange(200.0, 300.0 + 1e-9, 0.5)
    meas = {
        "kind": "axle_box_acceleration",
        "name": "in-service coach",
        "chainage_m": [float(v) for v in x],
        "acceleration_m_per_s2": [float(0.3 * np.sin(v)) for v in x],
        "vehicle": "manchester-coach",
        "speed_kmh": 120,
        "wheel": 0,
        "sample_rate_Hz": 250,
    }
    r = server.api.post(f"/lines/{LINE_ID}/measurements", json=meas)
    assert r.status_code == 201, r.text
    return ids[0], ids[1], ids[2], r.json()["id"]


def _offered(page) -> list[str]:
    return page.eval_on_selector_all(
        "[data-testid=cal-recording] option", "os => os.map(o => o.value)"
    )


def _upload_on_the_page(page, server, tmp_path, full: int) -> None:
    """A covering recording uploaded in the calibration's recording box joins the chooser (the
    one chosen stays chosen) and the view's recording choice."""
    csv = tmp_path / "third.csv"
    csv.write_text(
        "chainage_m,longitudinal_level_mm\n"
        + "".join(f"{v:.2f},{0.4 * np.sin(v / 5.0):.4f}\n" for v in np.arange(0.0, 600.01, 0.25))
    )
    page.click("[data-testid=cal-recording-upload] summary")
    page.fill("[data-testid=rec-name]", "third run")
    page.set_input_files("[data-testid=rec-file]", str(csv))
    page.click("[data-testid=rec-upload]")
    page.wait_for_function(
        "() => document.querySelectorAll('[data-testid=cal-recording] option').length === 2"
    )
    recs = server.api.get(f"/lines/{LINE_ID}/recordings").json()["items"]
    new = [r["id"] for r in recs if r["name"] == "third run"]
    assert len(new) == 1, recs
    covering = [str(r["id"]) for r in recs if r["from_m"] <= 200 and r["to_m"] >= 300]
    assert _offered(page) == covering and str(new[0]) in covering, (_offered(page), recs)
    assert page.input_value("[data-testid=cal-recording]") == str(full)
    # the view's own recording choice above knows it too (the view drawn again)
    page.wait_for_selector(
        f"[data-testid=view-recording] option[value='{new[0]}']", state="attached"
    )
    viewed = page.eval_on_selector_all(
        "[data-testid=view-recording] option", "os => os.map(o => o.value)"
    )
    assert viewed == ["", *(str(r["id"]) for r in recs)], (viewed, recs)


def _delete_measurements(page, server, used: int, unused: int, cal_id: int, artifacts) -> None:
    """The used measurement's Delete is refused in the service's words; the unused one goes."""
    page.on("dialog", lambda d: d.accept())
    page.console_log.expect(409, f"/api/v1/measurements/{used}")  # the refusal shown
    page.click(f"[data-testid=measurement-delete-{used}]")
    page.wait_for_selector("[data-testid=meas-delete-error]:not(.hidden)")
    said = page.inner_text("[data-testid=meas-delete-error]")
    assert said.startswith(f"Measurement {used} was not deleted: "), said
    assert f"measurement {used} is used by calibration {cal_id}" in said, said
    assert page.is_visible(f"[data-testid=measurement-row-{used}]")
    page.locator("[data-testid=measurements-panel]").screenshot(
        path=str(artifacts / "lines-measurements-delete.png")
    )
    page.click(f"[data-testid=measurement-delete-{unused}]")
    page.wait_for_selector(f"[data-testid=measurement-row-{unused}]", state="detached")
    assert page.is_visible(f"[data-testid=measurement-row-{used}]")
    listed = server.api.get(f"/lines/{LINE_ID}/measurements").json()["items"]
    assert [m["id"] for m in listed] == [used], listed
    assert server.api.get(f"/measurements/{unused}").status_code == 404


def test_an_axle_box_calibration_is_started_with_a_covering_recording(
    page, server, artifacts, tmp_path
):
    kinds = {k["kind"]: k for k in server.api.get("/measurement-kinds").json()["items"]}
    assert kinds["axle_box_acceleration"]["calibration"]["needs_recording"] is True
    full, short, unused, used = _setup(server)
    page.console_log.expect(404, "/api/v1/studies")  # a branch without the study service
    page.goto(server.url + f"/#/lines/{LINE_ID}")
    page.wait_for_selector("[data-testid=cal-recording-box]:not(.hidden)")
    page.wait_for_function("() => document.querySelector('[data-testid=cal-recording] option')")
    offered = _offered(page)
    assert offered == [str(full)], (offered, short)  # the short one does not cover 200-300 m
    hint = page.inner_text("[data-testid=cal-recording-hint]")
    assert "covering the measured stretch" in hint, hint
    assert page.is_enabled("[data-testid=cal-start]")
    _upload_on_the_page(page, server, tmp_path, full)
    page.locator("[data-testid=calibration-start]").screenshot(
        path=str(artifacts / "lines-calibration-recording.png")
    )
    page.select_option("[data-testid=cal-parameter]", SUB)
    page.fill("[data-testid=cal-resolution]", "20")
    with page.expect_request(
        lambda q: q.method == "POST" and q.url.endswith(f"/lines/{LINE_ID}/calibrations")
    ) as sent:
        page.click("[data-testid=cal-start]")
    assert sent.value.post_data_json["recording_id"] == full
    page.wait_for_selector("[data-testid=calibration-view]")
    page.wait_for_function("() => document.querySelector('[data-testid=cal-pick] option')")
    cals = server.api.get(f"/lines/{LINE_ID}/calibrations").json()["items"]
    assert len(cals) == 1
    cal = cals[0]
    assert cal["kind"] == "axle_box_acceleration" and cal["recording_id"] == full
    r = server.api.post(f"/jobs/{cal['job_id']}/cancel")
    assert r.status_code in (200, 409), r.text  # 409: it had already finished
    _delete_measurements(page, server, used, unused, cal["id"], artifacts)
