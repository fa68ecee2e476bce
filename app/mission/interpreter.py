"""The interpreter stage: plain-language mission -> mission spec Q (paper §III-C), behind one Protocol.

``rules`` (the embedded default) needs no model and no network; ``llm`` asks an
OpenAI-compatible endpoint for JSON against :func:`mission_schema`. Both return a validated
:class:`MissionSpec`; neither assigns UAVs or routes.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import Any, Protocol, runtime_checkable

from app.config import Settings
from app.domain.mission import MissionSpec
from app.mission.capabilities import load_capability_table


@runtime_checkable
class MissionInterpreter(Protocol):
    """One instruction in, one mission spec out; raises :class:`app.errors.GroundingError` when it cannot."""

    def interpret(
        self, text: str, *, scene_classes: Collection[str] | None = None, existing_ids: Sequence[str] = ()
    ) -> MissionSpec:
        """``scene_classes``: labels on the semantic map (helps names and typos); ``existing_ids``: spec ids
        already in the mission (a ``task_insert`` must not reuse them, and may refer to them)."""
        ...


def mission_schema() -> dict[str, Any]:
    """JSON schema of the interpreter's output (the structured ``tasks`` of scenario.json, plus avoid/return)."""
    return MissionSpec.model_json_schema()


def build_interpreter(settings: Settings) -> MissionInterpreter:
    """The interpreter the settings select (``interpreter_backend``), with the capability table they name."""
    table = load_capability_table(settings.capability_table_path) if settings.capability_table_path else None
    if settings.interpreter_backend == "llm":
        from app.mission.llm import LLMInterpreter

        return LLMInterpreter.from_settings(settings, capability_table=table)
    if settings.interpreter_backend == "hybrid":
        from app.mission.hybrid import HybridInterpreter

        return HybridInterpreter.from_settings(settings, capability_table=table)
    from app.mission.rules import RulesInterpreter

    return RulesInterpreter(capability_table=table, default_standoff_m=settings.default_standoff_m)


def interpret(
    text: str,
    *,
    settings: Settings,
    scene_classes: Collection[str] | None = None,
    existing_ids: Sequence[str] = (),
) -> MissionSpec:
    """Interpret one instruction with the configured backend."""
    return build_interpreter(settings).interpret(text, scene_classes=scene_classes, existing_ids=existing_ids)
