"""Convert the ``rotor`` section of a design (engineering units) into an SI :class:`RotorModel`.

The section is validated by the spec model the API and the CLI use
(``backend.spec.design.Rotor``: shaft_elements, material, disks, supports; node 0 is the left,
compressor end of the first element) and converted here; a broken rule is raised as
:class:`RotorSpecError` with the field's dotted path.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from pydantic import ValidationError

from backend.spec import design as spec
from backend.spec.errors import describe_errors
from worker.engine.rotor.model import Disk, LinearSupport, Material, RotorModel, ShaftElement


class RotorSpecError(ValueError):
    """Bad rotor input: ``str()`` reads ``rotor.<field> = <value>: <rule>``."""

    def __init__(self, field: str, value: Any, rule: str) -> None:
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(f"{field} = {value}: {rule}")


def validated_rotor(rotor: spec.Rotor | Mapping) -> spec.Rotor:
    """The ``rotor`` section as the shared spec model; raises :class:`RotorSpecError` (the
    first broken rule, its field prefixed ``rotor.``)."""
    if isinstance(rotor, spec.Rotor):
        return rotor
    if not isinstance(rotor, Mapping):
        raise RotorSpecError("rotor", rotor, "must be an object")
    try:
        return spec.Rotor.model_validate(rotor)
    except ValidationError as exc:
        first = describe_errors(exc, ("rotor",))[0]
        raise RotorSpecError(first["field"], first["value"], first["rule"]) from None


def rotor_model_from_spec(
    rotor: spec.Rotor | Mapping, journal_nodes: Sequence[int] | None = None, shear: bool = True
) -> RotorModel:
    """Build an SI :class:`RotorModel` from the design's ``rotor`` section (dict or model).

    ``journal_nodes`` defaults to the support nodes. Raises :class:`RotorSpecError`.
    """
    r = validated_rotor(rotor)
    els = tuple(ShaftElement(e.length_mm * 1e-3, e.outer_diameter_mm * 1e-3,
                             e.inner_diameter_mm * 1e-3) for e in r.shaft_elements)
    n_nodes = r.n_nodes
    m = r.material
    E = m.E_GPa * 1e9
    if m.G_GPa is not None:
        G = m.G_GPa * 1e9
    else:
        G = E / (2.0 * (1.0 + (m.poisson if m.poisson is not None else 0.3)))
    disks = tuple(
        Disk(node=d.node, mass=d.mass_kg, Ip=d.Ip_kgm2, Id=d.Id_kgm2, name=d.name,
             unbalance=d.unbalance_gmm * 1e-6, unbalance_phase=math.radians(d.unbalance_phase_deg))
        for d in r.disks)
    sups = tuple(
        LinearSupport(node=s.node, kxx=s.kxx_N_m, kyy=s.kyy_N_m, kxy=s.kxy_N_m, kyx=s.kyx_N_m,
                      cxx=s.cxx_Ns_m, cyy=s.cyy_Ns_m, cxy=s.cxy_Ns_m, cyx=s.cyx_Ns_m)
        for s in r.supports)
    if journal_nodes is None:
        journal_nodes = [s.node for s in sups]
    for j in journal_nodes:
        if not 0 <= j < n_nodes:
            raise RotorSpecError("bearings.node", j, f"must be in 0..{n_nodes - 1}")
    return RotorModel(
        elements=els,
        material=Material(E=E, G=G, density=m.density_kg_m3),
        disks=disks,
        supports=sups,
        journal_nodes=tuple(journal_nodes),
        shear=shear,
    )
