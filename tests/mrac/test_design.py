"""adaptctl.mrac.design_mrac: designs from a nominal model only, checked against true plants."""

import control
import numpy as np
import pytest

from adaptctl.analysis.errors import AdaptctlError, NonMinimumPhaseError
from adaptctl.blocks import deadzone
from adaptctl.mrac import (
    DesignAssumptionError,
    choose_output_order,
    design_mrac,
    ldu_parameters,
    simulate_loop,
)
from adaptctl.mrac.design import NONLINEARITIES
from adaptctl.plants import aircraft_lateral, perturbed_plant

A2 = np.array([[-1.0, 0.3], [0.2, -2.0]])
B2 = np.array([[1.0, 0.4], [0.2, 1.5]])


def small_plant(dt=None):
    P = control.ss(A2, B2, np.eye(2), np.zeros((2, 2)), states=["x1", "x2"],
                   outputs=["y1", "y2"], inputs=["u1", "u2"], name="small")
    return control.c2d(P, dt) if dt else P


def _same_design(a, b):
    assert a.summary() == b.summary()
    np.testing.assert_array_equal(a.controller.x0, b.controller.x0)


def test_two_designs_from_one_nominal_do_not_depend_on_the_true_plant():
    nominal = aircraft_lateral(outputs=("phi", "psi"))
    d1 = design_mrac(nominal, nonlinearity="deadzone", output_order="auto", signal_scale=0.08)
    d2 = design_mrac(nominal, nonlinearity="deadzone", output_order="auto", signal_scale=0.08)
    _same_design(d1, d2)
    t1 = perturbed_plant(nominal, 0.2, seed=1, fixed_states=("phi", "psi"))
    t2 = perturbed_plant(nominal, 0.3, seed=7, fixed_states=("phi", "psi"))
    loops = [d.closed_loop(t) for d, t in ((d1, t1), (d2, t2))]
    _same_design(d1, d2)                          # building loops changes nothing
    # the loops differ exactly in the plant: same controller state, different true dynamics
    x0 = [lp.syslist[1].x0 for lp in loops]
    np.testing.assert_array_equal(x0[0], x0[1])
    assert not np.allclose(loops[0].syslist[0].A, loops[1].syslist[0].A)
    # the design's initial estimates are the nominal model's matching parameters
    nom = ldu_parameters(d1.nominal, d1.interactor)
    np.testing.assert_allclose(d1.initial["matching"].K1, nom.K1)
    truth = d1.true_parameters(t1, np.tile([1.0, 0.0, 1.0, 0.0], (2, 1)))
    assert not np.allclose(truth.K1, nom.K1)


def test_output_order_auto_takes_the_largest_smallest_d():
    nominal = aircraft_lateral(outputs=("phi", "psi"))
    order, scores = choose_output_order(nominal, a=0.5)
    assert order == (1, 0) and scores[("psi", "phi")] > 3 * scores[("phi", "psi")]
    des = design_mrac(nominal, output_order="auto")
    assert des.output_names == ("psi", "phi") and des.order_scores
    plain = design_mrac(nominal)
    assert plain.output_names == ("phi", "psi")
    d = np.abs(ldu_parameters(plain.nominal, plain.interactor).d)
    assert d.min() < 0.05                         # [phi, psi]: d*_1 = 0.041, rudder blind
    explicit = design_mrac(nominal, output_order=[1, 0])
    assert explicit.output_names == ("psi", "phi")


def test_closed_loop_refuses_plants_that_violate_the_assumptions():
    nominal = aircraft_lateral(outputs=("psi", "phi"))
    des = design_mrac(nominal, nonlinearity="deadzone")
    C = np.asarray(nominal.C).copy()
    C[0, 2] = 1.0                                 # psi row sees r: relative degree 1
    other_degree = control.ss(nominal.A, nominal.B, C, nominal.D)
    with pytest.raises(DesignAssumptionError, match="interactor degrees"):
        des.closed_loop(other_degree)
    B = np.asarray(nominal.B).copy()
    B[:, 0] *= -1                                 # rudder reversed: sign of d*_1 flips
    flipped = control.ss(nominal.A, B, nominal.C, nominal.D)
    with pytest.raises(DesignAssumptionError, match="signs of d"):
        des.closed_loop(flipped)
    with pytest.raises(NonMinimumPhaseError, match="not minimum phase"):
        des.closed_loop(aircraft_lateral(outputs=("p", "r")))
    with pytest.raises(DesignAssumptionError, match="dt"):
        des.closed_loop(aircraft_lateral(outputs=("psi", "phi"), dt=0.5))
    with pytest.raises(DesignAssumptionError, match="states, inputs, outputs"):
        des.closed_loop(small_plant())
    with pytest.raises(DesignAssumptionError, match="nonlinearity block"):
        des.closed_loop(nominal, deadzone(1.0, 1.0, 0.1, -0.1))
    assert issubclass(DesignAssumptionError, AdaptctlError)


