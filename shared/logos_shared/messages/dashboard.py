"""The dashboard on the bus: a client of the other services that answers only its health.

Its web side (HTTP on loopback, behind the home's UI token) is not on the bus; see logos_dashboard.
"""

from __future__ import annotations

from logos_shared.messages.base import health_endpoint

SERVICE = "dashboard"

HEALTH = health_endpoint(SERVICE)

ENDPOINTS = (HEALTH,)
TOPICS = ()
