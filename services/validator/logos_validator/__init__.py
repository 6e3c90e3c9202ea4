"""LOGOS validator: SHACL validation of proposed HCG changes and plans (no bus code here)."""

from logos_shared.graph import ValidationReport, Violation
from logos_validator.allowlist import ALLOW_LIST, check_allow_list
from logos_validator.engine import (
    ShapeValidator,
    apply_change,
    default_validator,
    render_path,
    validate,
    validate_plan,
)

__all__ = [
    "ALLOW_LIST",
    "ShapeValidator",
    "ValidationReport",
    "Violation",
    "apply_change",
    "check_allow_list",
    "default_validator",
    "render_path",
    "validate",
    "validate_plan",
]
