"""Foundation (engine-order) excitation at the housing mount.

The mount moves with the engine block: base acceleration a_b(t) = Σ_k A_k d_k cos ψ_k(t),
ψ_k = k ∫Ω_e dt + φ_k (engine speed Ω_e from the design's engine-speed map; on a ramp Ω_e is
linear in t over a segment). The full model is written relative to the moving base (a
translating frame), so every body gets the inertial load −m a_b — the same form as gravity:
Q_base = −(a_x w_x + a_y w_y) with the weight vectors w of ``FullModel`` (rotor consistent
mass, ring masses). Film kinematics are relative motions and do not change; absolute
velocities (rotor ends, housing output) are the relative ones plus the base velocity
v_b(t) = Σ A_k/(k Ω_e) d_k sin ψ_k. The crank angle is carried from point to point (and
segment to segment on a ramp), so the excitation stays continuous; a start from the static
equilibrium fades it in over the first half of the settling window (a sudden start would ring
the lightly damped ring modes).

Approximation: the housing's own modal inertial load Φᵀ M r a_b is left out (the reduced
housing carries no participation factors). The housing is clamped at the mount and engine
orders lie below ~1 kHz, far under its first elastic mode, so its elastic response to its own
inertia is quasi-static and small: relative size (f / f₁)² of the rigid motion (f₁: the
housing's first mode, in the run's housing mode table).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from backend.spec.design import Foundation


@dataclass(frozen=True)
class BaseExcitation:
    """Engine orders at one speed point or ramp segment (SI).

    omega0 [rad/s], alpha [rad/s²]: engine speed Ω_e(t) = omega0 + alpha t (t from the start
    of the point); per order k: multiple, amplitude A [m/s²], direction (d_x, d_y), phase."""

    omega0: float
    alpha: float
    orders: np.ndarray  # (n,)
    amplitude: np.ndarray  # (n,)
    direction: np.ndarray  # (n, 2)
    phase: np.ndarray  # (n,)
    fade_in_s: float = 0.0  # amplitude × ½(1 − cos πt/T) for t < T: no start-up shock
    theta0: float = 0.0  # engine crank angle at t = 0 [rad] (continuity between points)

    @classmethod
    def from_spec(cls, spec: Foundation, rpm_start: float, rpm_end: float | None = None,
                  duration_s: float = 0.0, fade_in_s: float = 0.0,
                  theta0: float = 0.0) -> BaseExcitation:
        """Excitation at a held speed (``rpm_end`` None) or over a ramp segment, from crank
        angle ``theta0``, faded in over ``fade_in_s`` (a start from the static equilibrium:
        half the settling window; a continued state: 0)."""
        e0 = spec.engine_rpm(rpm_start) * math.pi / 30.0
        alpha = 0.0
        if rpm_end is not None and duration_s > 0.0:
            alpha = (spec.engine_rpm(rpm_end) * math.pi / 30.0 - e0) / duration_s
        ang = np.radians([o.direction_deg for o in spec.orders])
        return cls(
            omega0=e0, alpha=alpha,
            orders=np.array([o.order for o in spec.orders]),
            amplitude=np.array([o.acceleration_m_s2 for o in spec.orders]),
            direction=np.stack([np.cos(ang), np.sin(ang)], axis=1),
            phase=np.radians([o.phase_deg for o in spec.orders]),
            fade_in_s=fade_in_s, theta0=theta0,
        )

    def frequencies_Hz(self, t: float = 0.0) -> np.ndarray:
        """Order frequencies k Ω_e(t) / 2π [Hz]."""
        return self.orders * (self.omega0 + self.alpha * t) / (2.0 * math.pi)

    def crank_angle(self, t: float) -> float:
        """Engine crank angle θ_e(t) = θ₀ + Ω_e0 t + ½ α t² [rad]."""
        return self.theta0 + self.omega0 * t + 0.5 * self.alpha * t * t

    def _psi(self, t: float) -> np.ndarray:
        return self.orders * self.crank_angle(t) + self.phase

    def _fade(self, t: float) -> float:
        if t >= self.fade_in_s:
            return 1.0
        return 0.5 * (1.0 - math.cos(math.pi * max(t, 0.0) / self.fade_in_s))

    def acceleration(self, t: float) -> np.ndarray:
        """a_b(t) (2,) [m/s²]."""
        return (self._fade(t) * self.amplitude * np.cos(self._psi(t))) @ self.direction

    def velocity(self, t: float) -> np.ndarray:
        """v_b(t) (2,) [m/s] (slowly varying Ω_e and fade: A/(kΩ_e) sin ψ)."""
        w = self.orders * (self.omega0 + self.alpha * t)
        return (self._fade(t) * self.amplitude / w * np.sin(self._psi(t))) @ self.direction
