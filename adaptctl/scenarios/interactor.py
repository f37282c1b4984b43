"""Scenario ``interactor``: interactor matrices, K_p and its LDU/SDU, with numerical checks.

Cases: the 747 lateral plant (``y = [phi, psi]``) in continuous time and zero-order-hold
discretised, and Wolovich-Falb's non-diagonal example
``G = [[1/(s+1), 1/(s+2)], [1/(s+3), 1/(s+4)]]`` with two shifts ``a``.  Every case reports the
matrices and independent checks: ``||L D U - K_p||``, ``||S D_s U_s - K_p||``, the distance of
``xi_m(D) G(D)`` from ``K_p`` at large ``|D|``, and ``||W_m - xi_m^-1||`` at test points.
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np

from adaptctl.analysis import as_square_strictly_proper, interactor, relative_degrees
from adaptctl.mrac import kp_conditioning, ldu, sdu
from adaptctl.plants import aircraft_lateral
from adaptctl.scenarios import Scenario, ScenarioResult


def interactor_report(plant, a=None) -> dict:
    """Everything ``adaptctl interactor`` prints, as a JSON-serialisable dict."""
    xi = interactor(plant, a=a)
    out = {"relative_degrees": relative_degrees(plant), **xi.to_dict()}
    try:
        L, D, U = ldu(xi.Kp)
        S, Ds, Us = sdu(xi.Kp)
        cond = kp_conditioning(xi.Kp)
    except ValueError as exc:  # zero leading minor: no LDU/SDU, say why
        out["ldu"] = out["sdu"] = None
        out["decomposition_error"] = str(exc)
        return out
    out["ldu"] = {"L": L.tolist(), "D": np.diag(D).tolist(), "U": U.tolist()}
    out["sdu"] = {"S": S.tolist(), "Ds": np.diag(Ds).tolist(), "Us": Us.tolist()}
    out["leading_minors"] = cond.minors.tolist()
    out["cond_S"] = cond.cond_S
    return out


def nondiagonal_example() -> control.StateSpace:
    """``G = [[1/(s+1), 1/(s+2)], [1/(s+3), 1/(s+4)]]`` as a minimal state-space model."""
    tf = control.tf([[[1], [1]], [[1], [1]]], [[[1, 1], [1, 2]], [[1, 3], [1, 4]]])
    return as_square_strictly_proper(tf)


def _cases() -> dict[str, tuple[control.StateSpace, float | None]]:
    return {
        "aircraft": (aircraft_lateral(), None),
        "aircraft_discrete_dt0.05": (aircraft_lateral(dt=0.05), None),
        "nondiagonal_a1": (nondiagonal_example(), 1.0),
        "nondiagonal_a2": (nondiagonal_example(), 2.0),
    }


def _value(sys: control.StateSpace, s: complex) -> np.ndarray:
    return np.asarray(sys.C) @ np.linalg.solve(s * np.eye(sys.nstates) - sys.A, sys.B)


def _limit_errors(plant, xi, radii) -> np.ndarray:
    direction = np.exp(0.3j)
    return np.array([
        np.linalg.norm(xi(r * direction) @ _value(plant, r * direction) - xi.Kp, 2) for r in radii
    ])


def _radii(plant) -> np.ndarray:
    rho = 1.0 + float(np.abs(np.linalg.eigvals(plant.A)).max())
    return rho * np.logspace(0.5, 4, 40)


def run(**_options) -> ScenarioResult:
    """Compute interactors and checks for all cases."""
    cases = {}
    curves = {}
    for name, (plant, a) in _cases().items():
        xi = interactor(plant, a=a)
        report = interactor_report(plant, a=a)
        L, D, U = ldu(xi.Kp)
        S, Ds, Us = sdu(xi.Kp)
        radii = _radii(plant)
        errors = _limit_errors(plant, xi, radii)
        Wm = xi.reference_model()
        points = [np.exp(0.2j), np.exp(1.1j)] if xi.is_discrete else [0.2j, 1 + 1j, 3j]
        wm_err = max(np.abs(_value(Wm, p) - np.linalg.inv(xi(p))).max() for p in points)
        report["checks"] = {
            "ldu_residual": float(np.abs(L @ D @ U - xi.Kp).max()),
            "sdu_residual": float(np.abs(S @ Ds @ Us - xi.Kp).max()),
            "S_min_eig": float(np.linalg.eigvalsh(S).min()),
            "limit_error_at_max_radius": float(errors[-1]),
            "max_radius": float(radii[-1]),
            "reference_model_error": float(wm_err),
            "reference_model_order": int(Wm.nstates),
        }
        cases[name] = report
        curves[name] = (radii, errors)
    metrics = {"scenario": "interactor", "cases": cases}

    lines = []
    for name, rep in cases.items():
        c = rep["checks"]
        lines.append(
            f"{name}: degrees {rep['degrees']}, diagonal {rep['is_diagonal']}, "
            f"K_p = {np.round(rep['Kp'], 5).tolist()}, |LDU-K_p| = {c['ldu_residual']:.1e}, "
            f"|SDU-K_p| = {c['sdu_residual']:.1e}, |xi G - K_p| at |D|={c['max_radius']:.3g}: "
            f"{c['limit_error_at_max_radius']:.1e}"
        )

    def plot(outdir: Path) -> list[Path]:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for name, (radii, errors) in curves.items():
            ax.loglog(radii, errors, label=name)
        ax.set_xlabel("|D|  (D = |D| e^{0.3j})")
        ax.set_ylabel(r"$\|\xi_m(D)G(D) - K_p\|_2$")
        ax.set_title("Interactor: xi_m(D) G(D) -> K_p (Tao & Burkholder eq. (17))")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        path = Path(outdir) / "interactor_limit.png"
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return [path]

    return ScenarioResult(metrics=metrics, summary="\n".join(lines), plot=plot)


SCENARIO = Scenario(
    name="interactor",
    summary="interactor matrix, K_p and its LDU/SDU for the 747 and a non-diagonal example",
    run=run,
    papers="Tao & Burkholder (2011): modified left interactor eqs. (16)-(17), "
    "LDU eq. (24), SDU eqs. (26)-(27)",
    order=0,
)
