"""Job queue interface. Routes only see :class:`JobQueue`; the embedded implementation runs a
pool of worker processes on the same database; the celery one (queue/celery_queue.py) sends
each job id to Celery workers (`trackvib worker`) through a broker. Jobs stay rows in the
database; only who claims and runs them changes: workers call
:func:`trackvib.service.jobs.run.run_job`. Whoever creates a job row (POST /jobs, a study's
windows) commits it as queued and then calls :meth:`JobQueue.notify_submitted` with its id."""

from __future__ import annotations

from abc import ABC, abstractmethod
from importlib import import_module
from typing import Any

# TRACKVIB_QUEUE value -> "module:class" of the backend (imported only when chosen)
BACKENDS: dict[str, str] = {
    "embedded": "trackvib.service.core.queue.embedded:EmbeddedQueue",
    "celery": "trackvib.service.core.queue.celery_queue:CeleryQueue",
}


class UnknownQueueBackendError(ValueError):
    def __init__(self, name: str) -> None:
        super().__init__(
            f"unknown queue backend {name!r} (TRACKVIB_QUEUE); known: {', '.join(BACKENDS)}"
        )


class JobQueue(ABC):
    @abstractmethod
    def start(self) -> None:
        """Recover jobs left running by a crash, then start executing queued jobs."""

    @abstractmethod
    def stop(self) -> None:
        """Stop executing; running jobs go back to the queue."""

    @abstractmethod
    def notify_submitted(self, job_id: int) -> None:
        """A job row was committed with status 'queued'."""

    @abstractmethod
    def notify_cancel(self, job_id: int) -> None:
        """A cancel was requested for a running job (the row carries cancel_requested)."""

    @abstractmethod
    def status(self) -> dict[str, Any]:
        """{"backend": name, "workers_configured": int, "workers_alive": int, and for a
        backend with a broker "broker": "ok" | "error: ...", "broker_queue_depth": int | None}.
        Must not block for long (/health calls it)."""


def check_backend(name: str) -> str:
    """``name`` if it is a known backend, else UnknownQueueBackendError."""
    if name not in BACKENDS:
        raise UnknownQueueBackendError(name)
    return name


def make_queue(settings) -> JobQueue:
    """The queue backend chosen by ``settings.queue`` (TRACKVIB_QUEUE): the one place that
    picks it."""
    module, cls = BACKENDS[check_backend(settings.queue)].split(":")
    return getattr(import_module(module), cls)(settings)
