"""Request and response schemas of the REST API (``…In`` / ``…Out`` families)."""

from .dynamics import DynamicsIn, DynamicsOut
from .errors import ErrorItem, ErrorOut
from .meta import HealthOut, PresetOut, PresetsOut
from .results import AnalysisOut
from .scenario import FIELD_DOCS, ScenarioIn, ScenarioOut, scenario_data

__all__ = [
    "FIELD_DOCS",
    "AnalysisOut",
    "DynamicsIn",
    "DynamicsOut",
    "ErrorItem",
    "ErrorOut",
    "HealthOut",
    "PresetOut",
    "PresetsOut",
    "ScenarioIn",
    "ScenarioOut",
    "scenario_data",
]
