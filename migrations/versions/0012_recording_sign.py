"""recordings.sign: the sign convention an upload declared (issue 18, item 1)

Recordings are stored with a dip negative ("down_negative"); an upload may give its levels
"down_positive" and is converted on upload. The column keeps what the upload declared; rows
uploaded before it were all taken as given, i.e. "down_negative".

Revision ID: 0012_recording_sign
Revises: 0011_recording_alerts
Create Date: 2026-12-20 17:45:00
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0012_recording_sign"
down_revision: str | None = "0011_recording_alerts"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("recordings", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("sign", sa.String(length=16), nullable=False, server_default="down_negative")
        )


def downgrade() -> None:
    with op.batch_alter_table("recordings", schema=None) as batch_op:
        batch_op.drop_column("sign")
