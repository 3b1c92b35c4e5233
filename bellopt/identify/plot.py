"""Figure of an identification (consumes an :class:`~bellopt.identify.IdentifyResult`)."""
from __future__ import annotations

import numpy as np

__all__ = ["plot_fit"]


def plot_fit(res, *, fig=None):
    """The recording against the identified model, with the residuals.

    Parameters
    ----------
    res : IdentifyResult
    fig : matplotlib.figure.Figure, optional
        The figure to draw on (e.g. one from pyplot, to be shown); default a new one.

    Returns
    -------
    matplotlib.figure.Figure
        Top: recorded and model angle, degrees, and the strikes; bottom: the
        angle residual (model minus recording), degrees.
    """
    from matplotlib.figure import Figure

    rec = res.recording
    if fig is None:
        fig = Figure(figsize=(9, 6), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    ax1.plot(rec.t, np.degrees(rec.angle), ".", ms=1.5, color="0.4", label="recording")
    ax1.plot(res.model_t, np.degrees(res.model_angle), lw=0.8, color="C0",
             label="identified model")
    if len(rec.strikes):
        ax1.plot(rec.strikes, np.zeros(len(rec.strikes)), "|", ms=8, color="C3",
                 label="strikes heard")
        ax1.plot(res.model_strikes, np.zeros(len(res.model_strikes)), "_", ms=6, color="C1",
                 label="model strikes")
    ax1.set_ylabel("bell angle, deg")
    ax1.set_title(f"{rec.source}: {res.status}; fitted {', '.join(res.fitted) or 'nothing'}",
                  fontsize=9)
    ax1.legend(fontsize=8, loc="upper right")
    ax2.plot(res.model_t, np.degrees(res.model_angle - rec.angle), ".", ms=1.5, color="C0")
    ax2.axhline(0.0, color="k", lw=0.6)
    ax2.set_ylabel("model - recording, deg")
    ax2.set_xlabel("t, s")
    r = res.residual
    ax2.set_title(f"RMS {r['angle_rms_deg']:.3g} deg"
                  + (f"; strikes {1e3 * r['strike_rms']:.3g} ms RMS" if r.get("strike_rms")
                     else ""), fontsize=8)
    return fig
