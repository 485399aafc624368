"""The simulation engine: the `Plant` protocol every plant satisfies, and its optional parts."""

from t3kr.engine.protocol import AcceptsWrench, DescribedRobot, Plant, ShowsItsRobot

__all__ = ["AcceptsWrench", "DescribedRobot", "Plant", "ShowsItsRobot"]
