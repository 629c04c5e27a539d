"""GET /api/v1/health."""

from __future__ import annotations

from fastapi import APIRouter

from app.config import VERSION
from app.schemas import HealthOut

router = APIRouter(tags=["meta"])


@router.get("/health", response_model=HealthOut, summary="Liveness and version")
def get_health() -> HealthOut:
    return HealthOut(status="ok", version=VERSION)
