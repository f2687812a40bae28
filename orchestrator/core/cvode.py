"""CVODE (SUNDIALS 7, the libraries fmpy ships, called through fmpy.sundials' ctypes
declarations) integrating a Model Exchange component (core/model_exchange.py): BDF with a
dense linear solver, each state's absolute tolerance the relative one times its nominal value
(unless the Solver gives one), root finding on the event indicators, and CVodeSetStopTime
at every target, so that the solver never steps past a communication point or a time event
(an input set there, or an event, is then seen from the point on).

A model without continuous states is given one dummy state of derivative zero, so that the
event indicators are still watched between communication points.

Imported only when a component is integrated with CVODE: fmpy's import costs about 0.1 s.
"""
import ctypes

from fmpy import sundials as sun
from fmpy.sundials import cvode as sun_cvode

from .errors import SimulationError

_set_stop_time = sun_cvode.sundials_cvode.CVodeSetStopTime
_set_stop_time.argtypes = [ctypes.c_void_p, sun.sunrealtype]
_set_stop_time.restype = ctypes.c_int
CV_TSTOP_RETURN, CV_ROOT_RETURN = 1, 2
MAX_STEPS = 100_000   # internal steps in one call, before CVODE gives up


class CvodeIntegrator:
    """One CVODE instance for one component (see the module docstring)."""

    def __init__(self, instance, solver, time_s: float):
        self.instance = instance
        self.solver = solver
        self.size = max(1, len(instance.states))
        self.dummy = len(instance.states) == 0
        self.context = sun.SUNContext()
        self._check(sun.SUNContext_Create(sun.SUN_COMM_NULL, ctypes.byref(self.context)),
                    "SUNContext_Create")
        self.vector = sun.N_VNew_Serial(self.size, self.context)
        self.tolerances = sun.N_VNew_Serial(self.size, self.context)
        self.data = sun.NV_DATA_S(self.vector)
        self.memory = sun.CVodeCreate(sun.CV_BDF, self.context)
        self.errors: list[str] = []
        self._derivatives = (ctypes.c_double * len(instance.states))()
        # the callbacks, kept while CVODE may call them
        self._rhs = sun.CVRhsFn(self._right_hand_side)
        self._roots = sun.CVRootFn(self._root_function)
        self._handler = sun.SUNErrHandlerFn(self._error_handler)
        self._load_states()
        self._check(sun.CVodeInit(self.memory, self._rhs, time_s, self.vector), "CVodeInit")
        self._set_tolerances()
        self._check(sun.CVodeRootInit(self.memory, len(instance.indicators), self._roots),
                    "CVodeRootInit")
        self.matrix = sun.SUNDenseMatrix(self.size, self.size, self.context)
        self.linear_solver = sun.SUNLinSol_Dense(self.vector, self.matrix, self.context)
        self._check(sun.CVodeSetLinearSolver(self.memory, self.linear_solver, self.matrix),
                    "CVodeSetLinearSolver")
        self._check(sun.CVodeSetMaxNumSteps(self.memory, MAX_STEPS), "CVodeSetMaxNumSteps")
        self._check(sun.CVodeSetNoInactiveRootWarn(self.memory), "CVodeSetNoInactiveRootWarn")
        self._check(sun.SUNContext_PushErrHandler(self.context, self._handler, None),
                    "SUNContext_PushErrHandler")

    def _check(self, status: int, what: str) -> None:
        if status < 0:
            detail = f": {self.errors[-1]}" if self.errors else ""
            raise self.instance.failure(f"CVODE: {what} failed (code {status}){detail}",
                                        self.instance.time)

    def _error_handler(self, _line, function, _file, message, code, _data, _context):
        self.errors.append(f"{(function or b'').decode()}: {(message or b'').decode()} "
                           f"({code})")

    def _load_states(self) -> None:
        """The vector from the FMU's states (the dummy state: 0)."""
        for i in range(len(self.instance.states)):
            self.data[i] = self.instance.states[i]
        if self.dummy:
            self.data[0] = 0.0

    def _set_tolerances(self) -> None:
        relative = self.solver.relative_tolerance
        nominals = (ctypes.c_double * len(self.instance.states))()
        self.instance.read("NominalsOfContinuousStates", nominals)
        tolerances = sun.NV_DATA_S(self.tolerances)
        for i in range(self.size):
            nominal = abs(nominals[i]) if i < len(nominals) and nominals[i] else 1.0
            tolerances[i] = self.solver.absolute_tolerance if \
                self.solver.absolute_tolerance is not None else relative * nominal
        self._check(sun.CVodeSVtolerances(self.memory, relative, self.tolerances),
                    "CVodeSVtolerances")

    def _put_states(self, vector) -> None:
        if self.dummy:
            return
        data = sun.NV_DATA_S(vector)
        states = self.instance.states
        for i in range(len(states)):
            states[i] = data[i]
        self.instance.set_states(states)

    def _right_hand_side(self, time_s, vector, derivative, _data) -> int:
        try:
            self.instance.set_time(time_s)
            self._put_states(vector)
            out = sun.NV_DATA_S(derivative)
            if self.dummy:
                out[0] = 0.0
                return 0
            self.instance.read("Derivatives", self._derivatives)
            for i, value in enumerate(self._derivatives):
                out[i] = value
            return 0
        except SimulationError as error:   # told back once CVODE returns
            self.errors.append(str(error))
            return -1

    def _root_function(self, time_s, vector, out, _data) -> int:
        try:
            self.instance.set_time(time_s)
            self._put_states(vector)
            indicators = self.instance.indicators
            self.instance.read("EventIndicators", indicators)
            for i, value in enumerate(indicators):
                out[i] = value
            return 0
        except SimulationError as error:
            self.errors.append(str(error))
            return -1

    def restart(self, time_s: float) -> None:
        """Start again at `time_s` from the FMU's states (after an event)."""
        self._load_states()
        self._check(sun.CVodeReInit(self.memory, time_s, self.vector), "CVodeReInit")
        self._set_tolerances()

    def advance(self, time_s: float, target_s: float) -> tuple[float, bool]:
        """Integrate towards `target_s`: (time reached, whether a state event stopped it);
        the FMU is left at that time with those states."""
        self._check(_set_stop_time(self.memory, target_s), "CVodeSetStopTime")
        reached = sun.realtype(time_s)
        flag = sun.CVode(self.memory, target_s, self.vector, ctypes.byref(reached),
                         sun.CV_NORMAL)
        self._check(flag, f"CVode from t = {time_s:.9g} s to {target_s:.9g} s")
        self.instance.set_time(reached.value)
        self._put_states(self.vector)
        return reached.value, flag == CV_ROOT_RETURN

    def __del__(self):
        memory = getattr(self, "memory", None)
        if memory:
            sun.CVodeFree(ctypes.byref(ctypes.c_void_p(memory)))
