"""Greenwood–Tripp asperity contact between two rough surfaces.

Nominal contact pressure and real-area fraction as functions of the separation ``h`` of the
mean planes (m), with the exact Greenwood–Tripp integrals

    F_n(λ) = (1/√(2π)) ∫_λ^∞ (s − λ)^n e^{−s²/2} ds
           = Γ(n+1) e^{−λ²/4} D_{−(n+1)}(λ) / √(2π),      λ = h/σ,

(D_ν: parabolic cylinder function, ``scipy.special.pbdv``), tabulated once and interpolated
linearly in log F (not the 4.4086e-5 (4 − λ)^6.804 power-law fit, which is 10–75 % off):

    p_c   = (16√2/15) π (ηβσ)² √(σ/β) E′ F_{5/2}(h/σ)          [Pa]
    A_c/A = π² (ηβσ)² F_2(h/σ)                                  [–]
    1/E′  = (1 − ν₁²)/E₁ + (1 − ν₂²)/E₂

Source: Greenwood & Tripp, Proc. IMechE 185 (1970) 625–633; reference/analytic.md.
Contact engages only for λ < ``lambda_max`` (default 4, where F_{5/2} has fallen to 1.5e-6 of
its value at λ = 0); above it p_c = 0 exactly. Below ``LAMBDA_MIN`` (−4, deep interference,
outside the model's range anyway) the table is clamped.

Boundary friction adds a shear stress τ_b = f_b · p_c (Coulomb, f_b = ``friction_coefficient``)
opposing the relative sliding of the surfaces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

LAMBDA_MIN = -4.0
LAMBDA_MAX_TABLE = 6.0
N_TABLE = 10001


def gt_integral_exact(n: float, lam: float | np.ndarray) -> np.ndarray:
    """Exact F_n(λ) via the parabolic cylinder function D_{−(n+1)}(λ) (analytic.md)."""
    from scipy.special import gamma, pbdv

    lam_a = np.asarray(lam, dtype=float)
    d, _ = pbdv(-(n + 1.0), lam_a)
    return np.asarray(gamma(n + 1.0) * np.exp(-(lam_a**2) / 4.0) * d / math.sqrt(2.0 * math.pi))


@lru_cache(maxsize=1)
def gt_table() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(λ grid, log F_{5/2}, log F_2) on LAMBDA_MIN..LAMBDA_MAX_TABLE, N_TABLE points."""
    lam = np.linspace(LAMBDA_MIN, LAMBDA_MAX_TABLE, N_TABLE)
    return lam, np.log(gt_integral_exact(2.5, lam)), np.log(gt_integral_exact(2.0, lam))


@njit(cache=True, inline="always")
def interp_log_table(lam: float, lam0: float, dlam: float, logf: np.ndarray) -> float:
    """Linear interpolation of a log-tabulated F on a uniform λ grid (clamped at the ends)."""
    s = (lam - lam0) / dlam
    n = logf.shape[0]
    if s <= 0.0:
        return math.exp(logf[0])
    if s >= n - 1:
        return math.exp(logf[n - 1])
    k = int(s)
    w = s - k
    return math.exp((1.0 - w) * logf[k] + w * logf[k + 1])


def F52(lam: float | np.ndarray) -> np.ndarray:
    """Tabulated F_{5/2}(λ) (interpolated in log F; relative error < 1e-6 on the table)."""
    grid, l52, _ = gt_table()
    return np.exp(np.interp(np.asarray(lam, dtype=float), grid, l52))


def F2(lam: float | np.ndarray) -> np.ndarray:
    """Tabulated F_2(λ) (interpolated in log F)."""
    grid, _, l2 = gt_table()
    return np.exp(np.interp(np.asarray(lam, dtype=float), grid, l2))


@dataclass(frozen=True)
class GreenwoodTripp:
    """Roughness and material parameters (SI units).

    sigma: combined rms summit roughness σ [m]; beta: summit radius β [m];
    eta: summit density η [1/m²]; E1, E2 [Pa], nu1, nu2 [–]: the two surfaces' materials;
    friction_coefficient: boundary friction coefficient f_b [–];
    lambda_max: contact engages only where h/σ < lambda_max.
    """

    sigma: float = 0.3e-6
    beta: float = 30e-6
    eta: float = 0.04 / (0.3e-6 * 30e-6)
    E1: float = 210e9
    nu1: float = 0.3
    E2: float = 210e9
    nu2: float = 0.3
    friction_coefficient: float = 0.1
    lambda_max: float = 4.0

    def __post_init__(self) -> None:
        for name in ("sigma", "beta", "eta", "E1", "E2"):
            v = getattr(self, name)
            if not (v > 0.0 and math.isfinite(v)):
                raise ValueError(f"{name} = {v}: must be a positive finite number")
        if not LAMBDA_MIN < self.lambda_max <= LAMBDA_MAX_TABLE:
            raise ValueError(f"lambda_max = {self.lambda_max}: must be in (-4, 6]")

    @property
    def e_star(self) -> float:
        """Composite modulus E′ [Pa]: 1/E′ = (1 − ν₁²)/E₁ + (1 − ν₂²)/E₂."""
        return 1.0 / ((1.0 - self.nu1**2) / self.E1 + (1.0 - self.nu2**2) / self.E2)

    @property
    def pressure_constant(self) -> float:
        """K in p_c = K F_{5/2}(h/σ): (16√2/15) π (ηβσ)² √(σ/β) E′ [Pa]."""
        ebs = self.eta * self.beta * self.sigma
        return (
            16.0
            * math.sqrt(2.0)
            / 15.0
            * math.pi
            * ebs**2
            * math.sqrt(self.sigma / self.beta)
            * self.e_star
        )

    @property
    def area_constant(self) -> float:
        """K_A in A_c/A = K_A F_2(h/σ): π² (ηβσ)²."""
        return math.pi**2 * (self.eta * self.beta * self.sigma) ** 2

    def pressure(self, h: float | np.ndarray) -> np.ndarray:
        """Nominal asperity contact pressure p_c(h) [Pa]; 0 where h/σ ≥ lambda_max."""
        lam = np.asarray(h, dtype=float) / self.sigma
        return np.where(lam < self.lambda_max, self.pressure_constant * F52(lam), 0.0)

    def area_fraction(self, h: float | np.ndarray) -> np.ndarray:
        """Real contact area fraction A_c/A(h) [–]; 0 where h/σ ≥ lambda_max."""
        lam = np.asarray(h, dtype=float) / self.sigma
        return np.where(lam < self.lambda_max, self.area_constant * F2(lam), 0.0)

    def kernel_params(self) -> np.ndarray:
        """[σ, K, f_b, λ_max, λ0, Δλ] for the Numba kernels (see ``contact_pressure``)."""
        grid, _, _ = gt_table()
        return np.array(
            [
                self.sigma,
                self.pressure_constant,
                self.friction_coefficient,
                self.lambda_max,
                grid[0],
                grid[1] - grid[0],
            ]
        )


@njit(cache=True, inline="always")
def contact_pressure(h: float, cp: np.ndarray, logf52: np.ndarray) -> float:
    """p_c(h) [Pa] for kernel parameters ``cp`` = GreenwoodTripp.kernel_params()."""
    lam = h / cp[0]
    if lam >= cp[3]:
        return 0.0
    return cp[1] * interp_log_table(lam, cp[4], cp[5], logf52)
