"""No hangs: step and wall-clock budgets and divergence detection of every simulation entry point.

Each diverging or stalling run must end with a :class:`SimulationDivergedError` naming the time
and the offending signal; the times are checked against closed-form solutions.
"""

from __future__ import annotations

import inspect
import math

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from adaptctl.analysis.errors import SimulationDivergedError
from adaptctl.analysis.simulation import FixedStepRK4, simulate
from adaptctl.analysis.simulation.budget import DEFAULT_MAX_STEPS, budgeted_solver


def unstable(a: float = 1.0) -> control.StateSpace:
    """dq/dt = a q: q(t) = q0 e^{a t}."""
    return control.ss([[a]], [[1.0]], [[1.0]], [[0.0]], states="q", outputs="y",
                      name="unstable")


def blow_up() -> control.NonlinearIOSystem:
    """dq/dt = q^2, q(0) = 1: q(t) = 1 / (1 - t), infinite at t = 1."""
    return control.nlsys(lambda t, x, u, p: x**2, lambda t, x, u, p: x, states=["q"],
                         inputs=1, outputs=["y"], name="blow-up")


def stiff() -> control.StateSpace:
    """dq/dt = -1e6 q + u: RK45 needs some 10^6 steps per second of simulated time."""
    return control.ss([[-1e6]], [[1e6]], [[1.0]], [[0.0]], states="q", name="stiff")


def test_simulate_has_a_default_step_budget():
    params = inspect.signature(simulate).parameters
    assert params["max_steps"].default == DEFAULT_MAX_STEPS > 0
    assert params["timeout"].default is None and params["divergence_bound"].default is None


@pytest.mark.parametrize("engine", ["compiled", "python-control"])
def test_step_budget_stops_a_stalling_run(engine):
    T = np.linspace(0.0, 10.0, 11)
    with pytest.raises(SimulationDivergedError, match="step budget of 500 solver steps") as info:
        simulate(stiff(), T, np.cos(T), 0.0, max_steps=500, engine=engine)
    err = info.value
    assert err.signal == "q" and 0.0 < err.time < 10.0
    assert f"at t = {err.time:g}" in str(err)


def test_wall_clock_budget_stops_a_stalling_run():
    T = np.linspace(0.0, 10.0, 11)
    with pytest.raises(SimulationDivergedError, match=r"wall-clock budget of 0.2 s") as info:
        simulate(stiff(), T, 1.0, 0.0, max_steps=None, timeout=0.2)
    assert info.value.signal == "q" and info.value.time < 10.0


@pytest.mark.parametrize("method", ["RK45", "Radau", "LSODA"])
def test_divergence_bound_time_matches_the_closed_form(method):
    T = np.linspace(0.0, 10.0, 101)
    with pytest.raises(SimulationDivergedError, match="state q left the divergence bound 100"
                       ) as info:
        simulate(unstable(), T, 0.0, 1.0, divergence_bound=100.0, method=method, rtol=1e-9,
                 atol=1e-12)
    assert info.value.signal == "q"
    assert info.value.time == pytest.approx(math.log(100.0), rel=1e-4)


def test_blow_up_names_the_state_and_the_time():
    # RK45's step underflows just before the finite escape time t = 1
    T = np.linspace(0.0, 2.0, 21)
    with pytest.raises(SimulationDivergedError, match="largest state q") as info:
        simulate(blow_up(), T, 0.0, 1.0)
    assert info.value.signal == "q" and info.value.time == pytest.approx(1.0, abs=1e-3)
    # the fixed-step solver reaches NaN/inf shortly after t = 1
    with pytest.raises(SimulationDivergedError, match="NaN/inf") as info:
        simulate(blow_up(), T, 0.0, 1.0, step=0.01)
    assert info.value.signal == "q" and 0.9 < info.value.time < 1.2


def test_ignore_errors_after_a_failure_on_the_first_step():
    # the defect: an AttributeError ('list' object has no attribute 'shape')
    resp = simulate(blow_up(), np.linspace(0.0, 2.0, 5), 0.0, 1e200, ignore_errors=True)
    assert not resp.success and "largest state q = 1e+200" in resp.message
    assert resp.time.size == resp.outputs.shape[-1] <= 1


