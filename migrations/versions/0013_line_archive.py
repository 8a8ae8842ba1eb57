"""lines.archived_at and lines.archived_by: archiving a line (issue 18)

Revision ID: 0013_line_archive
Revises: 0012_recording_sign
Create Date: 2026-12-20 18:00:00
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0013_line_archive"
down_revision: str | None = "0012_recording_sign"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("lines") as batch:
        batch.add_column(sa.Column("archived_at", sa.DateTime(timezone=True), nullable=True))
        batch.add_column(sa.Column("archived_by", sa.String(length=100), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("lines") as batch:
        batch.drop_column("archived_by")
        batch.drop_column("archived_at")
