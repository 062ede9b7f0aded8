"""Scene builders: functions that return a :class:`pdnet.Body`."""
from .basic import block, plate, fibre, add_strips, linear_profile

__all__ = ["block", "plate", "fibre", "add_strips", "linear_profile"]
