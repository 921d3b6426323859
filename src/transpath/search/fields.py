"""The whole-grid fields the dataset's ground truth is made of, by their public names:
compiled kernels of ``search._kernels`` on flat arrays (no input checks; see
:mod:`transpath.data.groundtruth`, which checks and calls them).

* :func:`distance_field`: Dijkstra from a source (h* when the source is the goal);
* :func:`theta_field`: the any-angle (Theta*) distance of every cell from a source;
* :func:`theta_route`: the Theta* path between two cells;
* :func:`ppm_ratio`: the path probability map from the two any-angle fields.
"""

from __future__ import annotations

from transpath.search._kernels import distance_field, ppm_ratio, theta_field, theta_route

__all__ = ["distance_field", "ppm_ratio", "theta_field", "theta_route"]
