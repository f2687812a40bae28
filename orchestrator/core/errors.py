"""The errors a user can meet. Each names the file, the element and the value at fault."""


class OrchestratorError(Exception):
    """A user-facing error: printed without a traceback, exit code 2 (input), 3 (run), 4
    (a defect of the master's own) or 130 (interrupted)."""

    exit_code = 2
    results = None   # a failed run's results up to the failure (core.results.Results)

    def __init__(self, message: str, *, file=None, element=None, value=None):
        self.file = None if file is None else str(file)
        self.element = element
        self.value = value
        self.message = message
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = []
        if self.file:
            where.append(self.file)
        if self.element:
            where.append(str(self.element))
        prefix = ": ".join(where)
        text = self.message if self.value is None else f"{self.message} (value: {self.value!r})"
        return f"{prefix}: {text}" if prefix else text


class SspError(OrchestratorError):
    """The SSP archive, its SSD or a parameter file is unreadable, unsafe or inconsistent."""


class ParameterError(OrchestratorError):
    """A parameter set, an override or an experiment setting is unknown or out of range."""


class SimulationError(OrchestratorError):
    """An FMU failed or produced a non-finite value during the run."""

    exit_code = 3


class OutputError(OrchestratorError):
    """The output folder or a results file cannot be created or written (e.g. `-o` names an
    existing file, or the disk is full)."""


class InitializationRefused(ParameterError):
    """An FMU refused the configuration it was given (a parameter value it alone can judge,
    e.g. Delta = 0 inside the declared range) while being initialised: bad input, exit code 2.
    Nothing has been simulated; the FMU's own log names the parameter and the value."""


class RunInterrupted(SimulationError):
    """The run was interrupted (Ctrl-C, SIGTERM): the results so far are kept, marked
    incomplete, and every FMU is freed."""

    exit_code = 130


class ClusterError(OrchestratorError):
    """The Dask cluster a campaign is given cannot be reached (`--scheduler ADDRESS`): exit
    code 2, nothing has run."""


class ClusterLost(SimulationError):
    """The Dask cluster of a campaign was lost while it ran (its scheduler stopped answering):
    exit code 3; every run that finished is kept and stored, and the same command runs the
    rest."""


class InternalError(OrchestratorError):
    """A defect of the master's own, not of the input or of an FMU (an unexpected exception
    while a run was under way): exit code 4, printed as the internal-error line, with
    whatever results the run had computed."""

    exit_code = 4

    def __str__(self) -> str:
        return f"internal error, please report it: {super().__str__()}"
