"""Identification: a bell's parameters from a recorded swing, with their uncertainty.

Entry point :func:`identify` (a :class:`Recording` and a prior :class:`~bellopt.params.Bell`
in, an :class:`IdentifyResult` out); :func:`read_recording` reads a CSV;
:func:`write_identification` writes the identified bell, its ``[uncertainty]``
table and the report; :func:`synthetic_recording` makes the recording a :class:`Sensor`
would of a model bell. The figure is in :mod:`bellopt.identify.plot`.
"""
from .fit import FITTABLE, WHICH_RECORDING, IdentifyOptions, IdentifyResult, identify, model_angles
from .recording import Recording, read_recording
from .synthetic import ENCODER, VIDEO, Sensor, synthetic_recording

__all__ = ["ENCODER", "FITTABLE", "VIDEO", "WHICH_RECORDING", "IdentifyOptions", "IdentifyResult",
           "Recording", "Sensor", "identify", "model_angles", "read_recording", "synthetic_recording"]
