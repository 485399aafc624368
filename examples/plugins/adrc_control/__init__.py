"""A controller package of one's own: linear ADRC, plugged into T3KR runs by its import path.

``adrc_control:ADRC`` follows :class:`t3kr.control.Controller` and the plug-in contract
(built as ``ADRC(model=..., **gains)``, a ``name``, a ``GAIN_SPACE`` of search bounds).
"""

from .adrc import ADRC, AdrcGains, discrete_eso_gains, eso_matrices

__all__ = ["ADRC", "AdrcGains", "discrete_eso_gains", "eso_matrices"]
