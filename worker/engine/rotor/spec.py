"""Convert the ``rotor`` section of a design (engineering units) into an SI :class:`RotorModel`.

Field names are a contract shared with ``backend/spec`` (not imported here):
``shaft_elements`` [{length_mm, outer_diameter_mm, inner_diameter_mm}], ``material``
{E_GPa, G_GPa | poisson, density_kg_m3}, ``disks`` [{node, mass_kg, Ip_kgm2, Id_kgm2, name,
unbalance_gmm, unbalance_phase_deg}], ``supports`` [{node, kxx_N_m, kyy_N_m, kxy_N_m, kyx_N_m,
cxx_Ns_m, cyy_Ns_m}]. Node 0 is the left (compressor) end of the first element.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from worker.engine.rotor.model import Disk, LinearSupport, Material, RotorModel, ShaftElement


class RotorSpecError(ValueError):
    """Bad rotor input: ``str()`` reads ``rotor.<field> = <value>: <rule>``."""

    def __init__(self, field: str, value: Any, rule: str) -> None:
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(f"{field} = {value}: {rule}")


def _num(d: Mapping, key: str, path: str, *, default: float | None = None, rule: str = "") -> float:
    if key not in d or d[key] is None:
        if default is None:
            raise RotorSpecError(f"{path}.{key}", None, "is required")
        return default
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise RotorSpecError(f"{path}.{key}", v, "must be a number")
    if not math.isfinite(v):
        raise RotorSpecError(f"{path}.{key}", v, "must be finite")
    return float(v)


def _positive(d: Mapping, key: str, path: str, **kw: Any) -> float:
    v = _num(d, key, path, **kw)
    if v <= 0:
        raise RotorSpecError(f"{path}.{key}", d.get(key, v), "must be > 0")
    return v


def _nonneg(d: Mapping, key: str, path: str, **kw: Any) -> float:
    v = _num(d, key, path, **kw)
    if v < 0:
        raise RotorSpecError(f"{path}.{key}", d[key], "must be >= 0")
    return v


def _node(d: Mapping, path: str, n_nodes: int) -> int:
    v = d.get("node")
    if isinstance(v, bool) or not isinstance(v, int):
        raise RotorSpecError(f"{path}.node", v, "must be an integer node index")
    if not 0 <= v < n_nodes:
        raise RotorSpecError(f"{path}.node", v, f"must be in 0..{n_nodes - 1}")
    return v


def _list(rotor: Mapping, key: str, required: bool) -> Sequence[Mapping]:
    v = rotor.get(key)
    if v is None:
        if required:
            raise RotorSpecError(f"rotor.{key}", None, "is required")
        return []
    if not isinstance(v, list | tuple):
        raise RotorSpecError(f"rotor.{key}", v, "must be a list")
    for i, item in enumerate(v):
        if not isinstance(item, Mapping):
            raise RotorSpecError(f"rotor.{key}.{i}", item, "must be an object")
    return v


def rotor_model_from_spec(
    rotor: Mapping, journal_nodes: Sequence[int] | None = None, shear: bool = True
) -> RotorModel:
    """Build an SI :class:`RotorModel` from the design's ``rotor`` dict.

    ``journal_nodes`` defaults to the support nodes. Raises :class:`RotorSpecError`.
    """
    if not isinstance(rotor, Mapping):
        raise RotorSpecError("rotor", rotor, "must be an object")
    raw_els = _list(rotor, "shaft_elements", required=True)
    if not raw_els:
        raise RotorSpecError("rotor.shaft_elements", [], "must hold at least one element")
    els = []
    for i, e in enumerate(raw_els):
        p = f"rotor.shaft_elements.{i}"
        L = _positive(e, "length_mm", p)
        do = _positive(e, "outer_diameter_mm", p)
        di = _nonneg(e, "inner_diameter_mm", p, default=0.0)
        if di >= do:
            raise RotorSpecError(
                f"{p}.inner_diameter_mm",
                e["inner_diameter_mm"],
                f"must be < outer_diameter_mm ({do:g})",
            )
        els.append(ShaftElement(L * 1e-3, do * 1e-3, di * 1e-3))
    n_nodes = len(els) + 1

    mat = rotor.get("material")
    if not isinstance(mat, Mapping):
        raise RotorSpecError("rotor.material", mat, "is required (object)")
    E = _positive(mat, "E_GPa", "rotor.material") * 1e9
    rho = _positive(mat, "density_kg_m3", "rotor.material")
    if mat.get("G_GPa") is not None:
        G = _positive(mat, "G_GPa", "rotor.material") * 1e9
    elif mat.get("poisson") is not None:
        nu = _num(mat, "poisson", "rotor.material")
        if not -1.0 < nu < 0.5:
            raise RotorSpecError("rotor.material.poisson", mat["poisson"], "must be in (-1, 0.5)")
        G = E / (2.0 * (1.0 + nu))
    else:
        raise RotorSpecError("rotor.material.G_GPa", None, "G_GPa or poisson is required")

    disks = []
    for i, d in enumerate(_list(rotor, "disks", required=False)):
        p = f"rotor.disks.{i}"
        disks.append(
            Disk(
                node=_node(d, p, n_nodes),
                mass=_nonneg(d, "mass_kg", p),
                Ip=_nonneg(d, "Ip_kgm2", p),
                Id=_nonneg(d, "Id_kgm2", p),
                name=str(d.get("name", "")),
                unbalance=_nonneg(d, "unbalance_gmm", p, default=0.0) * 1e-6,
                unbalance_phase=math.radians(_num(d, "unbalance_phase_deg", p, default=0.0)),
            )
        )

    sups = []
    for i, s in enumerate(_list(rotor, "supports", required=False)):
        p = f"rotor.supports.{i}"
        sups.append(
            LinearSupport(
                node=_node(s, p, n_nodes),
                kxx=_num(s, "kxx_N_m", p, default=0.0),
                kyy=_num(s, "kyy_N_m", p, default=0.0),
                kxy=_num(s, "kxy_N_m", p, default=0.0),
                kyx=_num(s, "kyx_N_m", p, default=0.0),
                cxx=_nonneg(s, "cxx_Ns_m", p, default=0.0),
                cyy=_nonneg(s, "cyy_Ns_m", p, default=0.0),
                cxy=_num(s, "cxy_Ns_m", p, default=0.0),
                cyx=_num(s, "cyx_Ns_m", p, default=0.0),
            )
        )
    if journal_nodes is None:
        journal_nodes = [s.node for s in sups]
    for j in journal_nodes:
        if not 0 <= j < n_nodes:
            raise RotorSpecError("bearings.node", j, f"must be in 0..{n_nodes - 1}")
    return RotorModel(
        elements=tuple(els),
        material=Material(E=E, G=G, density=rho),
        disks=tuple(disks),
        supports=tuple(sups),
        journal_nodes=tuple(journal_nodes),
        shear=shear,
        name=str(rotor.get("name", "")),
    )
