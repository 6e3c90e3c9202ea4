"""Requests and replies of the validator."""

from __future__ import annotations

from logos_shared.messages.base import health_endpoint

SERVICE = "validator"

HEALTH = health_endpoint(SERVICE)

ENDPOINTS = (HEALTH,)
TOPICS = ()
