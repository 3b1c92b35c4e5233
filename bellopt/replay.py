"""A launch replayed from rest and judged: :func:`replay` and its result :class:`Replay`.

Below both the launch optimiser (which validates its schedules with it) and the
robustness evaluation (which replays launches on sampled plants).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .classify import DEFAULT_AT, classify
from .sim.simulator import Simulator

__all__ = ["Replay", "replay"]


@dataclass(frozen=True)
class Replay:
    """A schedule replayed from rest and judged at 2 minutes and settled.

    Attributes
    ----------
    status : str
        The simulation's status (``"ok"`` or why it stopped).
    transient_time : float
        The classifier's transient time, s (NaN if the end is not periodic).
    scheme_2min, scheme_settled : str
        Perceived at ``t_perceived`` and settled at ``t_settle``.
    period : float
        Settled period, s.
    result : SimulationResult
        The run.
    """

    status: str
    transient_time: float
    scheme_2min: str
    scheme_settled: str
    period: float
    result: object = field(repr=False, default=None)

    def to_dict(self) -> dict:
        """The judgement without the run."""
        return {"status": self.status, "transient_time": self.transient_time,
                "scheme_2min": self.scheme_2min, "scheme_settled": self.scheme_settled,
                "period": self.period}


def replay(bell, *, lr, torque, schedule, t_settle: float = DEFAULT_AT["settled"],
           t_perceived: float = DEFAULT_AT["perceived"]):
    """Simulate from rest; classify at ``t_perceived`` (perceived) and at ``t_settle`` (settled).

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.
    torque : float
        Torque amplitude ``T``, N m.
    schedule : Schedule
        The launch.
    t_settle : float
        Length of the run, s (the settled judgement at its end).
    t_perceived : float
        Time of the perceived judgement, s.

    Returns
    -------
    Replay
    """
    sim = Simulator(bell, lr=lr, torque=torque, launch=schedule)
    sim.advance(t_perceived)
    c2 = classify(sim.result(), judge="perceived")
    sim.advance(t_settle)
    res = sim.result()
    c = classify(res)
    return Replay(status=res.status, transient_time=c.transient_time, scheme_2min=c2.scheme,
                  scheme_settled=c.scheme, period=c.period, result=res)
