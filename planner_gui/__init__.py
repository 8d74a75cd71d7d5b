"""Stereo Radar Flight Planner: plan and bid radar stereo mapping flights.

The error and cost model follows L. C. Graham, *Flight Planning for Stereo Radar
Mapping*, Photogrammetric Engineering and Remote Sensing 41(9), 1975, pp. 1131-1138.
"""

__version__ = "0.1.0"
