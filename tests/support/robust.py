"""Helpers of the robustness tests (no tests here): the command line in a subprocess under
observation, the per-process peak memory, file-tree snapshots, archives derived from the circle.

A run is `python -m orchestrator` under observation (observed/sitecustomize.py, in the command's
process and in every Python process it starts): a record of every path they write (an audit
hook) and of the FMI life-cycle calls; its peak memory is the largest sum of the VmHWM of the
command and its child processes seen in /proc while it runs (see `finish`). Every run gets its own TMPDIR
(`<case>/tmp`), so "no orchestrator_* temporary folder left behind" is checked on a folder no
other process uses, and a `..` entry extracted from an archive would land in the snapshotted
case folder.

"Nothing written outside the output folder" is checked three ways: the audit record (every
write by Python code anywhere on the file system must be inside the output folder or the
private TMPDIR), an exact snapshot of the case folder (which catches writes by C code too),
and the list of the repository's top-level entries (nothing created or removed there). The
repository's files themselves are left to the audit record: the team edits them while tests
run (README.md, sources), and a snapshot of their sizes and times would report that work.
"""
import json
import os
import re
import subprocess
import sys
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OBSERVER = Path(__file__).parents[1] / "robustness" / "observed"   # its sitecustomize.py observes each process
DRIVER_LOG = "driver.json"   # each observed process writes driver.json.<pid>
# Written by the C library and the interpreter, not files: allowed anywhere.
_DEVICES = ("/dev/null",)
SSD_NAME = "SystemStructure.ssd"

POLL_PERIOD_S = 0.05


@dataclass
class Run:
    """What a command-line run left: exit code, output, peak memory, wall time, and the
    driver's record (paths written, FMI life-cycle calls)."""

    returncode: int
    stdout: str
    stderr: str
    max_rss_kib: int
    seconds: float
    writes: list
    calls: list

    @property
    def text(self) -> str:
        return self.stdout + self.stderr

    def writes_outside(self, *allowed: Path) -> list[str]:
        """Written paths inside none of the `allowed` folders."""
        roots = [Path(os.path.abspath(folder)) for folder in allowed]
        return [path for path in self.writes if path not in _DEVICES
                and not any(Path(path).is_relative_to(root) for root in roots)]

    def unfreed(self) -> list[str]:
        """Instances instantiated and never freed (fmi2FreeInstance)."""
        names = [name for name, call in self.calls if call == "instantiate"]
        freed = {name for name, call in self.calls if call == "freeInstance"}
        return [name for name in names if name not in freed]


def environment(case: Path) -> dict:
    """The subprocess environment: a private TMPDIR under `case`, the project importable, no
    bytecode written (Python's own caches are not the orchestrator's output)."""
    tmp = case / "tmp"
    tmp.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env["TMPDIR"] = str(tmp)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


def start(args, case: Path, *, inject: str | None = None, driver: bool = True):
    """Start `python -m orchestrator ARGS` in `case`, under observation (observed/
    sitecustomize.py, in it and in every Python process it starts), or with driver=False
    without (no record)."""
    command = [sys.executable, "-m", "orchestrator", *map(str, args)]
    env = environment(case)
    if driver:
        env["PYTHONPATH"] = os.pathsep.join([str(OBSERVER), env["PYTHONPATH"]])
        env["ROBUST_DRIVER_LOG"] = str(case / DRIVER_LOG)
        env["ROBUST_DRIVER_INJECT"] = inject or "-"
    for old in _driver_files(case):
        old.unlink()
    stdout = open(case / "stdout.txt", "w")
    stderr = open(case / "stderr.txt", "w")
    try:
        process = subprocess.Popen(command, cwd=case, env=env, stdout=stdout,
                                   stderr=stderr, stdin=subprocess.DEVNULL)
    finally:
        stdout.close()
        stderr.close()
    process.observed = driver
    return process


def finish(process, case: Path, started: float, timeout: float = 300.0,
           on_poll=None) -> Run:
    """Wait for `process`, polling /proc for its memory; `on_poll(rss_kib)` is called at each
    poll while it runs.

    The peak reported is the largest VmHWM (the kernel's high-water mark of the resident set
    of the program the process runs) seen while it ran. Not wait4's ru_maxrss: a child forked
    from pytest carries into ru_maxrss the resident size the pytest process had when it forked
    (Linux keeps it across exec), hundreds of MB late in a test session."""
    deadline = started + timeout
    peak = 0
    while True:
        pid, status, _usage = os.wait4(process.pid, os.WNOHANG)
        if pid:
            break
        if time.monotonic() > deadline:
            process.kill()
        memory = tree_memory_kib(process.pid)
        if memory is not None:
            peak = max(peak, memory[1])
            if on_poll is not None:
                on_poll(memory[0])
        time.sleep(POLL_PERIOD_S)
    process.returncode = os.waitstatus_to_exitcode(status)
    record = merged_record(case, process)
    return Run(process.returncode, (case / "stdout.txt").read_text(),
               (case / "stderr.txt").read_text(), peak,
               time.monotonic() - started, record["writes"], record["calls"])


