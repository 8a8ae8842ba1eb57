"""The e2e marker enforces itself (issue 20 item 6): a test without it cannot start a real
`trackvib serve`, so `make test-fast` (-m "not e2e") never waits on a server."""

from __future__ import annotations

import pytest

from infra import CeleryWorkers, require_e2e

from .conftest import Service


def test_service_start_refuses_in_a_test_without_the_e2e_marker(tmp_path):
    svc = Service(tmp_path / "t.db", workers=0, token="unused")
    with pytest.raises(RuntimeError, match=r"not marked e2e.*pytestmark = pytest\.mark\.e2e"):
        svc.start()
    assert svc.proc is None  # refused before any process was started
    assert not (tmp_path / "t.db").exists()  # nor a database written


def test_celery_workers_refuse_in_a_test_without_the_e2e_marker(tmp_path):
    group = CeleryWorkers({}, tmp_path, n=2)
    with pytest.raises(RuntimeError, match=r"test_celery_workers_refuse.*not marked e2e"):
        group.start()
    assert group.procs == []


@pytest.mark.e2e
def test_an_e2e_test_may_start_a_server():
    require_e2e("`trackvib serve`")  # no refusal: the marker is there
