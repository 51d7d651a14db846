"""Input and output signals of the aeroelastic system: gust and torque inputs, named outputs.

What enters: an :class:`~aerostate.model.AeroelasticModel` (its mesh, basis and
coordinates). What leaves: the generalised force shapes of the inputs ``gust`` (uniform
vertical gust, per chord group) and ``torque`` (across the spring joint) and the output
rows ``tip_plunge``, ``tip_twist``, ``joint_twist``, ``root_bending_moment``, ``root_shear``,
``root_torque`` in the model's coordinates (:func:`load_vectors`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..model import AeroelasticModel
from ..structure.fe import DOF_PER_NODE, GAUSS_W, GAUSS_XI, assemble_vector, shape_functions
from ..structure.morphing import root_strain_rows, to_nodal

__all__ = ["load_vectors"]


def load_vectors(model: AeroelasticModel) -> dict[str, NDArray]:
    """Gust force shape (per unit upwash, per chord group), torque input and output rows, model coordinates.

    Returns ``{"gust": [vector per chord group], "torque": vector, "rows": {output name: row}}``.
    """
    m = model.rate_matrices.mesh
    d = to_nodal(m, model.rate_matrices.slope_reference)
    phi = np.diag(d) if model.basis is None else d[:, None] * model.basis  # nodal DOF = phi @ q
    N = shape_functions(GAUSS_XI, m.length)
    b, a = m.semichord, m.theodorsen_a
    c_h, c_a = -2 * np.pi * b, 2 * np.pi * b**2 * (a + 0.5)
    # gust: a chordwise-uniform upwash w_g enters the downwash like hdot, so its force per unit
    # upwash is int N_w' c dX (c the circulatory lift/moment distribution), per chord group
    wq = np.asarray(m.length)[:, None] * GAUSS_W[None, :]
    gvec = np.einsum("eqi,eq->ei", N["h"], wq * c_h[:, None]) + np.einsum("eqi,eq->ei", N["a"], wq * c_a[:, None])
    gvec = np.einsum("eki,ek->ei", m.link, gvec)  # rigid link to the reference axis: T' f
    gust = [phi.T @ assemble_vector(m, np.where((b == bg)[:, None], gvec, 0.0)) for bg in model.aero.semichords]
    n_dof = m.n_dof
    tor = np.zeros(n_dof)
    sec_counts = [s.elements for s in model.wing.sections]
    joint = len(sec_counts) > 1
    if joint:
        j = sec_counts[0]  # junction node (end of the first section)
        tor[DOF_PER_NODE * (j + 1) - 1] += 1.0      # node j+1 (outboard side of the joint element)
        tor[DOF_PER_NODE * j - 1] -= 1.0            # node j
    else:
        tor[DOF_PER_NODE - 1] = 1.0                 # node 1
    rows = {"tip_plunge": np.eye(n_dof)[n_dof - DOF_PER_NODE], "tip_twist": np.eye(n_dof)[n_dof - 1]}
    if joint:
        jrow = np.zeros(n_dof)
        jrow[DOF_PER_NODE * (sec_counts[0] + 1) - 1] = 1.0
        jrow[DOF_PER_NODE * sec_counts[0] - 1] = -1.0
        rows["joint_twist"] = jrow
    ch, ca = root_strain_rows(m)
    l, dd = m.length[0], m.offset[0]
    c3 = np.zeros(n_dof)
    c3[0], c3[1], c3[2] = -12 / l**3, 6 / l**2, -12 / l**3 * dd
    root = model.wing.sections[0]
    rows["root_bending_moment"] = root.EI * ch
    rows["root_shear"] = -root.EI * c3
    rows["root_torque"] = root.GJ * ca
    return {"gust": gust, "torque": phi.T @ tor, "rows": {k: v @ phi for k, v in rows.items()}}
