"""Mission files in the data directory: the uploaded image and rendered PNGs, one folder per mission."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

from app.errors import NotFoundError, StorageError

_SAFE = re.compile(r"^[A-Za-z0-9_.\-]+$")


class MissionFiles:
    """``<data_dir>/missions/<id>/<name>``; names are validated so a request can never escape the folder."""

    def __init__(self, data_dir: Path) -> None:
        self.root = Path(data_dir) / "missions"
        self.root.mkdir(parents=True, exist_ok=True)

    def path(self, mission_id: str, name: str) -> Path:
        if not (_SAFE.match(mission_id) and _SAFE.match(name)) or ".." in (mission_id + name):
            raise NotFoundError(f"no file {name!r} for mission {mission_id!r}")
        return self.root / mission_id / name

    def write(self, mission_id: str, name: str, data: bytes) -> Path:
        """Write atomically (temp file + rename) so a crash never leaves half an image."""
        target = self.path(mission_id, name)
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            tmp = target.with_suffix(target.suffix + ".tmp")
            tmp.write_bytes(data)
            os.replace(tmp, target)
        except OSError as exc:
            raise StorageError(f"could not write {target}: {exc.strerror}") from None
        return target

    def read(self, mission_id: str, name: str) -> bytes:
        target = self.path(mission_id, name)
        try:
            return target.read_bytes()
        except FileNotFoundError:
            raise NotFoundError(f"mission {mission_id!r} has no {name}") from None

    def exists(self, mission_id: str, name: str) -> bool:
        return self.path(mission_id, name).is_file()

    def remove_mission(self, mission_id: str) -> None:
        """Drop a mission's folder (used when storing the mission record failed)."""
        shutil.rmtree(self.root / mission_id, ignore_errors=True)
