"""recordings raise alerts (issue 18): checks and alerts gain recording_id and their job_id
may be null (a recording's geometry check has no job); forecasts gain measured_note

Revision ID: 0011_recording_alerts
Revises: 0010_forecasts
Create Date: 2026-12-20 17:30:00
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0011_recording_alerts"
down_revision: str | None = "0010_forecasts"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    for table in ("checks", "alerts"):
        with op.batch_alter_table(table, schema=None) as batch_op:
            batch_op.alter_column("job_id", existing_type=sa.Integer(), nullable=True)
            batch_op.add_column(sa.Column("recording_id", sa.Integer(), nullable=True))
            batch_op.create_foreign_key(
                f"fk_{table}_recording_id",
                "recordings",
                ["recording_id"],
                ["id"],
                ondelete="CASCADE",
            )
            batch_op.create_index(f"ix_{table}_recording_id", ["recording_id"])
    with op.batch_alter_table("forecasts", schema=None) as batch_op:
        batch_op.add_column(sa.Column("measured_note", sa.Text(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("forecasts", schema=None) as batch_op:
        batch_op.drop_column("measured_note")
    # a recording's checks and alerts have no job: they cannot stay under the old schema
    op.execute("DELETE FROM alerts WHERE recording_id IS NOT NULL")
    op.execute("DELETE FROM checks WHERE recording_id IS NOT NULL")
    for table in ("alerts", "checks"):
        with op.batch_alter_table(table, schema=None) as batch_op:
            batch_op.drop_index(f"ix_{table}_recording_id")
            batch_op.drop_constraint(f"fk_{table}_recording_id", type_="foreignkey")
            batch_op.drop_column("recording_id")
            batch_op.alter_column("job_id", existing_type=sa.Integer(), nullable=False)
