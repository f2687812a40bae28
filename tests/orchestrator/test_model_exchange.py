"""The Model Exchange component's event loop with a stub FMU (no binary): what no Reference
FMU does, an FMU that asks for a time event at the very time it is at, again and again, is
refused instead of looping for ever; the solver settings and the --solver grammar."""
import ctypes

import pytest

from orchestrator.core.errors import ParameterError, SimulationError
from orchestrator.core.fmu import NO_WATCHDOG
from orchestrator.core.me_binding import EventUpdate, Me2
from orchestrator.core.model_exchange import MAX_EVENTS_AT_ONE_TIME, ModelExchangeInstance
from orchestrator.core.solver_options import parse_solver
from orchestrator.core.system import Solver


class ZenoBinding:
    """An FMU whose every event update asks for the next time event now."""

    def __init__(self):
        self.updates = 0

    def update_discrete_states(self):
        self.updates += 1
        return EventUpdate(0, False, False, False, False, 0.0)

    @staticmethod
    def enter_event_mode():
        return 0

    @staticmethod
    def enter_continuous_time_mode():
        return 0

    @staticmethod
    def set_time(_time_s):
        return 0

    @staticmethod
    def completed_step():
        return 0, False, False


class StillIntegrator:
    @staticmethod
    def advance(time_s, target_s):
        return target_s, False

    @staticmethod
    def restart(_time_s):
        return None


def zeno_instance() -> ModelExchangeInstance:
    instance = ModelExchangeInstance.__new__(ModelExchangeInstance)   # no FMU file
    instance.name, instance.label, instance.messages = "zeno", "zeno.fmu", []
    instance.standard, instance.binding = Me2, ZenoBinding()
    instance.integrator, instance._marker = StillIntegrator(), NO_WATCHDOG
    instance.states = (ctypes.c_double * 0)()
    instance.next_event_time, instance.time, instance.worst_status = 0.0, 0.0, 0
    return instance


def test_an_fmu_that_always_asks_for_an_event_now_is_refused():
    instance = zeno_instance()
    with pytest.raises(SimulationError, match="more than 1000 events at one time"):
        instance.integrate(0.0, 1.0)
    assert instance.binding.updates == MAX_EVENTS_AT_ONE_TIME   # each one handled, then no more


@pytest.mark.parametrize("text,component,solver", [
    ("cvode", None, Solver()),
    ("plant=rk4,step=0.001", "plant", Solver("rk4", step_s=0.001)),
    ("euler, step=0.01", None, Solver("euler", step_s=0.01)),
    ("a.b=cvode,rtol=1e-8,atol=1e-12", "a.b",
     Solver("cvode", relative_tolerance=1e-8, absolute_tolerance=1e-12))])
def test_solver_texts_are_read(text, component, solver):
    assert parse_solver(text) == (component, solver)


@pytest.mark.parametrize("text,problem", [("heun", "unknown solver"),
                                          ("rk4,step=0", "> 0"), ("rk4,step=x", "number"),
                                          ("cvode,order=2", "unknown solver setting")])
def test_bad_solver_texts_are_refused_naming_them(text, problem):
    with pytest.raises(ParameterError, match=problem) as refused:
        parse_solver(text)
    assert refused.value.element == text
