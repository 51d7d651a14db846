"""Semidefinite programs of symmetric block variables: the problem, two solvers, one result.

What enters: an :class:`SDPProblem` (blocks ``C_b - sum_q (B_bq' P_q + P_q B_bq) + s E_b >= 0``
with at most two block variables each). What leaves: an :class:`SDPResult` (status, verdict,
value, the ``P_q``, a rigorous dual bound) from the structured interior-point method
(:func:`solve_structured`, the default of the certificates) or from Clarabel through cvxpy
(:func:`solve_clarabel`, the reference it is tested against). This layer is generic: the
certificate SDPs are stated in :mod:`aerostate.lmi.formulation`.
"""

from .ipm import solve_structured
from .problem import FORMS, STATUSES, SDPProblem, SDPResult
from .reference import CLARABEL_SETTINGS, clarabel_solve, solve_clarabel

__all__ = ["CLARABEL_SETTINGS", "FORMS", "STATUSES", "SDPProblem", "SDPResult", "clarabel_solve",
           "solve_clarabel", "solve_structured"]
