"""Scenario configuration: YAML loading, dotted overrides, validation.

A config is the single source of truth for a scenario: the robot's parameters (read by the reduced
model *and* applied to the MJCF), the initial and target states, the gains, the stage schedule and
the numerical settings. Everything is validated here, before anything runs, so that a mistake is
reported with the field, the value and the allowed range instead of a NaN ten seconds later.
"""

from __future__ import annotations

from ..sim.kinds import FEEDFORWARD
from .expressions import (
    MAX_EXPRESSION_LENGTH,
    parse_number,
)
from .files import (
    bundled_config,
    bundled_config_names,
    bundled_file,
    bundled_names,
    is_metrics_document,
    load_config,
    override_is_about,
    read_raw_config,
    read_yaml,
)
from .overrides import (
    apply_overrides,
)
from .schema import (
    Choice,
    Flag,
    Num,
    Text,
    WholeTurns,
    check_section,
    refuse_unknown_keys,
    show_key,
)
from .specs import (
    CONTROLLER_SPEC,
    CONTROLLERS,
    FLIGHT_SPEC,
    GAIN_SPEC,
    INTEGRATORS,
    MUJOCO_SPEC,
    PLANT_SPEC,
    SCHEDULE_KEYS_USED,
    SCHEDULE_SPEC,
    SCHEDULES,
    SENSOR_SPEC,
    SIMULATION_SPEC,
    TOLERANCE_SPEC,
    TOP_SPEC,
    VIDEO_SPEC,
    ignored_schedule_keys,
)
from .validation import (
    MAX_SAMPLES,
    Config,
    starts_at_target,
    validate,
    validate_variant,
)

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_SPEC",
    "FEEDFORWARD",
    "FLIGHT_SPEC",
    "GAIN_SPEC",
    "INTEGRATORS",
    "MAX_EXPRESSION_LENGTH",
    "MAX_SAMPLES",
    "MUJOCO_SPEC",
    "PLANT_SPEC",
    "SCHEDULES",
    "SCHEDULE_KEYS_USED",
    "SCHEDULE_SPEC",
    "SENSOR_SPEC",
    "SIMULATION_SPEC",
    "TOLERANCE_SPEC",
    "TOP_SPEC",
    "VIDEO_SPEC",
    "Choice",
    "Config",
    "Flag",
    "Num",
    "Text",
    "WholeTurns",
    "apply_overrides",
    "bundled_config",
    "bundled_config_names",
    "bundled_file",
    "bundled_names",
    "check_section",
    "ignored_schedule_keys",
    "is_metrics_document",
    "load_config",
    "override_is_about",
    "parse_number",
    "read_raw_config",
    "read_yaml",
    "refuse_unknown_keys",
    "show_key",
    "starts_at_target",
    "validate",
    "validate_variant",
]
