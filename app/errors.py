"""One error root with a family per pipeline stage.

Every error carries a message a person can act on and, where it helps, ``where``:
the path of the offending input (``fleet.uavs[2].battery``, ``tasks[visit_1].after``).
Services raise these; the HTTP layer maps families to status codes in one place.
"""

from __future__ import annotations

from pydantic import ValidationError


class AgenticSwarmError(Exception):
    """Root of every error the service raises on purpose."""

    status_code = 500

    def __init__(self, message: str, *, where: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.where = where

    def __str__(self) -> str:
        return f"{self.where}: {self.message}" if self.where else self.message


class InputError(AgenticSwarmError):
    """Input that cannot be planned: bad fleet, bad task, bad scenario file."""

    status_code = 422


class NotFoundError(AgenticSwarmError):
    """An id that does not exist (mission, UAV, task)."""

    status_code = 404


class ConflictError(AgenticSwarmError):
    """A request that is valid on its own but illegal in the current state."""

    status_code = 409


class PerceptionError(AgenticSwarmError):
    """The scene could not be turned into a semantic map."""

    status_code = 422


class GroundingError(AgenticSwarmError):
    """The mission text could not be understood or grounded on the scene."""

    status_code = 422


class PlanningError(AgenticSwarmError):
    """Feasibility, allocation or validation failed in a way no partial plan can cover."""

    status_code = 422


class FleetError(AgenticSwarmError):
    """A fleet backend (emulator, MAVSDK) could not execute a command."""

    status_code = 502


class StorageError(AgenticSwarmError):
    """The mission store could not read or write."""

    status_code = 500


def format_validation_error(error: ValidationError, prefix: str = "") -> str:
    """One line per problem, each naming the field path: ``fleet.uavs.2.battery: ...``."""
    parts = []
    for item in error.errors():
        loc = ".".join(str(p) for p in item["loc"] if p not in ("function-after",))
        where = f"{prefix}{'.' if prefix and loc else ''}{loc}"
        parts.append(f"{where}: {item['msg']}" if where else item["msg"])
    return "; ".join(parts)
