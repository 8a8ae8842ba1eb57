"""The dashboard's health bar on the celery stack (PostgreSQL + Redis + two `trackvib worker`
processes, all real): it names the backend, the broker's state and the live workers."""

from __future__ import annotations

from infra import CeleryWorkers

from .conftest import Server, _tab

HEALTH_TEXT = "document.querySelector('[data-testid=health]').textContent"


def test_health_bar_shows_celery_broker_and_workers(
    browser, redis_server, postgres_server, tmp_path
):
    srv = Server(tmp_path)
    broker = redis_server.database_url(0)
    redis_server.flush(broker)
    srv.env.update(
        {
            "TRACKVIB_QUEUE": "celery",
            "TRACKVIB_BROKER_URL": broker,
            "TRACKVIB_DATABASE_URL": postgres_server.create_database("ui"),
        }
    )
    workers = CeleryWorkers(srv.env, tmp_path, n=2).start()
    context, page = _tab(browser)
    try:
        srv.start()
        health = srv.api.get("/health").json()
        assert health["queue_backend"] == "celery" and health["broker"] == "ok", health
        page.goto(srv.url + "/")
        page.wait_for_function(f"() => {HEALTH_TEXT}.includes('celery, broker ok')")
        bar = page.evaluate(HEALTH_TEXT)
        assert bar.startswith("service online · celery, broker ok · 2/2 workers"), bar
        assert not page.console_log.errors, page.console_log.errors
    finally:
        context.close()
        srv.stop()
        workers.stop()
