"""Where a project's sources are: the folder that holds `fmus/` (block folders) and `ssp/` (SSP
source folders), found from the location of an SSP archive (or given with `--project`), never
from where this package is installed.

An archive is the project's own, and so rebuilt when its sources are newer, only when it is
`<project>/ssp/<name>.ssp` beside the source folder `<project>/ssp/<name>/SystemStructure.ssd`.
Any other archive (one a user copied, unpacked or made) runs as the archive it is and is never
written.
"""
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import OrchestratorError

SSD_NAME = "SystemStructure.ssd"


@dataclass(frozen=True)
class Project:
    """A project folder: `fmus/` block folders, `ssp/` sources, FMUs built into build/fmus/."""

    root: Path

    @property
    def fmus_dir(self) -> Path:
        return self.root / "fmus"

    @property
    def ssp_dir(self) -> Path:
        return self.root / "ssp"

    @property
    def build_dir(self) -> Path:
        return self.root / "build" / "fmus"

    @staticmethod
    def is_project(folder: Path) -> bool:
        return (folder / "fmus").is_dir() and (folder / "ssp").is_dir()

    @classmethod
    def at(cls, folder) -> "Project":
        """The project in `folder` (an explicit `--project DIR`); a one-line error if not."""
        folder = Path(folder).resolve()
        if not cls.is_project(folder):
            raise OrchestratorError("not a project folder: it needs fmus/ and ssp/ folders",
                                    file=folder, element="--project")
        return cls(folder)

    @classmethod
    def of_archive(cls, archive) -> "Project | None":
        """The project whose own archive `archive` is (see the module docstring), or None."""
        archive = Path(archive).absolute()
        folder = archive.parent
        if archive.suffix.lower() != ".ssp" or folder.name != "ssp":
            return None
        if not (archive.with_suffix("") / SSD_NAME).is_file():
            return None
        return cls(folder.parent) if cls.is_project(folder.parent) else None

    @classmethod
    def around(cls, folder=".") -> "Project":
        """The project that `folder` is in (itself or a parent): for `orchestrator build` and
        the studies; a one-line error outside any project."""
        start = Path(folder).resolve()
        for candidate in (start, *start.parents):
            if cls.is_project(candidate):
                return cls(candidate)
        raise OrchestratorError("not inside a project folder (one holding fmus/ and ssp/): "
                                "run from a checkout or pass --project DIR", file=start)

    def owns(self, archive) -> bool:
        """True if `archive` is one of this project's own archives."""
        return Project.of_archive(archive) == self