@pytest.mark.parametrize("dt", [None, 0.5], ids=["continuous", "discrete"])
def test_every_method_nonlinearity_and_time_domain_builds(dt):
    nominal = aircraft_lateral(outputs=("psi", "phi"), dt=dt)
    for method in ("ldu", "sdu"):
        for kind in (None, *NONLINEARITIES):
            des = design_mrac(nominal, method=method, nonlinearity=kind, signal_scale=0.08)
            p = NONLINEARITIES[kind][0] if kind else 0
            assert des.controller.law.s.p == p
            assert (des.inverse is None) == (kind is None)
            if dt and method == "sdu":            # admissible discrete gains, row by row
                bound = np.asarray(des.gains["sdu_gammas"]) ** 2
                for g, b in zip(des.gains["Gamma"], bound, strict=True):
                    assert np.max(g) * b < 2
            elif dt:    # LDU least squares: normalised steps d0_i / w^G_i, gamma_i / w_chi_i
                law = des.controller.law
                assert law.normalisation.per_row and des.gains["adaptation"] == "least_squares"
                assert np.all(law.normalisation.zeta == 0)     # the G_i metric replaces them
                np.testing.assert_allclose(des.bounds["d0"] / law.ls.weight, des.gains["step"],
                                           rtol=1e-12)
                np.testing.assert_allclose(des.gains["d"] / law.normalisation.chi,
                                           des.gains["step"])
                assert des.gains["step"] < 2
                # G_i(0) = diag(Gamma_i): at t = 0 the metric is the gradient law's
                G0 = des.controller.x0[law.plan.est_layout["G"]]
                np.testing.assert_array_equal(G0, np.concatenate(
                    [np.diag(g).ravel() for g in des.gains["Gamma"]]))
                grad = design_mrac(nominal, method=method, nonlinearity=kind,
                                   signal_scale=0.08, gains={"adaptation": "gradient"})
                nz = grad.controller.law.normalisation
                g = np.concatenate(grad.gains["Gamma"])
                steps = grad.bounds["d0"][grad.controller.law.plan.row_of] * g / nz.zeta
                np.testing.assert_allclose(steps, grad.gains["step"], rtol=1e-12)
                assert grad.controller.law.ls is None
    fixed = design_mrac(nominal, nonlinearity="deadzone", adaptive=False,
                        nominal_inverse=[1.0, 0.05, 1.0, -0.05])
    assert fixed.controller.nstates == 0 and fixed.inverse.name == "nominal_inverse"
    assert design_mrac(nominal, nonlinearity="deadzone", adaptive=False).inverse is None


def test_default_bounds_contain_the_nominal_estimates_and_gains_scale_with_units():
    nominal = aircraft_lateral(outputs=("psi", "phi"))
    des = design_mrac(nominal, nonlinearity="deadzone", signal_scale=0.08)
    lo, hi = des.bounds["theta"]
    x0 = des.controller.x0[:lo.size]
    assert np.all(lo <= x0) and np.all(x0 <= hi)
    dlo, dhi = des.bounds["d"]
    assert np.all(np.sign(dlo) == des.signs) and np.all(np.sign(dhi) == des.signs)
    # doubling the signal scale divides the gains on x and r by about four (m^2 ~ 1 here),
    # those on the branch indicators of the inverse (unitless) by about one
    big = design_mrac(nominal, nonlinearity="deadzone", signal_scale=0.16)
    k = nominal.nstates + 2
    for g, gb in zip(des.gains["Gamma"], big.gains["Gamma"], strict=True):
        ratio = g / gb
        assert np.all((ratio[-k:] > 3.0) & (ratio[-k:] < 4.0))
        assert 0.7 < ratio[1] < 1.0 and 0.7 < ratio[3] < 1.0


