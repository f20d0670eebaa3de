"""Rotor modal reduction (journal static modes + journal-fixed modes) vs the full model."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from worker.engine.linear import RPM, SystemAtSpeed, damped_modes
from worker.engine.rotor.assembly import assemble, unbalance_force, unbalance_vectors
from worker.engine.rotor.reduction import reduce_rotor
from worker.engine.rotor.spec import rotor_model_from_spec

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "rotor_only.json"


@pytest.fixture(scope="module")
def model():  # type: ignore[no-untyped-def]
    return rotor_model_from_spec(json.loads(EXAMPLE.read_text())["rotor"])


@pytest.mark.parametrize("rpm", [0.0, 150_000.0])
def test_reduced_modes_match_full(model, rpm: float) -> None:  # type: ignore[no-untyped-def]
    """Craig & Bampton (1968) with the journals as interface: with the linear supports put back
    through the journal rows, damped modes below f_cut / 2 match the unreduced model within
    0.5 % in frequency and 2 % in log decrement (reference: the full FE model)."""
    f_cut = 25e3
    red = reduce_rotor(model, f_cut_Hz=f_cut)
    Kj = np.zeros((red.journal_rows.shape[0],) * 2)
    Cj = np.zeros_like(Kj)
    for i, node in enumerate(red.journal_nodes):
        for s in model.supports:
            if s.node == node:
                K4, C4 = s.matrices(rpm * RPM)
                Kj[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] += K4[:2, :2]
                Cj[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] += C4[:2, :2]
    R = red.journal_rows
    Om = rpm * RPM
    mr = damped_modes(red.M, red.D + Om * red.G + R.T @ Cj @ R, red.K + R.T @ Kj @ R)
    mf = damped_modes(*SystemAtSpeed(model)(Om))
    fr = np.array([m.frequency_Hz for m in mr if m.frequency_Hz < f_cut / 2])
    ff = np.array([m.frequency_Hz for m in mf[: len(fr)]])
    assert len(fr) >= 6
    np.testing.assert_allclose(fr, ff, rtol=5e-3)
    np.testing.assert_allclose(
        [m.log_dec for m in mr[: len(fr)]], [m.log_dec for m in mf[: len(fr)]], rtol=2e-2, atol=1e-3
    )
    assert red.info["f_cut_Hz"] == f_cut and red.retained_max_Hz > f_cut / 2


def test_static_journal_response_exact(model) -> None:  # type: ignore[no-untyped-def]
    """Static modes at the journals make the static journal compliance exact: a load at a wheel
    with journals pinned by stiff springs gives the same journal reactions as the full model
    (Guyan/Craig-Bampton statics)."""
    red = reduce_rotor(model, f_cut_Hz=5e3)
    mats = assemble(model)
    k = 1e7
    R = red.journal_rows
    uc, us = unbalance_vectors(model)
    f_full = unbalance_force(uc, us, 0.3, 10_000.0)
    Kf = mats.K.copy()
    for j in red.journal_nodes:
        for c in (0, 1):
            Kf[4 * j + c, 4 * j + c] += k
    x_full = np.linalg.solve(Kf, f_full)
    x_red = np.linalg.solve(red.K + k * R.T @ R, red.unbalance_force(0.3, 10_000.0))
    jd = [4 * j + c for j in red.journal_nodes for c in (0, 1)]
    np.testing.assert_allclose(R @ x_red, x_full[jd], rtol=1e-8, atol=1e-18)


def test_rigid_body_and_weight(model) -> None:  # type: ignore[no-untyped-def]
    """Free rotor: four rigid-body modes at 0 Hz; the modal weight reproduces m g."""
    red = reduce_rotor(model)
    assert np.sum(red.frequencies_Hz == 0.0) == 4
    # a rigid translation y = 1 lies in the basis (journal static modes span the rigid body)
    ey = np.zeros(model.n_dof)
    ey[1::4] = 1.0
    eta = np.linalg.lstsq(red.Phi, ey, rcond=None)[0]
    np.testing.assert_allclose(red.Phi @ eta, ey, atol=1e-10)
    assert eta @ red.gravity_force(9.81) == pytest.approx(-model.total_mass() * 9.81, rel=1e-9)
