"""Requests and replies of the validator."""

from __future__ import annotations

from logos_shared.graph import GraphChange, Neighbourhood, NodeRecord, RelRecord, ValidationReport
from logos_shared.messages.base import Endpoint, Message, health_endpoint

SERVICE = "validator"


class ValidateChange(Message, tag="validate_change"):
    """Check a proposed change applied to the committed neighbourhood it touches."""

    change: GraphChange
    neighbourhood: Neighbourhood = Neighbourhood()


class ValidatePlan(Message, tag="validate_plan"):
    """Check a plan given as records (Plan, PlanSteps, their links) in the context of committed nodes."""

    nodes: tuple[NodeRecord, ...]
    rels: tuple[RelRecord, ...] = ()
    context: Neighbourhood = Neighbourhood()


class Validation(Message, tag="validation"):
    report: ValidationReport


HEALTH = health_endpoint(SERVICE)
VALIDATE_CHANGE = Endpoint(SERVICE, "validate_change", ValidateChange, Validation)
VALIDATE_PLAN = Endpoint(SERVICE, "validate_plan", ValidatePlan, Validation)

Request = ValidateChange | ValidatePlan
Reply = Validation

ENDPOINTS = (HEALTH, VALIDATE_CHANGE, VALIDATE_PLAN)
TOPICS = ()
