"""The simulation engine: the `Plant` protocol every plant satisfies."""

from t3kr.engine.protocol import AcceptsWrench, Plant

__all__ = ["AcceptsWrench", "Plant"]
