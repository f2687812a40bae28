"""`orchestrator build`: every FMU into build/fmus/, every SSP source under ssp/ into its archive.

An SSP source is a folder `ssp/<name>/` holding `SystemStructure.ssd` and its `resources/`
(the `.ssv` parameter files). Each `source="resources/<fmu>.fmu"` of the SSD is taken from
build/fmus/. The archive `ssp/<name>.ssp` gets `SystemStructure.ssd` at its root and the
FMUs and parameter files under `resources/`, with sorted entries and fixed timestamps, so
that building twice from the same sources gives archives with the same contents.
"""
import re
from pathlib import Path

from . import cbuild, fmubuild
from ..core.errors import OrchestratorError

PROJECT_ROOT = fmubuild.PROJECT_ROOT
BUILD_DIR = PROJECT_ROOT / "build" / "fmus"
SSP_DIR = PROJECT_ROOT / "ssp"
_SOURCE = re.compile(r'source="resources/([^"/]+\.fmu)"')


def fmu_targets() -> dict[str, Path]:
    """FMU name -> block folder (pythonfmu blocks and C blocks)."""
    folders = [*fmubuild.block_folders(), *cbuild.block_folders()]
    return {f"{folder.name}.fmu": folder for folder in folders}


def builder(folder: Path):
    """The module that builds a block folder: cbuild for C blocks, else fmubuild."""
    return cbuild if cbuild.is_c_block(folder) else fmubuild


def ssp_sources(root: Path = SSP_DIR) -> list[Path]:
    return sorted(p.parent for p in root.glob("*/SystemStructure.ssd"))


def newest(paths) -> float:
    return max((p.stat().st_mtime for p in paths if p.exists()), default=0.0)


def fmu_is_stale(name: str) -> bool:
    target = BUILD_DIR / name
    folder = fmu_targets()[name]
    return not target.exists() or \
        target.stat().st_mtime < newest(builder(folder).source_files(folder))


def ssp_inputs(source: Path) -> tuple[list[Path], list[str]]:
    """(the files of an SSP source folder, the FMU names its SSD refers to)."""
    files = sorted(p for p in source.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    fmus = sorted(set(_SOURCE.findall((source / "SystemStructure.ssd").read_text())))
    return files, fmus


def ssp_is_stale(archive: Path) -> bool:
    """True if the archive is missing or older than its SSP sources or its FMUs' sources."""
    source = archive.with_suffix("")
    if not (source / "SystemStructure.ssd").exists():
        return False  # not one of ours: nothing to build it from
    if not archive.exists():
        return True
    files, fmus = ssp_inputs(source)
    known = fmu_targets()
    fmu_sources = [f for name in fmus if name in known
                   for f in builder(known[name]).source_files(known[name])]
    return archive.stat().st_mtime < newest([*files, *fmu_sources, Path(__file__)])


def build_fmus(names=None, log=print) -> list[Path]:
    targets = fmu_targets()
    built = []
    for name in (sorted(targets) if names is None else names):
        if name not in targets:
            continue  # an FMU not built by this project (it must be in build/fmus already)
        log(f"building {name} from {targets[name].relative_to(PROJECT_ROOT)}/")
        built.append(builder(targets[name]).build_fmu(targets[name], BUILD_DIR / name))
    return built


def pack_ssp(source: Path, archive: Path) -> Path:
    files, fmus = ssp_inputs(source)
    entries = {p.relative_to(source).as_posix(): p.read_bytes() for p in files}
    for name in fmus:
        fmu = BUILD_DIR / name
        if not fmu.exists():
            raise OrchestratorError("the SSD refers to an FMU that the build has not made",
                                    file=source / "SystemStructure.ssd",
                                    element=f"resources/{name}", value=str(fmu))
        entries[f"resources/{name}"] = fmu.read_bytes()
    fmubuild.write_zip(entries, archive)
    return archive


def build_ssp(archive: Path, log=print) -> Path:
    """Build one archive from `ssp/<name>/`, rebuilding the FMUs it needs first."""
    source = archive.with_suffix("")
    _files, fmus = ssp_inputs(source)
    build_fmus([n for n in fmus if n in fmu_targets() and fmu_is_stale(n)], log=log)
    log(f"packing {archive.name} from {source.name}/")
    return pack_ssp(source, archive)


def build_all(log=print) -> list[Path]:
    """Build every FMU and pack every SSP source."""
    outputs = build_fmus(log=log)
    for source in ssp_sources():
        archive = source.with_suffix(".ssp")
        log(f"packing {archive.relative_to(PROJECT_ROOT)}")
        outputs.append(pack_ssp(source, archive))
    return outputs
