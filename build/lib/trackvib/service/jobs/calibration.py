"""The cost model recalibrated from the service's own recent jobs.

The solver's cost model (``estimate_cost``) predicts a job's solve time on an unloaded worker.
On a loaded machine a job takes longer: :func:`calibration` measures how many wall seconds one
worker took per predicted second over the most recent succeeded jobs (started to finished, as
the engineer waits for it), and the job and study estimates multiply by that factor."""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from trackvib.service.core.models import JobRow
from trackvib.service.jobs.lifecycle import JobStatus

RECENT_JOBS = 20  # jobs the factor is measured on (chosen, assumed): recent enough to follow load


@dataclass(frozen=True)
class Calibration:
    """Measured wall seconds per predicted second of one worker, from ``jobs`` jobs."""

    factor: float
    jobs: int

    @property
    def basis(self) -> str:
        if not self.jobs:
            return "no job has run yet: the cost model's own figure (factor 1)"
        return (
            f"measured on the last {self.jobs} succeeded job{'s' if self.jobs != 1 else ''}: "
            f"their wall time was {self.factor:.3g} times the cost model's prediction"
        )

    def to_dict(self) -> dict:
        return {"factor": self.factor, "jobs": self.jobs, "basis": self.basis}

    def seconds(self, predicted_s: float) -> float:
        """The wall time expected for ``predicted_s`` seconds of modelled work, s."""
        return predicted_s * self.factor


def calibration(session: Session, recent: int = RECENT_JOBS) -> Calibration:
    """The factor over the ``recent`` latest succeeded jobs with a prediction: the sum of
    their wall times over the sum of their predicted seconds (long jobs weigh more)."""
    rows = session.execute(
        select(JobRow.started_at, JobRow.finished_at, JobRow.expected_seconds)
        .where(
            JobRow.status == JobStatus.SUCCEEDED,
            JobRow.started_at.is_not(None),
            JobRow.finished_at.is_not(None),
            JobRow.expected_seconds > 0,
        )
        .order_by(JobRow.finished_at.desc(), JobRow.id.desc())
        .limit(recent)
    ).all()
    measured = sum(max((end - start).total_seconds(), 0.0) for start, end, _ in rows)
    predicted = sum(float(p) for _, _, p in rows)
    if not rows or measured <= 0 or predicted <= 0:
        return Calibration(1.0, 0)
    return Calibration(round(measured / predicted, 4), len(rows))
