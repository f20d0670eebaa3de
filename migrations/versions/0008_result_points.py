"""run_results.n_points: the speed points in a stored result, so run lists need not read it

Revision ID: 0008
Revises: 0007
"""
import sqlalchemy as sa
from alembic import op

revision = "0008"
down_revision = "0007"
branch_labels = None
depends_on = None

# the length of summary.speed_points in SQL, so the column fills in one statement (the table
# is locked while this migration runs; no summary travels to Python); 0 when not an array
POINTS_SQL = {
    "postgresql": "CASE WHEN json_typeof(summary -> 'speed_points') = 'array' "
                  "THEN json_array_length(summary -> 'speed_points') ELSE 0 END",
    "sqlite": "COALESCE(CASE WHEN json_type(summary, '$.speed_points') = 'array' "
              "THEN json_array_length(summary, '$.speed_points') END, 0)",
}


def upgrade() -> None:
    with op.batch_alter_table("run_results") as batch:
        batch.add_column(sa.Column("n_points", sa.Integer(), nullable=False, server_default="0"))
    op.execute(f"UPDATE run_results SET n_points = {POINTS_SQL[op.get_bind().dialect.name]}")


def downgrade() -> None:
    with op.batch_alter_table("run_results") as batch:
        batch.drop_column("n_points")
