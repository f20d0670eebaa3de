"""Flexible housing: parametric FE model (gmsh + scikit-fem), Craig-Bampton reduction, second
interface reduction, bore maps for the films, import/export of reduced models, disk cache."""

from worker.engine.housing.cache import cache_dir, cb_cached, housing
from worker.engine.housing.craig_bampton import CraigBamptonModel, craig_bampton
from worker.engine.housing.fem import HousingFE, InterfaceGrid, build_fe
from worker.engine.housing.geometry import HousingGeometry
from worker.engine.housing.interface import (
    BoreInterface,
    ReducedHousing,
    film_cell_grid,
    reduce_interface,
)
from worker.engine.housing.io import HousingFormatError, load_mtx, load_npz, save_mtx, save_npz

__all__ = [
    "BoreInterface",
    "CraigBamptonModel",
    "HousingFE",
    "HousingFormatError",
    "HousingGeometry",
    "InterfaceGrid",
    "ReducedHousing",
    "build_fe",
    "cache_dir",
    "cb_cached",
    "craig_bampton",
    "film_cell_grid",
    "housing",
    "load_mtx",
    "load_npz",
    "reduce_interface",
    "save_mtx",
    "save_npz",
]
