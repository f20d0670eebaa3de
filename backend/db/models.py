"""Tables: designs (what a user submitted, kept verbatim), runs (the source of truth for a
run's state and progress), run results (summary JSON + arrays as an .npz blob), and the built
housings that workers share."""

from __future__ import annotations

import datetime as dt
from typing import Any, overload

from sqlalchemy import JSON, DateTime, Float, ForeignKey, Integer, LargeBinary, String, Text
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship


def utcnow() -> dt.datetime:
    return dt.datetime.now(dt.UTC)


@overload
def utc(t: dt.datetime) -> dt.datetime: ...
@overload
def utc(t: None) -> None: ...
def utc(t: dt.datetime | None) -> dt.datetime | None:
    """SQLite hands back naive datetimes; every stored time is UTC."""
    if t is None or t.tzinfo is not None:
        return t
    return t.replace(tzinfo=dt.UTC)


class Base(DeclarativeBase):
    pass


class DesignRow(Base):
    __tablename__ = "designs"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    spec: Mapped[dict[str, Any]] = mapped_column(JSON)
    spec_sha256: Mapped[str] = mapped_column(String(64), index=True)
    created_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)

    runs: Mapped[list[RunRow]] = relationship(back_populates="design", order_by="RunRow.id")


class RunRow(Base):
    __tablename__ = "runs"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    design_id: Mapped[int] = mapped_column(ForeignKey("designs.id"), index=True)
    fidelity: Mapped[str] = mapped_column(String(16))
    status: Mapped[str] = mapped_column(String(16), default="queued", index=True)
    progress_fraction: Mapped[float] = mapped_column(Float, default=0.0)
    points_done: Mapped[int] = mapped_column(Integer, default=0)
    n_points: Mapped[int] = mapped_column(Integer, default=0)
    current_speed_rpm: Mapped[float | None] = mapped_column(Float, nullable=True)
    error: Mapped[str | None] = mapped_column(Text, nullable=True)
    cancel_requested: Mapped[int] = mapped_column(Integer, default=0)
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    worker: Mapped[str | None] = mapped_column(String(200), nullable=True)
    created_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    enqueued_at: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True))
    started_at: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True))
    heartbeat_at: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True))
    finished_at: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True))
    wall_time_s: Mapped[float | None] = mapped_column(Float, nullable=True)
    # what a running run does besides computing speed points (building its housing), or None
    phase: Mapped[str | None] = mapped_column(String(200), nullable=True)
    # A few headline numbers for tables (from the summary when results are stored).
    key_results: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    # Stepped run-ups may fan out: one task per speed point, assembled when all have ended.
    fan_out: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    # Fan-out: how many times the run has been taken for assembly; the assembler's writes are
    # conditional on the number it took (``attempts`` plays that role for a serial run's claim).
    assembly_attempts: Mapped[int] = mapped_column(Integer, default=0, server_default="0")

    design: Mapped[DesignRow] = relationship(back_populates="runs")
    result: Mapped[RunResultRow | None] = relationship(
        back_populates="run", uselist=False, cascade="all, delete-orphan"
    )
    points: Mapped[list[RunPointRow]] = relationship(
        back_populates="run", order_by="RunPointRow.idx", cascade="all, delete-orphan"
    )


class StudyRow(Base):
    """A parameter study: one design field swept over values, one run per value."""

    __tablename__ = "studies"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    field: Mapped[str] = mapped_column(String(300))
    values: Mapped[list[Any]] = mapped_column(JSON)
    run_ids: Mapped[list[int]] = mapped_column(JSON)
    created_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class HousingFileRow(Base):
    """A built housing (Craig-Bampton ``.npz`` and its JSON sidecar) under its cache file name,
    which holds every input, the code version and the sparse solver: the worker that built it
    publishes it, workers on other machines load it instead of building it (``worker/
    housing_store.py``)."""

    __tablename__ = "housing_files"

    name: Mapped[str] = mapped_column(String(200), primary_key=True)
    npz: Mapped[bytes] = mapped_column(LargeBinary, deferred=True)
    sidecar: Mapped[str] = mapped_column(Text, default="")
    sha256: Mapped[str] = mapped_column(String(64))  # of npz
    size_bytes: Mapped[int] = mapped_column(Integer)
    created_by: Mapped[str] = mapped_column(String(200), default="")
    created_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    used_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class ImportedHousingRow(Base):
    """A reduced housing a user uploaded (``POST /api/v1/housings``, the documented ``.npz``),
    under its SHA-256, which designs name (``housing.npz_sha256``); workers copy it into their
    cache folder before a run (``worker/imported_housings.py``). Never pruned: a user's."""

    __tablename__ = "imported_housings"

    sha256: Mapped[str] = mapped_column(String(64), primary_key=True)
    name: Mapped[str] = mapped_column(String(200), default="")
    npz: Mapped[bytes] = mapped_column(LargeBinary, deferred=True)
    size_bytes: Mapped[int] = mapped_column(Integer)
    info: Mapped[dict[str, Any]] = mapped_column(JSON)  # what the upload's check read
    created_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class HousingBuildRow(Base):
    """A worker building a housing (the ``housing_files`` name it will publish): workers on
    other machines wanting the same housing wait for it instead of building it too, as long
    as the builder's heartbeat is fresh (``worker/housing_store.py``)."""

    __tablename__ = "housing_builds"

    name: Mapped[str] = mapped_column(String(200), primary_key=True)
    builder: Mapped[str] = mapped_column(String(200))  # host:pid
    started_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    heartbeat_at: Mapped[dt.datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class RunPointRow(Base):
    """One speed point of a fanned-out run: its own state, attempts and stored result."""

    __tablename__ = "run_points"

    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id"), primary_key=True)
    idx: Mapped[int] = mapped_column(Integer, primary_key=True)
    speed_rpm: Mapped[float] = mapped_column(Float)
    status: Mapped[str] = mapped_column(String(16), default="queued")
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    worker: Mapped[str | None] = mapped_column(String(200), nullable=True)
    error: Mapped[str | None] = mapped_column(Text, nullable=True)
    summary: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    arrays_npz: Mapped[bytes | None] = mapped_column(LargeBinary, nullable=True)
    started_at: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True))
    heartbeat_at: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True))
    finished_at: Mapped[dt.datetime | None] = mapped_column(DateTime(timezone=True))
    wall_time_s: Mapped[float | None] = mapped_column(Float, nullable=True)
    phase: Mapped[str | None] = mapped_column(String(200), nullable=True)  # as ``runs.phase``

    run: Mapped[RunRow] = relationship(back_populates="points")


class RunResultRow(Base):
    __tablename__ = "run_results"

    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id"), primary_key=True)
    # deferred: run lists and progress polls read the small columns only (loaded on access)
    summary: Mapped[dict[str, Any]] = mapped_column(JSON, deferred=True)
    arrays_npz: Mapped[bytes] = mapped_column(LargeBinary, deferred=True)
    complete: Mapped[int] = mapped_column(Integer, default=1)
    n_points: Mapped[int] = mapped_column(Integer, default=0, server_default="0")  # in summary

    run: Mapped[RunRow] = relationship(back_populates="result")
