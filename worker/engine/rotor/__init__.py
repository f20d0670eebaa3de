"""Flexible rotor: Timoshenko shaft elements, rigid disks, linear supports, modal reduction."""

from worker.engine.rotor.assembly import RotorMatrices, assemble, support_matrices
from worker.engine.rotor.model import Disk, LinearSupport, Material, RotorModel, ShaftElement
from worker.engine.rotor.reduction import ReducedRotor, reduce_rotor
from worker.engine.rotor.spec import RotorSpecError, rotor_model_from_spec

__all__ = [
    "Disk",
    "LinearSupport",
    "Material",
    "ReducedRotor",
    "RotorMatrices",
    "RotorModel",
    "RotorSpecError",
    "ShaftElement",
    "assemble",
    "reduce_rotor",
    "rotor_model_from_spec",
    "support_matrices",
]