def _driver_files(case: Path) -> list[Path]:
    """The observed processes' records, and any a killed process left half-written (under
    the name observed/sitecustomize.py writes them before renaming them)."""
    return [*case.glob(f"{DRIVER_LOG}.*"), *case.glob(f".partial-{DRIVER_LOG}.*")]


def merged_record(case: Path, process) -> dict:
    """The observed processes' records, the command's own first (a process that died wrote
    none: then "<no record: the process died>" stands among the writes)."""
    record = {"writes": [], "calls": []}
    if not getattr(process, "observed", False):
        return record
    own = case / f"{DRIVER_LOG}.{process.pid}"
    others = sorted(p for p in case.glob(f"{DRIVER_LOG}.*") if p != own)
    if not own.exists():
        record["writes"].append("<no record: the process died>")
    for path in ([own] if own.exists() else []) + others:
        part = json.loads(path.read_text())
        record["writes"] += part["writes"]
        record["calls"] += part["calls"]
    return record


def run_cli(args, case: Path, **kwargs) -> Run:
    case.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    return finish(start(args, case, **kwargs), case, started)


# --------------------------------------------------------------------------------------------
# File-tree snapshots
# --------------------------------------------------------------------------------------------

def _entries(root: Path, skip) -> dict[str, tuple[int, int]]:
    found = {}
    for folder, dirs, files in os.walk(root):
        here = Path(folder)
        dirs[:] = [d for d in dirs if not skip(here / d, True)]
        for name in files:
            path = here / name
            if skip(path, False):
                continue
            try:
                status = path.lstat()
            except FileNotFoundError:
                continue
            found[str(path)] = (status.st_size, status.st_mtime_ns)
    return found


def snapshot(case: Path, output: Path) -> dict[str, tuple[int, int]]:
    """Files of the case folder (but its output folder and the driver's own files), with size
    and modification time, and the names of the repository's top-level entries."""
    output = output.resolve()
    own = {case / "stdout.txt", case / "stderr.txt", *_driver_files(case)}

    def skip_case(path: Path, _is_dir: bool) -> bool:
        return path.resolve() == output or path in own

    tree = _entries(case, skip_case)
    for path in ROOT.iterdir():
        tree[f"{path}{'/' if path.is_dir() else ''}"] = (0, 0)
    return tree


def changes(before: dict, after: dict) -> list[str]:
    """Paths created, changed or removed between two snapshots."""
    return sorted(path for path in before.keys() | after.keys()
                  if before.get(path) != after.get(path))


def leftover_temporary_folders(case: Path) -> list[str]:
    """What the run left in its private TMPDIR (orchestrator_* folders, or anything else)."""
    return sorted(p.name for p in (case / "tmp").iterdir())


# --------------------------------------------------------------------------------------------
# Archives
# --------------------------------------------------------------------------------------------