def test_ignore_errors_returns_the_run_up_to_the_bound():
    T = np.linspace(0.0, 10.0, 101)
    resp = simulate(unstable(), T, 0.0, 1.0, divergence_bound=100.0, ignore_errors=True)
    assert not resp.success and "divergence bound 100" in resp.message
    assert resp.time[-1] <= math.log(100.0) and np.all(resp.outputs <= 100.0)


def test_discrete_time_bound_and_budget():
    doubling = control.ss([[2.0]], [[1.0]], [[1.0]], [[0.0]], dt=1.0, states="q", name="dbl")
    T = np.arange(0.0, 20.0)
    with pytest.raises(SimulationDivergedError, match="state q = 128 left the divergence "
                       "bound 100 at t = 7") as info:
        simulate(doubling, T, 0.0, 1.0, divergence_bound=100.0)   # q[k] = 2^k
    assert (info.value.time, info.value.signal) == (7.0, "q")
    with pytest.raises(ValueError, match="20 samples, more than max_steps=10"):
        simulate(doubling, T, 0.0, 1.0, max_steps=10)
    overflow = control.ss([[1e300]], [[1.0]], [[1.0]], [[0.0]], dt=1.0, states="q", name="big")
    with pytest.raises(SimulationDivergedError, match="state q became NaN/inf at t = 1"):
        simulate(overflow, T, 0.0, 1e10)


def test_outputs_are_checked_against_the_bound():
    gain = control.ss([[-1.0]], [[1.0]], [[1e3]], [[0.0]], states="q", outputs="y", name="g")
    with pytest.raises(SimulationDivergedError, match="output y = .* exceeds the bound 10") \
            as info:
        simulate(gain, np.linspace(0.0, 1.0, 11), 1.0, 0.0, divergence_bound=10.0)
    assert info.value.signal == "y"


def test_budgeted_solver_wraps_any_ode_solver():
    solver, verdict = budgeted_solver(FixedStepRK4, max_steps=10)
    sol = solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0], method=solver, step=0.01)
    assert not sol.success and verdict.reason == "steps"
    assert verdict.time == pytest.approx(0.1)          # ten steps of 0.01
    solver, verdict = budgeted_solver("RK45")
    sol = solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0], method=solver, rtol=1e-10,
                    atol=1e-12)
    assert sol.success and verdict.reason is None
    assert sol.y[0, -1] == pytest.approx(math.exp(-1.0), rel=1e-8)
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="max_steps"):
            budgeted_solver("RK45", max_steps=bad)
    with pytest.raises(ValueError, match="timeout"):
        budgeted_solver("RK45", timeout=float("nan"))
    with pytest.raises(ValueError, match="method"):
        budgeted_solver("Euler")


def test_simulate_loop_inherits_the_budget_and_detection():
    from adaptctl.mrac import simulate_loop

    T = np.linspace(0.0, 2.0, 21)
    with pytest.raises(SimulationDivergedError, match="largest state q") as info:
        simulate_loop(blow_up(), T, np.zeros((1, 21)), w=np.zeros((0, 21)), X0=[1.0])
    assert info.value.signal == "q"
    # simulate_loop's budget defaults to simulate's and is forwarded to it
    assert simulate_loop.__kwdefaults__["max_steps"] == simulate.__kwdefaults__["max_steps"]
    with pytest.raises(SimulationDivergedError, match="step budget of 50"):
        simulate_loop(stiff(), T, np.ones((1, 21)), w=np.zeros((0, 21)), X0=[0.0],
                      max_steps=50)


@pytest.mark.slow
def test_robot_simulation_inherits_the_budget(monkeypatch):
    # slow only because the robot's symbolic model is built first (about 10 s)
    from adaptctl.scenarios import robot_add

    monkeypatch.setitem(simulate.__kwdefaults__, "max_steps", 5)
    with pytest.raises(SimulationDivergedError, match="step budget of 5 solver steps") as info:
        robot_add.simulate(t_final=0.2, design="plain")
    assert info.value.signal is not None and info.value.time < 0.2
