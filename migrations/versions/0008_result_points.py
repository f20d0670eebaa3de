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

BATCH = 200  # results read at a time while filling the column


def upgrade() -> None:
    with op.batch_alter_table("run_results") as batch:
        batch.add_column(sa.Column("n_points", sa.Integer(), nullable=False, server_default="0"))
    results = sa.table("run_results", sa.column("run_id", sa.Integer),
                       sa.column("summary", sa.JSON), sa.column("n_points", sa.Integer))
    conn = op.get_bind()
    last = 0
    while True:
        rows = conn.execute(sa.select(results.c.run_id, results.c.summary)
                            .where(results.c.run_id > last).order_by(results.c.run_id)
                            .limit(BATCH)).all()
        if not rows:
            break
        for run_id, summary in rows:
            n = len((summary or {}).get("speed_points") or [])
            if n:
                conn.execute(sa.update(results).where(results.c.run_id == run_id)
                             .values(n_points=n))
        last = rows[-1][0]


def downgrade() -> None:
    with op.batch_alter_table("run_results") as batch:
        batch.drop_column("n_points")
