"""Aerodynamics: Theodorsen's function, strip-theory generalised forces and their rational approximations.

What enters: the mesh of a wing (semi-chords, elastic axes) and, for a morphing wing, the
Eulerian rate rows of the moving mesh (:mod:`aerostate.structure.morphing`). What leaves:
density- and speed-free strip-theory matrices (:func:`aero_matrices`, with the moving-mesh
downwash terms per unit rate), the exact ``C(k)`` (:func:`theodorsen`), and the Roger and
minimum-state fits of the generalised aerodynamic forces with their errors (:mod:`.rfa`,
:mod:`.minimum_state`). The doublet-lattice method (:mod:`.boxes`, :mod:`.dlm`, through
PanelAero) and imported tables leave as tabulated generalised forces ``Q(k)``
(:class:`TabulatedAero`, :func:`tabulated`, :func:`load_tabulated`) with their matrix Roger
and minimum-state fits (:func:`fit_tabulated`, :func:`fit_tabulated_minimum_state`); docs/dlm.md.
"""

from .dlm import DLM, dlm_gaf
from .tables import TabulatedAero, load_tabulated, tabulated
from .tabulated_rfa import TabulatedRoger, fit_tabulated, fit_tabulated_minimum_state
from .theodorsen import AeroMatrices, aero_matrices, theodorsen

__all__ = ["AeroMatrices", "DLM", "TabulatedAero", "TabulatedRoger", "aero_matrices", "dlm_gaf", "fit_tabulated",
           "fit_tabulated_minimum_state", "load_tabulated", "tabulated", "theodorsen"]
