"""The one place where an FMU's modelDescription.xml is read: bounded in size, refused when it
declares a DOCTYPE or ENTITY (xmlsafe), read into the records of core/description_reader.py
(ModelDescription, ModelVariable, DeclaredType, CoSimulation: the attribute names of fmpy's reader,
whose validate=False semantics they keep) without schema validation (compliance is `validate_fmu`'s
job, so that a third-party FMU with a cosmetic defect still runs), and cached per file. What leaves
a variable undefined (no name, no valueReference, no type, an undeclared type, a reference to no
variable) is refused, naming the element and the value. Reading it imports neither fmpy nor numpy:
`import fmpy` alone costs about 125 ms of every run's start-up.

FMU archives: every member of an FMU file must pass its CRC check (a corrupt FMU is refused
here, naming the member, rather than failing while the master unpacks it), and the FMU must
unpack to no more than the archive limits (`xmlsafe.DEFAULT_LIMITS`: 1 GiB per member, 2 GiB in
all, bytes counted as they are decompressed), so that an FMU that is a zip bomb is refused
before the master unpacks it. An FMU made by pythonfmu (generationTool "PythonFMU ...") must
carry resources/slavemodule.txt and the script it names: without them pythonfmu's binary
crashes the whole host process (segmentation fault) in fmi2Instantiate.

A supervised run's child process is handed the descriptions its parent read and checked
(`described`, `take_described`): the same files are not read and checked twice.
"""
import hashlib
import lzma
import os
import posixpath
import zipfile
import zlib
from functools import lru_cache
from pathlib import Path

from .description_reader import read_description
from .errors import SspError
from .xmlsafe import DEFAULT_LIMITS, parse_xml_bytes

MODEL_DESCRIPTION = "modelDescription.xml"


def _model_description_bytes(fmu_path: Path) -> bytes:
    """modelDescription.xml of an FMU file or extracted FMU folder, bounded in size."""
    limit = DEFAULT_LIMITS.max_xml_bytes
    if fmu_path.is_dir():
        with open(fmu_path / MODEL_DESCRIPTION, "rb") as stream:
            data = stream.read(limit + 1)
    else:
        with zipfile.ZipFile(fmu_path) as fmu, fmu.open(MODEL_DESCRIPTION) as stream:
            data = stream.read(limit + 1)
    if len(data) > limit:
        raise ValueError(f"{MODEL_DESCRIPTION} larger than {limit} bytes")
    return data


# What reading a corrupt FMU member raises (bad CRC, truncated or invalid compressed data).
_MEMBER_READ_ERRORS = (zipfile.BadZipFile, EOFError, OSError, NotImplementedError, ValueError,
                       zlib.error, lzma.LZMAError, RuntimeError)
PYTHONFMU_SCRIPT_INDEX = "resources/slavemodule.txt"


def _check_fmu_archive(fmu_path: Path, label: str, limits=DEFAULT_LIMITS) -> None:
    """Refuse an FMU file with a member that fails its CRC check or that unpacks to more than
    `limits` allow (see the module docstring)."""
    if fmu_path.is_dir():
        return
    where = "FMU archive"
    total = 0
    try:
        with zipfile.ZipFile(fmu_path) as fmu:
            for info in fmu.infolist():
                where = f"member {info.filename!r}"
                size = 0
                with fmu.open(info) as member:
                    while chunk := member.read(1 << 20):
                        size += len(chunk)
                        total += len(chunk)
                        if size > limits.max_entry_bytes or total > limits.max_total_bytes:
                            raise SspError(
                                f"FMU unpacks to more than the limits of "
                                f"{limits.max_entry_bytes} bytes per member and "
                                f"{limits.max_total_bytes} in all", file=label, element=where,
                                value=total)
    except _MEMBER_READ_ERRORS as error:
        raise SspError(f"corrupt FMU archive: {error}", file=label, element=where) from None


def _member_names(fmu_path: Path) -> set[str]:
    if fmu_path.is_dir():
        return {p.relative_to(fmu_path).as_posix() for p in fmu_path.rglob("*") if p.is_file()}
    with zipfile.ZipFile(fmu_path) as fmu:
        return set(fmu.namelist())


def _check_pythonfmu_resources(fmu_path: Path, md, label: str) -> None:
    """A pythonfmu FMU needs its script index and script (see the module docstring)."""
    if not (md.generationTool or "").lower().startswith("pythonfmu"):
        return
    names = _member_names(fmu_path)
    problem = None
    if PYTHONFMU_SCRIPT_INDEX not in names:
        problem = PYTHONFMU_SCRIPT_INDEX
    else:
        if fmu_path.is_dir():
            index = (fmu_path / PYTHONFMU_SCRIPT_INDEX).read_bytes()
        else:
            with zipfile.ZipFile(fmu_path) as fmu:
                index = fmu.read(PYTHONFMU_SCRIPT_INDEX)
        module = index.decode("utf-8", "replace").strip()
        if f"resources/{module}.py" not in names:
            problem = f"resources/{module}.py"
    if problem is not None:
        raise SspError(f"this pythonfmu FMU lacks {problem}: its binary would crash the host "
                       f"process in fmi2Instantiate", file=label, element=MODEL_DESCRIPTION,
                       value=md.generationTool)


