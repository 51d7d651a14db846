"""Doublet-lattice generalised aerodynamic forces through PanelAero (docs/dlm.md).

``Q(k) = -S_f' diag(A) Qjj(k) (S_a + i (k / b_ref) S_w)`` on the free FE DOF, per dynamic
pressure, where ``Qjj = -(A_VLM + A_DLM)^-1`` is PanelAero's box AIC (``Delta cp = Qjj w``)
at its reduced frequency ``omega / U`` in 1/m (hence ``k / b_ref``), reduced to the
symmetric motion of the explicitly mirrored full span, and ``S_a``, ``S_w``, ``S_f`` are
the splines of :mod:`aerostate.aero.boxes` (pitch, plunge at 3/4 chord, plunge at 1/4
chord; plunge positive down, so the lift ``q_dyn A Delta cp`` (up) does the virtual work
``-S_f' (...)``). ``k = 0`` is PanelAero's steady VLM.

The tables are cached in memory and on disk (``AEROSTATE_CACHE`` or the user cache
folder, ``aerostate/dlm``), one file per span, panels and Mach number. The file carries
the key of its planform (a hash of the box geometry, the Mach number, the k-grid and the
PanelAero version): a file of another geometry (another chord, say) is detected by it and
recomputed with a log line. Inside, one table per structure (spline key: elastic axes,
element counts), so the wings of a study that share a planform share the file.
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
from .tables import TabulatedAero

__all__ = ["DEFAULT_K_GRID", "DEFAULT_PANELS", "DLM", "cache_folder", "clear_memory_cache", "dlm_gaf", "symmetric_aic"]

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
    aerostate.errors.InvalidParameterError: dlm: panels = (0, 10) is not allowed; two integers >= 1, chordwise x spanwise boxes of the half wing (e.g. 12x36)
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


def clear_memory_cache() -> None:
    """Forget the tables kept in memory (the disk cache stays)."""
    _MEMORY.clear()


def cache_folder() -> Path:
    """Folder of the on-disk AIC tables: ``$AEROSTATE_CACHE/dlm`` or the user cache folder."""
    root = os.environ.get("AEROSTATE_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "aerostate")
    return Path(root) / "dlm"


def _hash(arrays, extra: bytes = b"") -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(np.round(np.asarray(a, dtype=float), 12)).tobytes())
    h.update(version("panelaero").encode() + b"|table v2: Q and gust" + extra)
    return h.hexdigest()[:32]


def _keys(boxes: BoxMesh, sp: Spline, settings: DLM, b_ref: float) -> tuple[str, str]:
    """``(planform, table)`` keys: the box geometry, Mach number and k-grid; and those with the spline."""
    planform = _hash((boxes.y_edges, boxes.x_le, boxes.x_te, settings.k, [settings.mach, b_ref]))
    return planform, _hash((sp.pitch, sp.plunge_w, sp.plunge_f), planform.encode())


def _read(path: Path, planform: str, key: str) -> tuple[TabulatedAero | None, dict]:
    """The cached table of ``key`` in the planform file ``path`` (None if absent), and the file's entries."""
    if not path.exists():
        return None, {}
    try:
        with np.load(path) as f:
            entries = {name: f[name] for name in f.files}
        stored = str(entries.pop("planform"))
    except (OSError, ValueError, KeyError):
        log.warning("AIC cache %s is unreadable; recomputing it", path)
        return None, {}
    if stored != planform:
        log.warning("AIC cache %s was computed for another geometry, Mach number or k-grid (key %s, expected %s); "
                    "recomputing it", path, stored[:8], planform[:8])
        return None, {}
    if f"Q_{key}" not in entries:
        log.info("AIC cache %s holds no table for this structure (elastic axes, elements; key %s); computing it",
                 path, key[:8])
        return None, entries
    return TabulatedAero(k=np.asarray(entries[f"k_{key}"]), Q=entries[f"Q_{key}"],
                         reference_semichord=float(entries[f"b_{key}"]), source="", gust=entries[f"gust_{key}"]), entries


def _write(path: Path, planform: str, key: str, table: TabulatedAero, entries: dict) -> None:
    """Add ``table`` to the planform file (atomic replace; a concurrent writer's table may be lost: recomputed)."""
    entries = dict(entries)
    entries.update({f"Q_{key}": table.Q, f"k_{key}": table.k, f"b_{key}": table.reference_semichord,
                    f"gust_{key}": table.gust})
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.stem}.tmp{os.getpid()}.npz")
    np.savez(tmp, planform=planform, **entries)
    os.replace(tmp, path)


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
    planform, key = _keys(boxes, sp, settings, b_ref)
    source = f"{settings.describe()} ({boxes.count} boxes per half wing)"
    if settings.cache and key in _MEMORY:
        return _MEMORY[key]
    span = boxes.y_edges[-1]
    path = cache_folder() / f"span{span:.4f}-{settings.panels[0]}x{settings.panels[1]}-M{settings.mach:.4f}.npz"
    table, entries = _read(path, planform, key) if settings.cache else (None, {})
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
            _write(path, planform, key, table, entries)
    table = TabulatedAero(k=table.k, Q=table.Q, reference_semichord=b_ref, source=source, gust=table.gust)
    if settings.cache:
        _MEMORY[key] = table
    return table
