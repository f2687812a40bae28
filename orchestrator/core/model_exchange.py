"""A Model Exchange FMU as a co-simulation component: the master sees an FmuInstance whose
step from t to t + h integrates the FMU's continuous states with a solver
(core/system.Solver: CVODE by default, or explicit Euler or RK4 at a fixed step), handling
its events on the way.

The call sequence (FMI 2.0, section 3.2.1; FMI 3.0, section 3.2):
- initialization as co-simulation (parameters, setup, initialization mode, the master's
  propagation passes); after fmi2ExitInitializationMode (fmi3ExitInitializationMode) the FMU
  is in event mode: its discrete states are updated until it needs no more
  (fmi2NewDiscreteStates, fmi3UpdateDiscreteStates), then it enters continuous-time mode;
- a step: the inputs are set (by the master, in continuous-time mode); the solver advances
  to the end of the step or to the next time event, whichever is first, or stops at a state
  event (an event indicator changes sign: CVODE finds the root, the fixed-step methods
  stop at the end of the sub-step in which it changed); after every accepted solver step
  fmi2CompletedIntegratorStep says whether the FMU needs an event; at an event the FMU
  enters event mode, its discrete states are updated, it returns to continuous time and the
  solver starts again from the states it then has;
- an FMU that asks to terminate (in an event update or a completed step) ends the run there,
  as a co-simulation FMU's stop does (fmu.StopAsked).

Inputs are set at the communication points only, as for a co-simulation FMU: between them
they hold their values (zero-order hold), and a discrete input's change is seen by the FMU at
its next event.
"""
import ctypes
import math

from .errors import SimulationError
from .fmu import FmuInstance, StopAsked, element_names
from .me_binding import me_standard_of
from .system import Solver

# Two times closer than this fraction of the step are one (an event at the step's end).
TIME_EPSILON = 1e-10
MAX_EVENTS_AT_ONE_TIME = 1000


