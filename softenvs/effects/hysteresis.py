"""hysteresis: dry friction in the bending hinges, as a vector Prandtl-Ishlinskii operator.

Quasi-statically, a linear spring k with Coulomb friction f in its joint settles where
|k q - tau| <= f: the deflection follows tau/k through a *play* of half-width f/k. For a segment
bending in two directions with isotropic friction the play is a disc in the plane of the bending
moment, which is why this operator acts on each segment's 2D moment vector m = sum_j p_j d_j
(bar, d_j: chamber directions) rather than on each chamber's pressure: seed 000 Fig. 2 (right)
shows two pressure paths to the same P = (1.6, 1.6, 0) ending at different tips, which per-chamber
operators cannot produce (both chambers would be on their loading branch on both paths), while a
vector play does. A sum of ``n_plays`` plays with radii width*(i/n) and equal weights smooths the
loop's corners like the seed's loops; seed 004's h_q = 2.6-6.7 % of the range corresponds to
width = 0.05-0.13 bar over 2 bar. The effective moment is realised as pressure deltas that sum to
zero over the segment's chambers, so pressure stiffening is unaffected. Loop area grows with width
and vanishes at zero.

The elastomer of each chamber wall adds a hysteresis of its own (seed 004 measures a different
h_q per chamber): ``chamber_width_bar`` runs the same sum of plays on each chamber's pressure
before the bending friction, with ``chamber_share`` of the response going through the plays and
the rest directly (the linear term of the Prandtl-Ishlinskii operator; it gives the stiffer
initial slope after a reversal that Bouc-Wen-like materials show). All are fitted.
"""

from __future__ import annotations

import numpy as np

from .base import Effect, Param, register


@register
class Hysteresis(Effect):
    name = "hysteresis"
    params = (
        Param("width_bar", "bar", [0.12], 0.0, 1.0,
              "bending friction: half-width of the outermost vector play, per segment",
              fit_start=[0.05]),
        Param("chamber_width_bar", "bar", [0.0], 0.0, 1.0,
              "chamber-wall hysteresis: half-width of the outermost play on each chamber's "
              "pressure, per segment", fit_start=[0.05]),
        Param("chamber_share", "1", [1.0], 0.0, 1.0,
              "share of each chamber's response that goes through its plays; the rest follows "
              "the pressure at once (the linear term of a Prandtl-Ishlinskii operator)",
              fit_start=[0.5]),
        Param("chamber_width_scale", "1", [1.0], 0.0, 5.0,
              "relative chamber-wall play width of each chamber (seed 004 measures h_q = "
              "3.82 / 6.70 / 2.63 %); configuration: the fit scales the segment's width",
              fit=False),
    )
    n_plays = 4

    def param_shape(self, p):
        ns = self.robot.n_segments
        return (3 * ns,) if p.name == "chamber_width_scale" else (ns,)

    def reset(self, rng):
        ns = self.robot.n_segments
        self._m = np.zeros((ns, self.n_plays, 2))  # vector play outputs, bar
        self._c = np.zeros((3 * ns, self.n_plays))  # chamber play outputs, bar
        self._frac = (np.arange(self.n_plays) + 1) / self.n_plays
        self._dirs = [self.robot.chamber_directions(s) for s in range(ns)]

    def on_apply(self, u):
        u = np.array(u, float)
        wc = np.repeat(self["chamber_width_bar"], 3) * self["chamber_width_scale"]
        if np.any(wc > 0):  # scalar plays per chamber: y = clip(y, u - r, u + r)
            r = wc[:, None] * self._frac[None, :]
            self._c = np.clip(self._c, u[:, None] - r, u[:, None] + r)
            a = np.repeat(self["chamber_share"], 3)
            u = (1 - a) * u + a * self._c.mean(axis=1)
        out = u.copy()
        w = self["width_bar"]
        for s, D in enumerate(self._dirs):
            p = u[3 * s:3 * s + 3]
            m = D.T @ p  # moment vector in bar units
            acc = np.zeros(2)
            for i in range(self.n_plays):
                r = w[s] * (i + 1) / self.n_plays
                diff = m - self._m[s, i]
                n = np.hypot(diff[0], diff[1])
                if n > r:
                    self._m[s, i] += diff * (1 - r / n)
                acc += self._m[s, i]
            m_eff = acc / self.n_plays
            out[3 * s:3 * s + 3] = p + (2.0 / 3.0) * D @ (m_eff - m)
        return out

    def state(self):
        return {"play_moment_bar": self._m.mean(axis=1).tolist()}
