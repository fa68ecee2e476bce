"""Mission understanding: interpreters (rules, LLM), capability inference, grounding, mission graph.

Entry points: :func:`interpret` / :func:`build_interpreter` (text -> MissionSpec),
:func:`app.mission.grounding.ground_mission` (MissionSpec -> leaf tasks) and
:func:`app.mission.graph.build_mission_graph` (leaf tasks + fleet -> typed graph G).
"""

from app.mission.interpreter import MissionInterpreter, build_interpreter, interpret, mission_schema

__all__ = ["MissionInterpreter", "build_interpreter", "interpret", "mission_schema"]
