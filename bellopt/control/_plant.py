"""The plant the controller runs on: :class:`bellopt.robust.Plant` (one definition)."""
from ..robust.uncertainty import Plant

__all__ = ["Plant"]
