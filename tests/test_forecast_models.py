"""Accumulation models against their papers' closed forms, monotonicity, soft vs stiff, registry."""

import math
import re

import numpy as np
import pytest
from scipy.integrate import quad

from trackvib.forecast import MODELS, ForecastError, get_model, models_to_dict
from trackvib.forecast.models import li_selig

N = np.array([0.0, 1.0, 1e3, 1e5, 1e6, 1e7])


def test_shenton_closed_form_for_constant_loading():
    m = get_model("shenton")
    k1, k2, p_ref = 0.3, 2e-6, 180.0
    params = {"K1_mm": k1, "K2_mm": k2, "p_ref_kPa": p_ref}
    p = 150.0
    got = m.settlement_mm([[p]], N[None, :], params)[0]
    # Shenton (1985): s = K1 N^0.2 + K2 N, in proportion to the load
    want = [p / p_ref * (k1 * n**0.2 + k2 * n) for n in N]
    np.testing.assert_allclose(got, want, rtol=1e-12)


@pytest.mark.parametrize("soil", ["ML", "MH", "CL", "CH"])
def test_li_selig_closed_form_for_constant_loading(soil):
    m = get_model("li-selig")
    a, b, mm = (li_selig.SOILS[soil][k] for k in ("a", "b", "m"))
    sig_s, h, bw, ln = 95.0, 3.0, 0.8, 1.5
    params = {
        "soil": soil,
        "static_strength_kPa": sig_s,
        "layer_thickness_m": h,
        "formation_width_m": bw,
        "formation_length_m": ln,
    }
    p_f = 40.0

    # Li & Selig (1996): eps_p [%] = a (sigma_d/sigma_s)^m N^b; 2:1 spread below the formation
    def strain(z, n):
        sigma_d = p_f * bw * ln / ((bw + z) * (ln + z))
        return a * (sigma_d / sig_s) ** mm * n**b / 100.0

    want = [1e3 * quad(strain, 0.0, h, args=(n,))[0] for n in N]
    got = m.settlement_mm([[p_f]], N[None, :], params)[0]
    np.testing.assert_allclose(got, want, rtol=1e-6)


@pytest.mark.parametrize("name", list(MODELS))
def test_monotone_in_cycles_and_in_load(name):
    m = get_model(name)
    p = np.array([[20.0, 40.0, 60.0, 80.0]]) * (4.0 if m.spec.driver.startswith("ballast") else 1.0)
    s = m.settlement_mm(p, N[None, :])
    assert np.all(np.diff(s, axis=1) > 0)  # more cycles, more settlement
    assert np.all(np.diff(s[:, 1:], axis=0) > 0)  # more load, more settlement (N >= 1)
    assert np.all(s[:, 0] == 0)


@pytest.mark.parametrize("name", list(MODELS))
def test_adding_a_run_only_adds_settlement_and_two_equal_runs_are_one(name):
    m = get_model(name)
    p1, p2 = 50.0, 30.0
    n = N[None, :]
    one = m.settlement_mm([[p1]], n)
    two = m.settlement_mm([[p1], [p2]], np.vstack([N, N]))
    assert np.all(two[:, 1:] > one[:, 1:])
    same = m.settlement_mm([[p1], [p1]], np.vstack([N, N]))
    np.testing.assert_allclose(same, m.settlement_mm([[p1]], 2 * n), rtol=1e-12)


def test_li_selig_combination_is_strain_hardening():
    """For s = f(p) N^b, equivalent cycles give s = (sum_i s_i^(1/b))^b, whatever the reference."""
    m = get_model("li-selig")
    b = li_selig.SOILS["CL"]["b"]
    p = np.array([[35.0], [20.0], [50.0]])
    n = np.array([[1e5, 4e6], [3e5, 2e7], [1e4, 1e6]])
    alone = np.stack([m.settlement_mm(p[i : i + 1], n[i : i + 1])[0] for i in range(3)])
    want = np.sum(alone ** (1.0 / b), axis=0) ** b
    np.testing.assert_allclose(m.settlement_mm(p, n)[0], want, rtol=1e-10)


def test_soft_subgrade_settles_more_than_stiff():
    m = get_model("li-selig")
    n = N[None, 2:]
    firm = m.settlement_mm([[30.0]], n, {"static_strength_kPa": 150.0})
    soft = m.settlement_mm([[30.0]], n, {"static_strength_kPa": 60.0})
    assert np.all(soft > firm)
    n_track = np.array([[1e5, 1e6, 1e7]])  # a year or more of traffic (the fits cross near 1e4)
    silt = m.settlement_mm([[30.0]], n_track, {"soil": "ML"})
    clay = m.settlement_mm([[30.0]], n_track, {"soil": "CH"})
    assert np.all(clay > silt)
    # higher subgrade pressure (a softer formation carrying more) settles more too
    assert np.all(m.settlement_mm([[45.0]], n) > m.settlement_mm([[30.0]], n))


def test_registry_specs_cite_every_parameter():
    d = models_to_dict()
    assert [i["name"] for i in d["items"]] == list(MODELS)
    kinds = {i["kind"] for i in d["items"]}
    assert kinds == {"empirical", "mechanistic"}
    for item in d["items"]:
        assert item["sources"]
        for p in item["parameters"]:
            assert p["unit"] and p["description"]
            assert "assumed" in p["source"] or re.search(r"\(?(19|20)\d\d\)?", p["source"]), p
    li = next(i for i in d["items"] if i["name"] == "li-selig")
    assert li["tables"]["soils"]["CH"] == {"a": 1.2, "b": 0.18, "m": 2.4}


def test_bad_model_and_params_name_the_field():
    with pytest.raises(ForecastError) as e:
        get_model("nope")
    assert e.value.errors[0]["loc"] == ["model"]
    with pytest.raises(ForecastError) as e:
        get_model("li-selig").params({"soil": "XX", "layer_thickness_m": -1, "bogus": 1})
    locs = [err["loc"] for err in e.value.errors]
    assert ["params", "soil"] in locs and ["params", "layer_thickness_m"] in locs
    assert ["params", "bogus"] in locs


def test_li_selig_warns_above_static_strength():
    m = get_model("li-selig")
    warn = m.check(np.array([[50.0, 130.0]]), m.params())
    assert warn and "1 sleeper" in warn[0]
    assert m.check(np.array([[50.0]]), m.params()) == []
    assert math.isclose(m.load_exponent(m.params()), 2.0 / 0.16)


# a file or module path among what the dashboard shows as sources (issue 18, item 15)
_FILE_PATH = re.compile(r"(\w+/)+\w+\.(py|js|json|md)\b|backend/|\.py\b")


def test_sources_cite_documents_not_files():
    """Every source GET /forecast-models serves (the model's and each parameter's) names a
    document, never a file of some code base."""
    for spec in models_to_dict()["items"]:
        texts = list(spec["sources"]) + [p["source"] for p in spec["parameters"]]
        assert texts, spec["name"]
        for text in texts:
            assert not _FILE_PATH.search(text), f"{spec['name']}: {text}"
