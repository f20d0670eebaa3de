"""Service settings from the environment (prefix ``RINGWHIRL_``), injectable in tests."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    """Where the database, the broker and the working files are.

    The embedded default is an SQLite file under ``var/`` and a Redis on localhost; a team sets
    ``RINGWHIRL_DATABASE_URL=postgresql+psycopg://...`` and a shared ``RINGWHIRL_BROKER_URL``.
    """

    model_config = SettingsConfigDict(env_prefix="RINGWHIRL_", extra="ignore")

    var_dir: Path = Path("var")
    database_url: str = ""
    broker_url: str = "redis://127.0.0.1:6379/0"
    # A run's hard time limit; the broker's visibility timeout is set above it.
    run_time_limit_s: int = 6 * 3600
    max_attempts: int = 3
    # Reconciler: re-enqueue runs the database says are queued/running but nobody works on.
    stale_queued_s: int = 600
    stale_heartbeat_s: int = 300
    reconcile_period_s: float = 60.0

    def resolved_database_url(self) -> str:
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(self.var_dir / 'ringwhirl.db').resolve()}"


@lru_cache
def get_settings() -> Settings:
    return Settings()
