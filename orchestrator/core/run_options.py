"""The options of one run of an archive, as one frozen record: made once, by the command line
(`orchestrator simulate`'s options) or by the API's keywords, and passed down whole to the
study that runs it, the core's run and its summary's reproducing command. The default output
folder's name is computed from it, so that runs that differ never share a folder."""
import dataclasses
import hashlib
import json
from collections.abc import Mapping
from pathlib import Path

from .errors import ParameterError
from .master import is_finite_number
from .solver_options import parse_solver

GAUSS_SEIDEL = "gauss-seidel"


@dataclasses.dataclass(frozen=True)
class RunOptions:
    """What a run is asked to be; None: the SSD's own value.

    parameter_set: a case (the archive's NAME.ssd, or its sets named NAME).
    start_time, stop_time, step_size [s]: the experiment (default: ssd:DefaultExperiment).
    algorithm: the master's, "gauss-seidel" or "jacobi".
    overrides: `component.variable=value` texts, applied last (a dict {name: value}, as
        fmpy's start_values, is turned into such texts).
    output_interval [s] and output_variables (patterns of component.variable): what is
        recorded (default: the SSD's output annotation, else every column at every step).
    step_timeout [s]: the wall time one FMI call may take (None or 0: no limit).
    isolate: which components run in processes of their own: "auto", "all", "none" or
        component names.
    supervise: the master in a child process this one watches (False: in this process).
    solvers: `[COMPONENT=]METHOD[,step=S][,rtol=R][,atol=A]` texts, how Model Exchange
        components are integrated (core/solver_options.py).
    measured_only: record only the columns the caller's measures read (run_archive's
        `measured_columns`) and those output_variables' patterns name: a campaign's run that
        keeps no results (the measures are the same: the rows are those of the full run)."""

    parameter_set: str | None = None
    start_time: float | None = None
    stop_time: float | None = None
    step_size: float | None = None
    algorithm: str = GAUSS_SEIDEL
    overrides: tuple[str, ...] = ()
    output_interval: float | None = None
    output_variables: tuple[str, ...] | None = None
    step_timeout: float | None = None
    isolate: str | tuple[str, ...] = "auto"
    supervise: bool = True
    solvers: tuple[str, ...] = ()
    measured_only: bool = False

    def __post_init__(self):
        set_field = object.__setattr__.__get__(self)
        set_field("overrides", tuple(override_texts(self.overrides)))
        set_field("solvers", (self.solvers,) if isinstance(self.solvers, str)
                  else tuple(self.solvers))
        for text in self.solvers:
            parse_solver(text)   # refused now, naming it, rather than when the run starts
        variables = self.output_variables
        if isinstance(variables, str):
            variables = variables.split()
        set_field("output_variables", None if variables is None else tuple(variables))
        if not isinstance(self.isolate, str):
            set_field("isolate", tuple(self.isolate))
        check_step_timeout(self.step_timeout)

    @classmethod
    def from_settings(cls, settings: Mapping) -> "RunOptions":
        """The options among a campaign run's settings (JSON: its other keys are the
        study's own, e.g. a settling time)."""
        names = {option.name for option in dataclasses.fields(cls)}
        return cls(**{name: value for name, value in settings.items() if name in names})

    def replace(self, **changes) -> "RunOptions":
        """These options with some changed (a TypeError names an option that is not one)."""
        return dataclasses.replace(self, **changes)

    def default_output_dir(self, archive, **extra) -> Path:
        """results/<archive>[-<set>], and a digest of the overrides and of the options that
        change the results when any is given (the experiment's times, an algorithm other
        than Gauss-Seidel, the recording; `extra`, the caller's own, e.g. a settling time)."""
        return default_output_dir(
            archive, self.parameter_set, self.overrides + self.solvers,
            start_time=self.start_time,
            stop_time=self.stop_time, step_size=self.step_size, algorithm=self.algorithm,
            output_interval=self.output_interval, output_variables=self.output_variables,
            **extra)


def default_output_dir(archive, parameter_set=None, words=(), **options) -> Path:
    """results/<archive>[-<set>], and a digest of `words` (overrides, a campaign's grids...)
    and of the options given (None: not given; the default algorithm is not one) when there
    are any."""
    name = Path(archive).stem + (f"-{parameter_set}" if parameter_set else "")
    if options.get("algorithm") == GAUSS_SEIDEL:
        options.pop("algorithm")
    given = {key: value for key, value in sorted(options.items()) if value is not None}
    if words or given:
        text = json.dumps([list(words), given], sort_keys=True)
        name += "-" + hashlib.sha256(text.encode("utf-8", "surrogateescape")).hexdigest()[:8]
    return Path("results") / name


def override_texts(overrides) -> list[str]:
    """Overrides as `component.variable=value` texts: from a list of such texts, or from a
    dict {"component.variable": value} (fmpy's start_values); a bool becomes true/false."""
    if isinstance(overrides, Mapping):
        def text(value):
            return ("true" if value else "false") if isinstance(value, bool) else \
                repr(value) if isinstance(value, float) else str(value)
        return [f"{name}={text(value)}" for name, value in overrides.items()]
    if isinstance(overrides, str):   # one override given bare, not in a list
        return [overrides]
    return list(overrides)


def check_step_timeout(step_timeout_s) -> None:
    """A step timeout is None, 0 (no limit) or a finite number of seconds > 0."""
    if step_timeout_s is not None and not (is_finite_number(step_timeout_s)
                                           and step_timeout_s >= 0):
        raise ParameterError("the step timeout must be a finite number of seconds >= 0 "
                             "(0: no limit)", file="command line", element="--step-timeout",
                             value=step_timeout_s)
