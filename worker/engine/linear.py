"""Linear rotor analyses: damped modes vs speed (Campbell), whirl direction, log decrement,
critical speeds where modes cross 1X.

State space of ``M q'' + (C + Omega G) q' + K q = 0`` solved as the generalized eigenproblem
``A z = lambda B z`` with ``A = [[0, I], [-K, -(C + Omega G)]]``, ``B = [[I, 0], [0, M]]``
(a singular M gives infinite eigenvalues, which are dropped). For a mode lambda = -s + i w:
damped natural frequency ``f = w / 2 pi``, log decrement ``delta = 2 pi s / w``.
Whirl direction from the orbit at each node: ``q = Re(Q e^{i w t})``; the orbit turns with the
spin (forward) when ``|Qx + i Qy| > |Qx - i Qy|`` (Friswell et al. 2010, section 3.5).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray
from scipy.optimize import brentq

from worker.engine.rotor.assembly import assemble, support_matrices
from worker.engine.rotor.model import RotorModel

FloatArray = NDArray[np.float64]

RPM = 2.0 * np.pi / 60.0  # rad/s per rpm


@dataclass(frozen=True)
class Mode:
    """One damped mode: frequency (Hz), log decrement, whirl ('forward'/'backward'),
    complex shape (n_dof) normalized to unit max translation, forward-whirl fraction in [0, 1]."""

    frequency_Hz: float
    log_dec: float
    whirl: str
    shape: NDArray[np.complex128]
    forward_fraction: float

    @property
    def damping_ratio(self) -> float:
        d = self.log_dec
        return float(d / np.sqrt(4 * np.pi**2 + d * d))


@dataclass(frozen=True)
class CampbellResult:
    """Modes per speed (ascending frequency) and 1X crossings."""

    speeds_rpm: FloatArray
    modes: list[list[Mode]]
    node_z: FloatArray
    critical_speeds: list[CriticalSpeed] = field(default_factory=list)

    def frequency_table(self) -> FloatArray:
        """(n_speeds, n_modes) frequencies in Hz (NaN padded)."""
        n = max((len(m) for m in self.modes), default=0)
        out = np.full((len(self.modes), n), np.nan)
        for i, ms in enumerate(self.modes):
            out[i, : len(ms)] = [m.frequency_Hz for m in ms]
        return out


@dataclass(frozen=True)
class CriticalSpeed:
    """A 1X crossing: speed (rpm) = frequency * 60, whirl of the crossing mode, its log dec."""

    speed_rpm: float
    whirl: str
    log_dec: float
    mode_index: int


class SystemAtSpeed:
    """Callable building (M, C, G, K) of a rotor with its supports at a spin speed."""

    def __init__(self, model: RotorModel, include_supports: bool = True) -> None:
        self.model = model
        self.mats = assemble(model)
        self.include_supports = include_supports

    def __call__(self, omega: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(M, C + Omega G, K) at omega (rad/s)."""
        m = self.mats
        if self.include_supports:
            Ks, Cs = support_matrices(self.model, omega)
        else:
            Ks = Cs = np.zeros_like(m.K)
        return m.M, Cs + omega * m.G, m.K + Ks


def _whirl(shape: NDArray[np.complex128]) -> tuple[str, float]:
    qx, qy = shape[0::4], shape[1::4]
    # x + iy = (Qx + iQy)/2 e^{iwt} + conj(Qx - iQy)/2 e^{-iwt}: forward and backward circles
    fwd = np.abs(qx + 1j * qy) ** 2
    bwd = np.abs(qx - 1j * qy) ** 2
    tot = float(np.sum(fwd + bwd))
    frac = float(np.sum(fwd) / tot) if tot > 0 else 0.5
    return ("forward" if frac >= 0.5 else "backward"), frac


def damped_modes(
    M: FloatArray, D: FloatArray, K: FloatArray, n_modes: int | None = None, f_min_Hz: float = 1e-3
) -> list[Mode]:
    """Underdamped modes (Im lambda > 0) of ``M q'' + D q' + K q = 0``, ascending frequency.

    Rigid-body and overdamped roots (|Im lambda| / 2 pi < f_min_Hz) are dropped.
    """
    n = M.shape[0]
    dm = np.diag(M).copy()
    if np.all(dm > 0):
        # Mass-diagonal scaling q = S p (S = diag(M)^-1/2) before a standard eigensolve: keeps
        # translations and rotations (and stiff supports) in a well-conditioned state matrix.
        s = 1.0 / np.sqrt(dm)
        Ms, Ds, Ks = (s[:, None] * X * s[None, :] for X in (M, D, K))
        MiK = np.linalg.solve(Ms, Ks)
        MiD = np.linalg.solve(Ms, Ds)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-MiK, -MiD]])
        lam, vec = sla.eig(A)
        vec = s[:, None] * vec[:n]
    else:
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -D]])
        B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
        lam, vec = sla.eig(A, B)
        vec = vec[:n]
    ok = np.isfinite(lam) & (lam.imag > 2 * np.pi * f_min_Hz)
    lam, vec = lam[ok], vec[:, ok]
    order = np.argsort(lam.imag)
    modes = []
    for j in order[: n_modes if n_modes else None]:
        w = lam[j].imag
        shp = vec[:, j]
        tr = np.concatenate([shp[0::4], shp[1::4]])
        k = int(np.argmax(np.abs(tr)))
        shp = shp / tr[k] if abs(tr[k]) > 0 else shp
        whirl, frac = _whirl(shp)
        modes.append(
            Mode(
                frequency_Hz=float(w / (2 * np.pi)),
                log_dec=float(-2 * np.pi * lam[j].real / w),
                whirl=whirl,
                shape=shp,
                forward_fraction=frac,
            )
        )
    return modes