class ModelExchangeInstance(FmuInstance):
    """An FmuInstance of a Model Exchange FMU, stepped by a solver (the module docstring)."""

    def __init__(self, name, fmu_path, unzip_root, label=None, solver: Solver | None = None):
        super().__init__(name, fmu_path, unzip_root, label)
        self.standard = me_standard_of(self.description)
        self.solver_options = solver or Solver()
        self.states = self.indicators = None   # sized once structural parameters are set
        self.next_event_time = None   # [s]
        self.integrator = None
        self.time = None              # [s] the FMU's time

    def instantiate(self) -> None:
        if self.description.modelExchange is None:
            raise SimulationError("the FMU has no ModelExchange interface", file=self.label,
                                  element=self.name)
        self._load_and_instantiate(f"{self.fmi}InstantiateModelExchange")

    def native_function(self, name: str) -> int | None:
        """None for the step (the C step loop cannot integrate), else the FMU's function."""
        return None if name.endswith("DoStep") else super().native_function(name)

    # -- the FMU's model, as the solvers call it ----------------------------------------------
    def _checked(self, what: str, status: int, time_s: float | None) -> None:
        if status > 1:
            self._refused(f"{self.fmi}{what}", status, time_s)

    def set_time(self, time_s: float) -> None:
        self._checked("SetTime", self.binding.set_time(time_s), time_s)
        self.time = time_s

    def set_states(self, states) -> None:
        self._checked("SetContinuousStates", self.binding.set_states(states), self.time)

    def read(self, what: str, array) -> None:
        """Fill `array` with ContinuousStates, Derivatives, EventIndicators or
        NominalsOfContinuousStates."""
        if len(array):
            self._checked(f"Get{what}", self.binding.get(what, array), self.time)

    def derivatives(self, time_s: float, states, out) -> None:
        """The derivatives at `time_s` and `states` into `out`."""
        self.set_time(time_s)
        self.set_states(states)
        self.read("Derivatives", out)

    # -- life cycle -----------------------------------------------------------------------------
    def exit_initialization(self, time: float) -> None:
        """End initialization: the event iteration, continuous-time mode, the solver made."""
        super().exit_initialization(time)
        self.time = time
        md = self.description
        self.states = (ctypes.c_double * self._count(
            md.derivativeReferences, md.numberOfContinuousStates))()
        self.indicators = (ctypes.c_double * self._count(
            md.eventIndicatorReferences, md.numberOfEventIndicators))()
        self._update_discrete_states(time)
        self.read("ContinuousStates", self.states)
        self.integrator = make_integrator(self, self.solver_options, time)

    def _count(self, references: tuple[int, ...], declared: int) -> int:
        """How many values the ModelStructure's entries hold: FMI 3.0 counts an array's
        elements (its shape from the structural parameters set); FMI 2.0 its count."""
        if not references:
            return declared
        by_reference = self.by_reference
        return sum(len(element_names(by_reference[reference], by_reference, self.sizes))
                   if reference in by_reference else 1 for reference in references)

    def _update_discrete_states(self, time_s: float) -> bool:
        """Update the discrete states until the FMU needs no more, then enter continuous-time
        mode; whether the continuous states jumped. StopAsked if the FMU asks to stop."""
        jumped = False
        while True:
            update = self.binding.update_discrete_states()
            self._checked("UpdateDiscreteStates" if self.fmi == "fmi3" else
                          "NewDiscreteStates", update.status, time_s)
            jumped |= update.values_changed or update.nominals_changed
            if update.terminate:
                raise StopAsked(self.name, time_s, f"{self.fmi} event update")
            if not update.needs_more:
                break
        self.next_event_time = update.next_event_time
        self._checked("EnterContinuousTimeMode", self.binding.enter_continuous_time_mode(),
                      time_s)
        return jumped

    def _event(self, time_s: float) -> None:
        """Handle an event at `time_s`; the solver restarts from the FMU's states."""
        self._checked("EnterEventMode", self.binding.enter_event_mode(), time_s)
        self._update_discrete_states(time_s)
        self.read("ContinuousStates", self.states)
        self.integrator.restart(time_s)

    # -- inputs ---------------------------------------------------------------------------------
    def setter(self, batch):
        """`set(time)`: set the batch's values; in continuous-time mode, a batch with discrete
        variables whose values changed is set in event mode (FMI 2.0, 3.2.3: a discrete
        input changes only at an event), and the solver starts again after it."""
        plain = super().setter(batch)
        discrete = any(self.by_reference[reference].variability != "continuous"
                       for reference in batch.ref_list)
        if not discrete:
            return plain
        held = [None]

        def set_inputs(time_s):
            if self.integrator is None:   # initialization: any variable may be set
                plain(time_s)
                return
            values = batch.values[:]
            if values == held[0]:
                return
            held[0] = values
            self._checked("EnterEventMode", self.binding.enter_event_mode(), time_s)
            plain(time_s)
            self._update_discrete_states(time_s)
            self.read("ContinuousStates", self.states)
            self.integrator.restart(time_s)
        return set_inputs

    # -- a step ---------------------------------------------------------------------------------
    def stepper(self):
        """`step(time, step_size)`: integrate from `time` to `time + step_size`."""
        return self.integrate

    def do_step(self, time: float, step: float) -> None:
        self.integrate(time, step)

    def integrate(self, time: float, step_size: float) -> None:
        """Advance from `time` to `time + step_size`, every event on the way handled;
        StopAsked when the FMU asks to end the run, SimulationError when it fails."""
        end = time + step_size
        close = TIME_EPSILON * max(step_size, 1e-300)
        now = time
        marker = self._marker
        marker.begin(marker.call_id(f"{self.fmi} integration", self.name), time)
        events = 0   # at one time: an FMU that always asks for one more is refused
        try:
            while end - now > close:
                if self.next_event_time is not None and self.next_event_time <= now + close:
                    events += 1   # a time event at the time the last one left it
                    self._zeno(events, now)
                    self._event(now)
                    continue
                target = end
                if self.next_event_time is not None and self.next_event_time < end - close:
                    target = self.next_event_time
                before = now
                now, state_event = self.integrator.advance(now, target)
                if abs(now - target) <= close:
                    now = target
                events = events + 1 if now - before <= close else 0
                self._zeno(events, now)
                self.set_time(now)
                step_event = self._completed_step(now)
                time_event = self.next_event_time is not None and \
                    self.next_event_time <= now + close
                if state_event or time_event or step_event:
                    self._event(now)
        except OSError as error:  # a crash reported by ctypes (access violation)
            raise self.failure(f"{self.fmi} integration failed: {error}", now) from None
        finally:
            marker.end()

    def _zeno(self, events: int, time_s: float) -> None:
        """Refuse an FMU that keeps asking for events at one time (no progress)."""
        if events > MAX_EVENTS_AT_ONE_TIME:
            raise self.failure(f"more than {MAX_EVENTS_AT_ONE_TIME} events at one time: the "
                               f"integration makes no progress", time_s)

    def _completed_step(self, time_s: float) -> bool:
        """fmi2CompletedIntegratorStep: whether the FMU asks for an event now."""
        status, enter, terminate = self.binding.completed_step()
        self._checked("CompletedIntegratorStep", status, time_s)
        if terminate:
            raise StopAsked(self.name, time_s, f"{self.fmi}CompletedIntegratorStep")
        return enter


