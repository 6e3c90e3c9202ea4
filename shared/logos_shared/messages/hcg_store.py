"""Requests, replies and events of hcg-store."""

from __future__ import annotations

from logos_shared.messages.base import health_endpoint

SERVICE = "hcg-store"

HEALTH = health_endpoint(SERVICE)

ENDPOINTS = (HEALTH,)
TOPICS = ()
