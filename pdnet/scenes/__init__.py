"""Scene builders: functions that return a :class:`pdnet.Body`."""
from .basic import block, plate, fibre, add_strips, linear_profile

__all__ = ["block", "plate", "fibre", "add_strips", "linear_profile"]
from .networks import NetworkInfo, random_network, aligned_network, centre_crack, PAPER_NETWORK

__all__ += ["NetworkInfo", "random_network", "aligned_network", "centre_crack", "PAPER_NETWORK"]