def pythonfmu_modules(fmu_path: Path, md) -> dict[str, str] | None:
    """For a pythonfmu FMU: its Python modules (resources/*.py) by module name, each with the
    SHA-256 of its text; None for any other FMU. pythonfmu runs every FMU of a process in one
    interpreter and imports modules by name, so two FMUs whose modules share a name but not
    their text cannot live in one process (the second would run the first's code)."""
    if not (md.generationTool or "").lower().startswith("pythonfmu"):
        return None
    if fmu_path.is_dir():
        scripts = {p.stem: p.read_bytes() for p in (fmu_path / "resources").glob("*.py")}
        return {name: hashlib.sha256(text).hexdigest() for name, text in scripts.items()}
    status = os.stat(fmu_path)   # a campaign's worker asks at every run: read once
    return dict(_archived_modules(str(Path(fmu_path).resolve()), status.st_mtime_ns,
                                  status.st_size))


@lru_cache(maxsize=64)
def _archived_modules(path: str, _mtime_ns: int, _size: int) -> tuple:
    """pythonfmu_modules of an FMU file, once per file version: (name, digest) pairs."""
    with zipfile.ZipFile(path) as fmu:
        scripts = {posixpath.basename(name)[:-3]: fmu.read(name) for name in fmu.namelist()
                   if posixpath.dirname(name) == "resources" and name.endswith(".py")}
    return tuple((name, hashlib.sha256(text).hexdigest()) for name, text in scripts.items())


@lru_cache(maxsize=64)
def _cached_model_description(path: str, mtime_ns: int, size: int):
    """The checked reading, once per file version; errors name the file by `path`."""
    fmu_path, label = Path(path), path
    try:
        data = _model_description_bytes(fmu_path)
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as error:
        raise SspError(f"cannot read {MODEL_DESCRIPTION}: {error}", file=label,
                       element=MODEL_DESCRIPTION) from None
    _check_fmu_archive(fmu_path, label)
    file = f"{label}/{MODEL_DESCRIPTION}"
    md = read_description(parse_xml_bytes(data, file), file)
    _check_pythonfmu_resources(fmu_path, md, label)
    if md.fmiVersion.startswith("3."):
        _name_types_as_fmi2(md)
    return md


# FMI 3.0 type -> its SSP 1.0 connector type, the master's name for it (FMI 2.0's): SSP 1.0
# has Real for both float types and Integer for every integer type. A variable keeps its own
# FMI type as `fmi_type` (core/fmi_versions.py calls the functions of that type).
_SSP_TYPE_NAMES = {"Float64": "Real", "Float32": "Real",
                   **{f"{sign}Int{bits}": "Integer" for sign in ("", "U")
                      for bits in (8, 16, 32, 64)}}


def _name_types_as_fmi2(md) -> None:
    """Give an FMI 3.0 FMU's variables the type names the master, the SSP checks and the
    parameter sets use (Real, Integer, Boolean, String, Enumeration, Binary, Clock); the
    FMI 3.0 type stays in `fmi_type`."""
    for variable in md.modelVariables:
        variable.type = _SSP_TYPE_NAMES.get(variable.type, variable.type)


# Descriptions read and checked by the parent process, by (path, mtime_ns, size): a file of
# the same path, modification time and size is not read again (take_described).
_handed: dict[tuple[str, int, int], object] = {}


def described(fmu_paths) -> dict[tuple[str, int, int], object]:
    """The descriptions of these FMU files, read and checked here (or already cached), by
    (path, modification time, size): what a child process that loads the same files is
    given (take_described)."""
    found = {}
    for fmu_path in fmu_paths:
        path = str(Path(fmu_path).resolve())
        status = os.stat(path)
        key = (path, status.st_mtime_ns, status.st_size)
        found[key] = _handed.get(key) or _cached_model_description(*key)
    return found


def take_described(descriptions: dict[tuple[str, int, int], object]) -> None:
    """Use the descriptions a parent process read and checked (`described`) for the files
    that have not changed since."""
    _handed.update(descriptions)


def model_description(fmu_path: Path, label: str | None = None):
    """The ModelDescription of an FMU, cached per file (path, modification time and size,
    whatever `label` the caller's errors name the FMU by: the checks and the master read it
    once between them)."""
    fmu_path = Path(fmu_path).resolve()
    path = str(fmu_path)
    label = path if label is None else label
    try:
        status = os.stat(fmu_path)
    except OSError:
        raise SspError("FMU not found", file=label) from None
    handed = _handed.get((path, status.st_mtime_ns, status.st_size))
    if handed is not None:
        return handed
    try:
        return _cached_model_description(path, status.st_mtime_ns, status.st_size)
    except SspError as error:   # the same error, naming the FMU as the caller does
        file = label + error.file[len(path):] if error.file.startswith(path) else error.file
        raise SspError(error.message, file=file, element=error.element,
                       value=error.value) from None


def variable_unit(variable) -> str | None:
    """The unit of an FMI Real: its own unit attribute, else its declaredType's."""
    if variable.unit:
        return variable.unit
    declared = variable.declaredType
    return declared.unit if declared is not None and declared.unit else None


def validate_fmu(path) -> list[str]:
    """The problems fmpy's validation (as run by `fmpy validate`) finds in an FMU; [] when clean."""
    path = Path(path)
    if not path.exists():
        return [f"{path}: file not found"]
    try:
        parse_xml_bytes(_model_description_bytes(path), f"{path}/{MODEL_DESCRIPTION}")
    except SspError as error:
        return [str(error)]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as error:
        return [f"{path}: cannot read {MODEL_DESCRIPTION}: {error}"]
    from fmpy.validation import validate_fmu as fmpy_validate_fmu
    return list(fmpy_validate_fmu(str(path)))
