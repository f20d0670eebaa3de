"""The quick model: parameter vector, tolerances and initial state for the Numba kernels."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from worker.engine.films.short_bearing import half_circle_rule
from worker.engine.params import EngineInputs
from worker.engine.quick import kernels as K  # noqa: N812
from worker.engine.quick.rigid_rotor import RigidRotor, rigid_rotor


@dataclass
class QuickState:
    """State between speed points: the 18-vector y (see kernels), the speed it belongs to and
    the rotor angle Ωt mod 2π (keeps the unbalance phase continuous across speed steps)."""

    y: np.ndarray
    speed_rpm: float
    angle_rad: float = 0.0


@dataclass
class QuickModel:
    inputs: EngineInputs
    rotor: RigidRotor

    @classmethod
    def build(cls, inputs: EngineInputs) -> QuickModel:
        return cls(inputs, rigid_rotor(inputs.shaft, inputs.disks))

    @property
    def bearing_names(self) -> list[str]:
        return [b.name for b in self.inputs.bearings]

    def param_vector(self, speed_rpm: float, *, angle_rad: float = 0.0,
                     accel_rad_s2: float = 0.0) -> np.ndarray:
        """Flat float64 parameter vector in the layout of ``kernels`` (positions from the CG).

        Spin Ω(t) = Ω(speed_rpm) + accel_rad_s2 · t, rotor angle at t = 0 ``angle_rad``.
        """
        inp, rot = self.inputs, self.rotor
        nd = len(inp.disks)
        ng = inp.analysis.n_gauss
        p = np.zeros(K.P_D0 + K.D_STRIDE * nd + 4 * ng)
        p[K.P_OMEGA] = speed_rpm * math.pi / 30.0
        p[K.P_OMDOT] = accel_rad_s2
        p[K.P_PHI0] = angle_rad
        p[K.P_M] = rot.mass_kg
        p[K.P_ID] = rot.Id_kgm2
        p[K.P_IP] = rot.Ip_kgm2
        p[K.P_G] = inp.analysis.gravity_m_s2
        p[K.P_ND] = nd
        p[K.P_NG] = ng
        nodes = inp.shaft.node_positions_m
        p[K.P_S0] = nodes[0] - rot.s_g_m
        p[K.P_SN] = nodes[-1] - rot.s_g_m
        for k, b in enumerate(inp.bearings):
            q = K.P_B0 + K.B_STRIDE * k
            p[q + K.B_S] = b.s_m - rot.s_g_m
            for off, val in ((K.B_RI, b.R_i), (K.B_LI, b.L_i), (K.B_CI, b.c_i),
                             (K.B_MUI, b.mu_i), (K.B_RO, b.R_o), (K.B_LO, b.L_o),
                             (K.B_CO, b.c_o), (K.B_MUO, b.mu_o)):
                p[q + off] = val
            p[q + K.B_MR] = b.ring_mass_kg
            p[q + K.B_JR] = b.ring_J_kgm2
        for d, disk in enumerate(inp.disks):
            q = K.P_D0 + K.D_STRIDE * d
            p[q], p[q + 1], p[q + 2] = disk.s_m - rot.s_g_m, disk.unbalance_kgm, disk.phase_rad
        g0 = K.P_D0 + K.D_STRIDE * nd
        for j, arr in enumerate(half_circle_rule(ng)):
            p[g0 + j * ng:g0 + (j + 1) * ng] = arr
        return p

    def scales(self, speed_rpm: float) -> tuple[np.ndarray, np.ndarray]:
        """(atol, typ): absolute Newton tolerances and typical magnitudes per state component.

        Positions: c_i (rotor) / c_o (rings); velocities: that × Ω; ring speed: Ω.
        atol = 1e-6 · typ (displacement tolerance ≈ 15 pm for a 15 µm clearance).
        """
        om = speed_rpm * math.pi / 30.0
        b0, b1 = self.inputs.bearings
        c_i = min(b0.c_i, b1.c_i)
        span = abs(b1.s_m - b0.s_m)
        typ = np.empty(K.N_STATE)
        typ[0:2] = c_i
        typ[2:4] = c_i / span
        typ[4:8] = typ[0:4] * om
        for k, b in enumerate(self.inputs.bearings):
            r0 = 8 + 5 * k
            typ[r0:r0 + 2] = b.c_o
            typ[r0 + 2:r0 + 4] = b.c_o * om
            typ[r0 + 4] = om
        return 1e-6 * typ, typ

    def initial_state(self, speed_rpm: float) -> QuickState:
        """Everything centred and at rest except the rings, spinning at the Petroff ratio."""
        om = speed_rpm * math.pi / 30.0
        y = np.zeros(K.N_STATE)
        for k, b in enumerate(self.inputs.bearings):
            y[8 + 5 * k + 4] = b.petroff_ring_speed_ratio() * om
        return QuickState(y, speed_rpm)

    def continue_state(self, prev: QuickState, speed_rpm: float) -> QuickState:
        """Previous end state with the ring speeds scaled by the speed ratio."""
        y = prev.y.copy()
        ratio = speed_rpm / prev.speed_rpm
        for k in range(2):
            y[8 + 5 * k + 4] *= ratio
        return QuickState(y, speed_rpm, prev.angle_rad)
