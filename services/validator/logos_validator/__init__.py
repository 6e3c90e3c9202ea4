"""LOGOS validator: SHACL validation of proposed HCG changes and plans (no bus code here)."""

from logos_shared.graph import ValidationReport, Violation
from logos_validator.allowlist import ALLOW_LIST, KIND_CHANGE, check_allow_list, check_kinds_kept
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
    "KIND_CHANGE",
    "ShapeValidator",
    "ValidationReport",
    "Violation",
    "apply_change",
    "check_allow_list",
    "check_kinds_kept",
    "default_validator",
    "render_path",
    "validate",
    "validate_plan",
]
