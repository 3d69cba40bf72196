"""Confidence intervals of a least-squares fit, from MuJoCo's system-identification toolbox.

``mujoco.sysid.calculate_intervals`` does the work (Gauss-Newton covariance from the Jacobian at
the optimum, eigen-decomposed so unidentifiable directions give infinite intervals). The public
``mujoco.sysid`` namespace imports the whole toolbox, whose ``[sysid]`` extra pulls about 230 MB
(imageio-ffmpeg, plotly) for its rollout videos and reports; softenvs needs only the optimiser
module (numpy, scipy, absl-py, colorama, tabulate, pyyaml: in the core install), so without the
extra it is imported from there.
"""

from __future__ import annotations


def calculate_intervals(residuals, J):
    """(covariance, 95 % half-widths) of the parameters; ``residuals``: list of residual arrays
    at the optimum, ``J``: their Jacobian (n_residuals, n_params)."""
    try:
        from mujoco.sysid import calculate_intervals as f
    except ImportError:  # the toolbox without its plotting extras
        from mujoco.sysid._src.optimize import calculate_intervals as f
    return f(residuals, J)
