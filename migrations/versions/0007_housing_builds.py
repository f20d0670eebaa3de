"""housing_builds: one machine builds a housing while the others wait; runs/run_points.phase

Revision ID: 0007
Revises: 0006
"""
import sqlalchemy as sa
from alembic import op

revision = "0007"
down_revision = "0006"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "housing_builds",
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("builder", sa.String(length=200), nullable=False),
        sa.Column("started_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("heartbeat_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("name"),
    )
    for table in ("runs", "run_points"):
        with op.batch_alter_table(table) as batch:
            batch.add_column(sa.Column("phase", sa.String(length=200), nullable=True))


def downgrade() -> None:
    for table in ("runs", "run_points"):
        with op.batch_alter_table(table) as batch:
            batch.drop_column("phase")
    op.drop_table("housing_builds")
