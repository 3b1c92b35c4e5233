"""A stand-in for the robustness package's plant (same four fields)."""
from __future__ import annotations

from dataclasses import dataclass

from ..params import Bell

__all__ = ["Plant"]


@dataclass(frozen=True)
class Plant:
    """The bell that is really there.

    Attributes
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.
    torque_gain : float
        Delivered torque per commanded torque (every amplitude, ``T`` included).
    label : str
        A name for tables.
    """

    bell: Bell
    lr: float
    torque_gain: float = 1.0
    label: str = "plant"