def runs_as_model_exchange(component, md) -> bool:
    """Whether a component runs its FMU's Model Exchange interface: when it asks to
    (`interface` "ModelExchange"), or when the FMU has no co-simulation interface."""
    if component.interface is not None:
        return component.interface == "ModelExchange"
    return md.coSimulation is None and md.modelExchange is not None


def make_integrator(instance: ModelExchangeInstance, solver: Solver, time_s: float):
    """The solver of `solver.method` for the instance, started at `time_s`."""
    if solver.method == "cvode":
        from .cvode import CvodeIntegrator   # SUNDIALS through fmpy: only for CVODE
        return CvodeIntegrator(instance, solver, time_s)
    return FixedStepIntegrator(instance, solver, time_s)


class FixedStepIntegrator:
    """Explicit Euler or the classical Runge-Kutta method (rk4) at a fixed step (the
    solver's step_s, else the whole span asked for); a state event is found at the end of
    the sub-step in which an event indicator changed sign."""

    def __init__(self, instance: ModelExchangeInstance, solver: Solver, time_s: float):
        self.instance = instance
        self.method = solver.method
        self.step_s = solver.step_s
        size = len(instance.states)
        self.slopes = [(ctypes.c_double * size)() for _ in range(4)]
        self.trial = (ctypes.c_double * size)()
        self.indicators = (ctypes.c_double * len(instance.indicators))()
        self.restart(time_s)

    def restart(self, time_s: float) -> None:
        self.instance.read("EventIndicators", self.indicators)

    def advance(self, time_s: float, target_s: float) -> tuple[float, bool]:
        """Sub-steps from `time_s` towards `target_s`: (time reached, state event)."""
        instance = self.instance
        step = self.step_s or (target_s - time_s)
        count = max(1, math.ceil((target_s - time_s) / step - TIME_EPSILON))
        for k in range(count):
            start = time_s + k * step
            finish = target_s if k == count - 1 else time_s + (k + 1) * step
            self._sub_step(start, finish - start)
            if self._crossed():
                return finish, True
            if k < count - 1:
                status, enter, terminate = instance.binding.completed_step()
                instance._checked("CompletedIntegratorStep", status, finish)
                if terminate:
                    raise StopAsked(instance.name, finish,
                                    f"{instance.fmi}CompletedIntegratorStep")
                if enter:
                    return finish, False
        return target_s, False

    def _sub_step(self, time_s: float, h: float) -> None:
        """One Euler or RK4 step of size h from time_s; the FMU left at its end."""
        instance, states, trial = self.instance, self.instance.states, self.trial
        k1, k2, k3, k4 = self.slopes
        instance.derivatives(time_s, states, k1)
        if self.method == "euler":
            for i in range(len(states)):
                states[i] += h * k1[i]
        else:
            for slope, (weight, into) in zip((k1, k2, k3), ((0.5, k2), (0.5, k3), (1.0, k4))):
                for i in range(len(states)):
                    trial[i] = states[i] + weight * h * slope[i]
                instance.derivatives(time_s + weight * h, trial, into)
            for i in range(len(states)):
                states[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        instance.set_time(time_s + h)
        instance.set_states(states)

    def _crossed(self) -> bool:
        """Whether an event indicator changed sign (or reached zero) in the last sub-step."""
        before = list(self.indicators)
        self.instance.read("EventIndicators", self.indicators)
        return any((old > 0) != (new > 0) for old, new in zip(before, self.indicators))
