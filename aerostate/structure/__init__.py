"""Structure: the finite-element beam model of a wing, its in-vacuo modes and its moving domain.

What enters: a :class:`~aerostate.wing.Wing` (sections from root to tip). What leaves:
the mesh and the fixed-span mass and stiffness matrices (:mod:`.fe`: Euler-Bernoulli
bending, St-Venant torsion, nodal rigid links between sections), the mass-normalised
in-vacuo modes (:mod:`.modes`), and the structural rate polynomial of a telescoping wing
with the Eulerian rate rows that the aerodynamics needs (:mod:`.morphing`). The modes
function itself is ``aerostate.modes`` (so that ``aerostate.structure.modes`` stays the module). Nothing here
knows about air: the aerodynamic stage and :mod:`aerostate.model` build on it.

Examples
--------
>>> import aerostate
>>> from aerostate.structure import mesh, structural_matrices
>>> structural_matrices(mesh(aerostate.goland(elements=4))).mass.shape
(12, 12)
"""

from .fe import (DOF_PER_NODE, GAUSS_W, GAUSS_XI, Mesh, StructuralMatrices, assemble, assemble_vector, integrate,
                 mesh, section_energy, shape_functions, structural_matrices, to_reference)
from .modes import Modes, modal_analysis
from .morphing import StructuralRates, kinematics, root_strain_rows, scaling_diagonals, structural_rates, to_nodal

__all__ = ["DOF_PER_NODE", "GAUSS_W", "GAUSS_XI", "Mesh", "Modes", "StructuralMatrices", "StructuralRates", "assemble",
           "assemble_vector", "integrate", "kinematics", "mesh", "modal_analysis", "root_strain_rows",
           "scaling_diagonals", "section_energy", "shape_functions", "structural_matrices", "structural_rates",
           "to_nodal", "to_reference"]
