"""σz by a least squares in the vertical plane through the Earth's centre: the tests' oracle for the sphere.

Written from the sensors' positions on their circles (radius R + H) and the rays to the point, nothing of
`planner_gui.core.sphere` or `core.images`: each image's range, across-track and vertical navigation errors
are projected on its ray, the point's (x, z) solved, and the variance of z returned.
"""

from __future__ import annotations

import math

import numpy as np


def earth_centred_sigma_z2(arcs, heights, radius: float, sigmas) -> float:
    """σz² of images from lines at signed ground arcs ``arcs`` (m) from the point and ``heights`` above its
    sphere of ``radius``, with ``sigmas`` = (σR, σ across, σ vertical) in metres."""
    sr, sa, sv = sigmas
    point = np.array([0.0, radius])
    rows, variances = [], []
    for arc, height in zip(arcs, heights):
        gamma = -arc / radius  # the sensor on the side opposite the point's offset from it
        sensor = (radius + height) * np.array([math.sin(gamma), math.cos(gamma)])
        ray = (sensor - point) / np.linalg.norm(sensor - point)
        up = sensor / np.linalg.norm(sensor)
        across = np.array([up[1], -up[0]])
        rows.append(-ray)
        variances.append(sr**2 + (ray @ across) ** 2 * sa**2 + (ray @ up) ** 2 * sv**2)
    design = np.array(rows)
    return float(np.linalg.inv(design.T @ np.diag(1 / np.array(variances)) @ design)[1, 1])
