"""Linear rotordynamics on floating ring bearings: damped modes of the rotor + rings with the
four films linearized at the static equilibrium (inner and outer film in series through the ring).

At each speed: the full model's static equilibrium (rotor on the rings, rings at their torque
balance), then the 8 coefficients of each film by perturbation (``FilmSolver.stiffness_damping``,
steady film with squeeze) assembled as Kt = K + Σ Eᵀ K_f E, Ct = D + Ω G + Σ Eᵀ C_f E, and the
eigenvalues λ of M ü + Ct u̇ + Kt u = 0 (Lund 1974). Frequency = Im λ / 2π, log decrement
= −2π Re λ / Im λ (negative: unstable, e.g. oil whirl), whirl direction from the journal orbit.
The housing is taken rigid here (the bearings' own modes are what this analysis is for).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from backend.spec.design import Design
from worker.engine.full.films import FilmSet
from worker.engine.full.model import FullModel
from worker.engine.full.runup import static_equilibrium


def _linear_matrices(model: FullModel, films: FilmSet, y_eq: np.ndarray, om: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    n_d = model.n_d
    u = y_eq[:n_d]
    Kt = model.K.copy()
    Ct = model.D + om * model.G
    for k in range(2):
        omr = float(y_eq[2 * n_d + k])
        for f, E, (oi, oo) in ((2 * k, model.E_inner[k], (om, omr)),
                               (2 * k + 1, model.E_outer[k], (omr, 0.0))):
            e = E @ u
            kc = films.solvers[f].stiffness_damping(e[0], e[1], oi, oo, films.mu[f])
            Kt = Kt + E.T @ kc.K @ E
            Ct = Ct + E.T @ kc.C @ E
    return Kt, Ct


def film_supported_modes(design: Design, speeds_rpm: Sequence[float], n_modes: int = 8
                         ) -> list[list[dict]]:
    """Per speed (rpm > 0), the ``n_modes`` lowest damped modes: ``frequency_Hz``, ``whirl``
    ("forward"/"backward", at the compressor-side journal), ``log_dec``, and ``body`` ("rotor"
    or "ring": where most of the mode's kinetic energy is)."""
    spec = design.model_dump()
    spec["housing"] = {**(spec.get("housing") or {}), "model": "rigid"}
    spec["analysis"]["fidelity"] = "full"
    model = FullModel.build(Design.model_validate(spec))
    films = FilmSet(model)
    n_d, n_r = model.n_d, model.n_r
    out = []
    for rpm in speeds_rpm:
        if rpm <= 0:
            raise ValueError(f"speeds_rpm: {rpm} — film coefficients need a turning rotor (> 0)")
        om = rpm * math.pi / 30.0
        st = static_equilibrium(model, films, rpm)
        Kt, Ct = _linear_matrices(model, films, st.y, om)
        minv = 1.0 / model.mass
        A = np.zeros((2 * n_d, 2 * n_d))
        A[:n_d, n_d:] = np.eye(n_d)
        A[n_d:, :n_d] = -minv[:, None] * Kt
        A[n_d:, n_d:] = -minv[:, None] * Ct
        lam, vec = np.linalg.eig(A)
        keep = lam.imag > 1e-6 * om
        lam, vec = lam[keep], vec[:n_d, keep]
        order = np.argsort(lam.imag)[:n_modes]
        modes = []
        for j in order:
            shape = vec[:, j]
            xy = model.rotor.journal_rows[0:2] @ shape[:n_r]
            fwd, bwd = abs(xy[0] + 1j * xy[1]), abs(xy[0] - 1j * xy[1])
            ke = model.mass * np.abs(shape) ** 2
            ring = float(ke[n_r + model.n_h:].sum())
            modes.append({"frequency_Hz": float(lam[j].imag / (2 * math.pi)),
                          "whirl": "forward" if fwd >= bwd else "backward",
                          "log_dec": float(-2 * math.pi * lam[j].real / lam[j].imag),
                          "body": "ring" if ring > 0.5 * float(ke.sum()) else "rotor"})
        out.append(modes)
    return out
