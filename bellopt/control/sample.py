"""A reproducible plant sample for evaluating the controller (until the shared sampler lands).

Corners of the three most influential ranges (delivered torque gain, bearing
damping, yoke offset; the others nominal), then scrambled Sobol points over
all six ranges of the default uncertainty set, and the nominal plant first.
"""
from __future__ import annotations

import itertools

from scipy.stats import qmc

from ._plant import Plant

__all__ = ["DEFAULT_RANGES", "sample_plants"]

#: Default uncertainty set: relative half-ranges, ``lr`` absolute (m).
DEFAULT_RANGES = {"torque_gain": 0.05, "D_b": 0.2, "D_c": 0.2, "k": 0.2, "B_b": 0.03, "lr": 0.01}
_CORNERS = ("torque_gain", "D_b", "lr")


def _plant(bell, lr, u: dict, label: str) -> Plant:
    changes = {n: getattr(bell, n) * (1 + DEFAULT_RANGES[n] * u.get(n, 0.0))
               for n in ("D_b", "D_c", "k", "B_b")}
    return Plant(bell=bell.replace(**changes), lr=lr + DEFAULT_RANGES["lr"] * u.get("lr", 0.0),
                 torque_gain=1.0 + DEFAULT_RANGES["torque_gain"] * u.get("torque_gain", 0.0),
                 label=label)


def sample_plants(bell, lr: float, *, n_sobol: int = 8, seed: int = 0) -> list:
    """Nominal plant, the 8 corners and ``n_sobol`` Sobol plants (reproducible from ``seed``).

    Parameters
    ----------
    bell : Bell
    lr : float
        Nominal yoke offset, m.
    n_sobol : int
        Sobol points (a power of two keeps the sequence balanced).
    seed : int

    Returns
    -------
    list of Plant
    """
    out = [_plant(bell, lr, {}, "nominal")]
    for signs in itertools.product((-1, 1), repeat=len(_CORNERS)):
        u = dict(zip(_CORNERS, signs))
        out.append(_plant(bell, lr, u, "corner " + " ".join(
            f"{n}{'+' if s > 0 else '-'}" for n, s in u.items())))
    if n_sobol:
        names = list(DEFAULT_RANGES)
        pts = qmc.Sobol(d=len(names), scramble=True, seed=seed).random(n_sobol) * 2 - 1
        for i, row in enumerate(pts):
            out.append(_plant(bell, lr, dict(zip(names, row)), f"sobol {i}"))
    return out
