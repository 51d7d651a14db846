"""Doublet-lattice generalised aerodynamic forces through PanelAero (docs/dlm.md).

``Q(k) = -S_f' diag(A) Qjj(k) (S_a + i (k / b_ref) S_w)`` on the free FE DOF, per dynamic
pressure, where ``Qjj = -(A_VLM + A_DLM)^-1`` is PanelAero's box AIC (``Delta cp = Qjj w``)
at its reduced frequency ``omega / U`` in 1/m (hence ``k / b_ref``), reduced to the
symmetric motion of the explicitly mirrored full span, and ``S_a``, ``S_w``, ``S_f`` are
the splines of :mod:`aerostate.aero.boxes` (pitch, plunge at 3/4 chord, plunge at 1/4
chord; plunge positive down, so the lift ``q_dyn A Delta cp`` (up) does the virtual work
``-S_f' (...)``). ``k = 0`` is PanelAero's steady VLM.

The tables are cached in memory and on disk (``AEROSTATE_CACHE`` or the user cache
folder, ``aerostate/dlm``), one file per wing name, panels and Mach number; the file
carries a key (a hash of the box geometry, the spline, the Mach number, the k-grid and
the PanelAero version) and a file whose key differs (another geometry under the same
name) is recomputed with a log line.
"""

from __future__ import annotations

import hashlib
import logging
import os
import time
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np

from ..checks import real, reals
from ..errors import InvalidParameterError
from ..wing import Wing
from .boxes import BoxMesh, Spline, box_mesh, check_panels, full_span_grid, spline
from .tabulated import TabulatedAero

__all__ = ["DEFAULT_K_GRID", "DEFAULT_PANELS", "DLM", "cache_folder", "dlm_gaf", "symmetric_aic"]

log = logging.getLogger(__name__)

#: Default ``(chordwise, spanwise)`` boxes of the half wing (convergence study: docs/dlm.md section 6).
DEFAULT_PANELS = (12, 36)
#: Default reduced-frequency grid ``omega b_ref / V`` of the tables.
DEFAULT_K_GRID = (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.3, 1.6, 2.0)

_MEMORY: dict[str, TabulatedAero] = {}


@dataclass(frozen=True)
class DLM:
    """Settings of the doublet-lattice aerodynamics.

    Attributes
    ----------
    panels : (int, int)
        Chordwise boxes and spanwise strips of the half wing (strips clustered to the tip).
    mach : float
        Mach number, in [0, 1) (the DLM is subsonic).
    k : tuple of float
        Reduced frequencies ``omega b_ref / V`` of the table (``b_ref`` the largest semi-chord).
    cache : bool
        Keep tables on disk (and in memory).

    Examples
    --------
    >>> DLM(panels=(0, 10))
    Traceback (most recent call last):
    ...
    aerostate.errors.InvalidParameterError: panels = (0, 10) is not allowed (dlm): two integers >= 1, chordwise x spanwise boxes of the half wing (e.g. 8x24)
    """

    panels: tuple[int, int] = DEFAULT_PANELS
    mach: float = 0.0
    k: tuple[float, ...] = DEFAULT_K_GRID
    cache: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "panels", check_panels(self.panels, "dlm"))
        object.__setattr__(self, "mach", real(self.mach, "mach", "dlm", low=0.0, high=1.0, high_open=True,
                                              allowed="a Mach number in [0, 1): the doublet-lattice method is "
                                              "subsonic"))
        object.__setattr__(self, "k", reals(self.k, "k", "dlm", increasing=True, low=0.0, min_size=4))

    def describe(self) -> str:
        return f"dlm {self.panels[0]}x{self.panels[1]} Mach {self.mach:g}"


def symmetric_aic(boxes: BoxMesh, mach: float, k_per_m: float) -> np.ndarray:
    """PanelAero's ``Qjj`` of the half wing for symmetric motion of the explicitly mirrored full span.

    ``Qjj_sym = Q_RR + Q_RL`` (rows: the half wing's boxes; columns: their own normalwash and
    that of their mirror images, equal for symmetric motion). ``k_per_m`` is ``omega / U``.
    """
    from panelaero import DLM as PA_DLM, VLM as PA_VLM
    grid = full_span_grid(boxes)
    A = PA_VLM.calc_Ajj(aerogrid={key: np.copy(v) for key, v in grid.items()}, Ma=mach)[0]
    if k_per_m != 0.0:
        A = A + PA_DLM.calc_Ajj(aerogrid={key: np.copy(v) for key, v in grid.items()}, Ma=mach, k=k_per_m)
    Q = -np.linalg.inv(A)
    n = boxes.count
    return Q[:n, :n] + Q[:n, n:]


