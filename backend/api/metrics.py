"""``GET /metrics``: the service's state in Prometheus' text format (``backend.metrics``)."""

from __future__ import annotations

from collections.abc import Iterator

from fastapi import APIRouter, Response
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest
from prometheus_client.core import CollectorRegistry, Metric

from backend import metrics
from backend.db.session import session_factory
from backend.settings import get_settings

router = APIRouter(tags=["health"])


class _Scrape:
    """One scrape's collector (computed from the stores, never cached between scrapes)."""

    def collect(self) -> Iterator[Metric]:
        return metrics.collect(session_factory(), get_settings().broker_url)


@router.get("/metrics", response_class=Response)
def prometheus_metrics() -> Response:
    registry = CollectorRegistry(auto_describe=False)
    registry.register(_Scrape())
    return Response(generate_latest(registry), media_type=CONTENT_TYPE_LATEST)
