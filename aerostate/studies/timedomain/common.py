"""Shared pieces of the time-domain study's measures: the frozen-time boundary of a schedule."""

from __future__ import annotations

from ...timedomain.boundary import norm_boundaries
from ...timedomain.norms import frozen_mean_growth
from .config import TimeDomainConfig

__all__ = ["frozen_boundary"]


def frozen_boundary(fam, sched, ref, v0: float, cfg: TimeDomainConfig, span: float, points: int):
    """The frozen-time boundary of a schedule (mean frozen real part of the tracked root = 0), no simulation."""
    return norm_boundaries(lambda V: frozen_mean_growth(fam, V, sched, ref, cfg.density, points, span),
                           lambda g: {"frozen": g[0]}, {"frozen": v0}, v0, xtol=cfg.xtol, spread=0.01)
