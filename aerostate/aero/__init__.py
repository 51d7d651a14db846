"""Aerodynamics: Theodorsen's function, strip-theory generalised forces and their rational approximations.

What enters: the mesh of a wing (semi-chords, elastic axes) and, for a morphing wing, the
Eulerian rate rows of the moving mesh (:mod:`aerostate.structure.morphing`). What leaves:
density- and speed-free strip-theory matrices (:func:`aero_matrices`, with the moving-mesh
downwash terms per unit rate), the exact ``C(k)`` (:func:`theodorsen`), and the Roger and
minimum-state fits of the generalised aerodynamic forces with their errors (:mod:`.rfa`,
:mod:`.minimum_state`).
"""

from .theodorsen import AeroMatrices, aero_matrices, theodorsen

__all__ = ["AeroMatrices", "aero_matrices", "theodorsen"]