def _small_run(dt, t_final):
    nominal = small_plant(dt)
    true = perturbed_plant(small_plant(), 0.2, seed=1)
    true = control.c2d(true, dt) if dt else true
    tp = np.arange(0, t_final + 1e-9, dt or 0.02)
    r = np.vstack([np.sin(0.5 * tp) + 0.5 * np.sin(1.3 * tp), np.sin(0.7 * tp + 1)])
    r *= (1 - np.exp(-tp / 2)) ** 2
    nl = deadzone([0.8, 1.2], [1.2, 0.9], [0.15, 0.25], [-0.25, -0.1], dt=dt or 0)
    rms = {}
    for name, kw in (("adaptive_inverse", dict(nonlinearity="deadzone")), ("no_inverse", {})):
        des = design_mrac(nominal, **kw)
        gain = 1.0 / float(np.real(des.reference_model(1.0 if dt else 0.0)[0, 0]))
        resp = simulate_loop(des.closed_loop(true, nl), tp, gain * r,
                             step=None if dt else 0.02)
        e = resp.outputs[[resp.output_labels.index(f"e[{i}]") for i in range(2)]]
        rms[name] = float(np.sqrt(np.mean(np.sum(e[:, int(0.75 * tp.size):] ** 2, axis=0))))
    return rms


def test_defaults_work_on_a_plant_that_is_not_the_aircraft_discrete():
    rms = _small_run(0.1, 40.0)
    assert rms["no_inverse"] > 2.5 * rms["adaptive_inverse"], rms


@pytest.mark.slow
def test_defaults_work_on_a_plant_that_is_not_the_aircraft_continuous():
    rms = _small_run(None, 40.0)
    assert rms["no_inverse"] > 2.5 * rms["adaptive_inverse"], rms


def test_bad_options_are_named():
    nominal = aircraft_lateral(outputs=("psi", "phi"))
    for kw, msg in ((dict(method="qr"), "method must be one of"),
                    (dict(nonlinearity="friction"), "nonlinearity must be one of"),
                    (dict(output_order="best"), "output_order must be"),
                    (dict(output_order=[0, 0]), "permutation"),
                    (dict(gains={"speed": 1}), "unknown gains keys"),
                    (dict(bounds={"size": 1}), "unknown bounds keys"),
                    (dict(signal_scale=-1.0), "signal_scale must be finite and positive"),
                    (dict(a=0.0), "a must be finite and positive"),
                    (dict(gains={"theta_rate": -1.0}), "theta_rate"),
                    (dict(nonlinearity="backlash", nominal_inverse=[1.0, 0.1]), "shape")):
        with pytest.raises(AdaptctlError, match=msg):
            design_mrac(nominal, **kw)
    with pytest.raises(NonMinimumPhaseError):
        design_mrac(aircraft_lateral(outputs=("p", "r")))


def test_hysteresis_box_holds_only_admissible_hysteresis():
    """Every point of the default inverse box has inner slope below outer slope (m_t < m),
    and it contains asymmetric true actuators with slopes != 1."""
    from adaptctl.blocks import Hysteresis

    des = design_mrac(small_plant(), nonlinearity="hysteresis", signal_scale=0.5)
    lo, hi = des.bounds["inverse"]
    assert np.all(hi[:, 3] <= lo[:, 0])                 # max m_t <= min m
    for truth in (Hysteresis(0.9, 0.3, 0.05, -0.035), Hysteresis(1.15, 0.25, 0.04, -0.05)):
        assert np.all(lo <= truth.theta) and np.all(truth.theta <= hi)
    # the nominal estimates lie in the box, and a nominal inner slope above m_0/2 widens it
    assert np.all(lo <= des.initial["inverse"]) and np.all(des.initial["inverse"] <= hi)
    wide = design_mrac(small_plant(), nonlinearity="hysteresis",
                       nominal_inverse=[1.0, 0.0, 0.0, 0.7])
    assert np.all(wide.bounds["inverse"][1][:, 3] == 0.7)


@pytest.mark.parametrize("dt", [None, 0.1])
def test_default_d_and_L_gains_admit_threefold_variation(dt):
    """Discrete time needs gamma_d, gamma_L < 2: the defaults leave room for 3x either way."""
    des = design_mrac(small_plant(dt), nonlinearity="deadzone")
    g_d, g_L = float(des.gains["d"][0]), des.gains["L"]
    assert (g_d, g_L) == ((0.6, 0.6) if dt else (1.0, 1.0))
    for f in (1 / 3, 3.0):
        design_mrac(small_plant(dt), nonlinearity="deadzone", gains={"d": f * g_d, "L": f * g_L})