def archive_members(archive: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(archive) as source:
        return {info.filename: source.read(info) for info in source.infolist()
                if not info.is_dir()}


def write_archive(path: Path, members: dict[str, bytes | str]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as target:
        for name, data in members.items():
            target.writestr(name, data)
    return path


def variant(original: Path, path: Path, edit=None, files=None, drop=()) -> Path:
    """A copy of `original` with its SSD passed through `edit` (text -> text), `files` added
    or replaced, and the members in `drop` left out."""
    members = archive_members(original)
    if edit is not None:
        members[SSD_NAME] = edit(members[SSD_NAME].decode("utf-8")).encode("utf-8")
    for name in drop:
        members.pop(name)
    members.update(files or {})
    return write_archive(path, members)


def replace_once(text: str, old: str, new: str) -> str:
    """`text` with the single occurrence of `old` replaced (fails loudly if not single)."""
    count = text.count(old)
    if count != 1:
        raise AssertionError(f"{old!r} occurs {count} times, expected once")
    return text.replace(old, new)


def line_of(text: str, fragment: str) -> int:
    """1-based number of the first line of `text` containing `fragment`."""
    return next(number for number, line in enumerate(text.splitlines(), start=1)
                if fragment in line)


def connector_line(component: str, connector: str) -> str:
    """The regex of a connector element inside a component of the circle's SSD."""
    return (rf'(<ssd:Component name="{component}".*?)'
            rf'(<ssd:Connector name="{connector}" [^\n]*</ssd:Connector>)')


def edit_connector(text: str, component: str, connector: str, transform) -> str:
    """Pass one connector element of the SSD text through `transform` (element text -> text)."""
    pattern = re.compile(connector_line(component, connector), re.S)
    match = pattern.search(text)
    if match is None:
        raise AssertionError(f"no connector {component}.{connector} in the SSD")
    start, end = match.span(2)
    return text[:start] + transform(match.group(2)) + text[end:]


# --------------------------------------------------------------------------------------------
# Results files
# --------------------------------------------------------------------------------------------

def csv_lines(path: Path) -> list[str]:
    return path.read_text().splitlines()


def last_line_is_complete(path: Path) -> bool:
    """The file ends with a newline and its last row has the header's count of numbers."""
    text = path.read_text()
    lines = text.splitlines()
    if not text.endswith("\n") or len(lines) < 2:
        return False
    header, last = lines[0].split(","), lines[-1].split(",")
    try:
        [float(cell) for cell in last]
    except ValueError:
        return False
    return len(last) == len(header)


def descendants(pid: int) -> list[int]:
    """The child processes of `pid`, their children, and so on (from /proc)."""
    found, queue = [], [pid]
    while queue:
        parent = queue.pop()
        try:   # a process that ended since its parent listed it has no tasks left
            tasks = list(Path(f"/proc/{parent}/task").iterdir())
        except OSError:
            continue
        for task in tasks:
            try:
                children = [int(c) for c in (task / "children").read_text().split()]
            except OSError:
                continue
            found += children
            queue += children
    return found


def tree_memory_kib(pid: int) -> tuple[int, int] | None:
    """(VmRSS, VmHWM) of a running process and its descendants, summed [KiB] (the master runs
    in a child of the command); None once the process has exited."""
    own = memory_kib(pid)
    if own is None:
        return None
    parts = [own] + [m for m in map(memory_kib, descendants(pid)) if m is not None]
    return sum(p[0] for p in parts), sum(p[1] for p in parts)


def memory_kib(pid: int) -> tuple[int, int] | None:
    """(VmRSS, VmHWM) of a running process [KiB], from /proc; None once it has exited."""
    found = {}
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith(("VmRSS:", "VmHWM:")):
                    found[line[:5]] = int(line.split()[1])
    except (FileNotFoundError, ProcessLookupError):
        return None
    if len(found) < 2:
        return None  # a zombie: its memory is gone
    return found["VmRSS"], found["VmHWM"]


def last_time(csv_path: Path) -> float | None:
    """The time of the last complete row of a results file being written (None: no row)."""
    try:
        with open(csv_path, "rb") as handle:
            handle.seek(0, os.SEEK_END)
            size = handle.tell()
            handle.seek(max(0, size - 4096))
            tail = handle.read()
    except FileNotFoundError:
        return None
    lines = tail.split(b"\n")[:-1]  # what follows the last newline is not complete yet
    for line in reversed(lines):
        try:
            return float(line.split(b",", 1)[0])
        except ValueError:
            continue  # the header, or a line cut by the 4 kB window
    return None


def count_lines(path: Path) -> int:
    lines = 0
    with open(path, "rb") as handle:
        while chunk := handle.read(1 << 20):
            lines += chunk.count(b"\n")
    return lines


def rewrite_fmu(fmu: bytes, edit) -> bytes:
    """An FMU (zip bytes) with each member passed through `edit(name, data) -> bytes | None`
    (None leaves the member out)."""
    import io
    target = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(fmu)) as source, \
            zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as copy:
        for info in source.infolist():
            data = edit(info.filename, source.read(info))
            if data is not None:
                copy.writestr(info, data)
    return target.getvalue()


def corrupt_member(fmu: bytes, member: str) -> bytes:
    """The FMU with 64 bytes inside `member`'s compressed data inverted (its decompression or
    its CRC check then fails)."""
    data = bytearray(fmu)
    header = data.find(b"PK\x03\x04")
    while header >= 0:
        name_length = int.from_bytes(data[header + 26:header + 28], "little")
        extra_length = int.from_bytes(data[header + 28:header + 30], "little")
        name = data[header + 30:header + 30 + name_length].decode()
        start = header + 30 + name_length + extra_length
        if name == member:
            for at in range(start + 1000, start + 1064):
                data[at] ^= 0xFF
            return bytes(data)
        header = data.find(b"PK\x03\x04", start)
    raise AssertionError(f"no member {member} in the FMU")