def _modes_at(sys: SystemAtSpeed, rpm: float, n_modes: int) -> list[Mode]:
    """Modes at ``rpm``; at standstill the whirl labels come from the limit Omega -> 0+
    (modes at 1 rpm, matched by order), since isotropic pairs are degenerate at rest."""
    modes = damped_modes(*sys(rpm * RPM), n_modes=n_modes)
    if rpm == 0.0 and np.any(sys.mats.G):
        near = damped_modes(*sys(1.0 * RPM), n_modes=n_modes)
        if len(near) == len(modes):
            modes = [
                Mode(m.frequency_Hz, m.log_dec, n.whirl, m.shape, n.forward_fraction)
                for m, n in zip(modes, near, strict=True)
            ]
    return modes


def campbell(
    model: RotorModel,
    speeds_rpm: FloatArray | list[float],
    n_modes: int = 8,
    include_supports: bool = True,
    find_critical: bool = True,
) -> CampbellResult:
    """Damped modes at each speed and the 1X critical speeds within the speed range."""
    sys = SystemAtSpeed(model, include_supports)
    speeds = np.asarray(speeds_rpm, dtype=float)
    modes = [_modes_at(sys, s, n_modes) for s in speeds]
    crit = critical_speeds(sys, speeds, modes, n_modes) if find_critical else []
    return CampbellResult(speeds_rpm=speeds, modes=modes, node_z=model.node_z, critical_speeds=crit)


def critical_speeds(
    sys: SystemAtSpeed, speeds: FloatArray, modes: list[list[Mode]], n_modes: int
) -> list[CriticalSpeed]:
    """Speeds where the i-th lowest damped frequency equals the spin frequency (1X).

    The i-th lowest frequency is continuous in speed even where modes cross, so every 1X
    crossing is a sign change of ``f_i(N) - N/60`` on the speed grid, refined with brentq.
    """
    out: list[CriticalSpeed] = []
    if len(speeds) < 2:
        return out

    def g(rpm: float, i: int) -> float:
        ms = damped_modes(*sys(rpm * RPM), n_modes=i + 1)
        return ms[i].frequency_Hz - rpm / 60.0 if len(ms) > i else np.nan

    n = min(min(len(m) for m in modes), n_modes)
    for i in range(n):
        vals = np.array([m[i].frequency_Hz for m in modes]) - speeds / 60.0
        for a in range(len(speeds) - 1):
            if vals[a] == 0.0 or vals[a] * vals[a + 1] < 0.0:
                lo, hi = speeds[a], speeds[a + 1]
                rpm = lo if vals[a] == 0.0 else brentq(g, lo, hi, args=(i,), xtol=1e-6 * hi)
                m = damped_modes(*sys(rpm * RPM), n_modes=i + 1)[i]
                out.append(CriticalSpeed(float(rpm), m.whirl, m.log_dec, i))
    out.sort(key=lambda c: c.speed_rpm)
    return out


def undamped_synchronous_critical_speeds(
    model: RotorModel, n: int = 4, include_supports: bool = True
) -> FloatArray:
    """Undamped forward synchronous critical speeds (rpm) for speed-independent supports.

    Forward synchronous whirl ``q = Re(Q e^{i Omega t})`` gives ``K Q = Omega^2 (M - i G) Q``
    (Hermitian pencil); forward-whirling eigenvectors are kept.
    """
    mats = assemble(model)
    Ks, _ = support_matrices(model, 0.0) if include_supports else (0.0, 0.0)
    K = mats.K + Ks
    B = mats.M - 1j * mats.G
    w2, vec = sla.eig(K.astype(complex), B)
    ok = np.isfinite(w2) & (w2.real > 0)
    res = []
    for j in np.flatnonzero(ok):
        if _whirl(vec[:, j])[1] > 0.5:
            res.append(np.sqrt(w2[j].real) / RPM)
    return np.sort(np.array(res))[:n]
