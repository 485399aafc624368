"""Joint-space references for any robot: rest-to-rest quintic moves through waypoints.

The law lives in `t3kr.control.reference` (robot-free), where the serial arms' references
use it too; here it is offered beside the Cartesian trajectories.
"""

from t3kr.control.reference import rest_to_rest_moves

__all__ = ["rest_to_rest_moves"]