def cache_folder() -> Path:
    """Folder of the on-disk AIC tables: ``$AEROSTATE_CACHE/dlm`` or the user cache folder."""
    root = os.environ.get("AEROSTATE_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "aerostate")
    return Path(root) / "dlm"


def _key(boxes: BoxMesh, sp: Spline, settings: DLM, b_ref: float) -> str:
    h = hashlib.sha256()
    for a in (boxes.y_edges, boxes.x_le, boxes.x_te, sp.pitch, sp.plunge_w, sp.plunge_f,
              np.asarray(settings.k), np.array([settings.mach, b_ref])):
        h.update(np.ascontiguousarray(np.round(a, 12)).tobytes())
    h.update(version("panelaero").encode() + b"|table v2: Q and gust")
    return h.hexdigest()[:32]


def _read(path: Path, key: str) -> TabulatedAero | None:
    if not path.exists():
        return None
    try:
        with np.load(path) as f:
            stored, k, Q, b, gust = str(f["key"]), f["k"], f["Q"], float(f["reference_semichord"]), f["gust"]
    except (OSError, ValueError, KeyError):
        log.warning("AIC cache %s is unreadable; recomputing it", path)
        return None
    if stored != key:
        log.warning("AIC cache %s was computed for another geometry, Mach number or k-grid (key %s, expected %s); "
                    "recomputing it", path, stored[:8], key[:8])
        return None
    return TabulatedAero(k=k, Q=Q, reference_semichord=b, source="", gust=gust)


def dlm_gaf(wing: Wing, settings: DLM | None = None) -> TabulatedAero:
    """Doublet-lattice ``Q(k)`` of a wing on its free FE DOF (symmetric half wing, per dynamic pressure).

    Parameters
    ----------
    wing : Wing
    settings : DLM, optional
        Panels, Mach number, k-grid, caching (default ``DLM()``).

    Returns
    -------
    TabulatedAero
        With ``reference_semichord`` the largest semi-chord of the wing.
    """
    settings = settings or DLM()
    if not isinstance(settings, DLM):
        raise InvalidParameterError("aero", settings, "'strip', 'dlm', an aerostate.aero.dlm.DLM or a "
                                    "TabulatedAero", "dlm")
    boxes = box_mesh(wing, settings.panels)
    sp = spline(wing, boxes)
    b_ref = max(s.semichord for s in wing.sections)
    key = _key(boxes, sp, settings, b_ref)
    source = f"{settings.describe()} ({boxes.count} boxes per half wing)"
    if settings.cache and key in _MEMORY:
        return _MEMORY[key]
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in wing.name)
    path = cache_folder() / f"{safe}-{settings.panels[0]}x{settings.panels[1]}-M{settings.mach:.4f}.npz"
    table = _read(path, key) if settings.cache else None
    if table is None:
        t0 = time.perf_counter()
        n = sp.pitch.shape[1]
        Q = np.empty((len(settings.k), n, n), dtype=complex)
        gust = np.empty((len(settings.k), n), dtype=complex)
        for i, k in enumerate(settings.k):
            W = sp.pitch + 1j * (k / b_ref) * sp.plunge_w
            aic = symmetric_aic(boxes, settings.mach, k / b_ref)
            Q[i] = -sp.plunge_f.T @ (boxes.area[:, None] * (aic @ W))
            gust[i] = -sp.plunge_f.T @ (boxes.area * aic.sum(axis=1))   # uniform upwash w = w_g / V
        log.info("%s: %d reduced frequencies in %.1f s", source, len(settings.k), time.perf_counter() - t0)
        table = TabulatedAero(k=np.asarray(settings.k), Q=Q, reference_semichord=b_ref, source=source, gust=gust)
        if settings.cache:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(".tmp.npz")
            np.savez(tmp, key=key, k=table.k, Q=table.Q, reference_semichord=b_ref, gust=gust)
            os.replace(tmp, path)
    table = TabulatedAero(k=table.k, Q=table.Q, reference_semichord=b_ref, source=source, gust=table.gust)
    if settings.cache:
        _MEMORY[key] = table
    return table
