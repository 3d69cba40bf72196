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

import math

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
    signature_text = ("residual follows the direction the command was approached from "
                      "(loading vs. unloading)")

    @classmethod
    def signature(cls, view):
        """Unit direction of the last bending-moment step, per segment."""
        return view.direction

    def param_shape(self, p):
        ns = self.robot.n_segments
        return (3 * ns,) if p.name == "chamber_width_scale" else (ns,)

    def reset(self, rng):
        ns = self.robot.n_segments
        self._m = [[[0.0, 0.0] for _ in range(self.n_plays)] for _ in range(ns)]  # plays, bar
        self._c = [[0.0] * self.n_plays for _ in range(3 * ns)]  # chamber play outputs, bar
        self._fracl = ((np.arange(self.n_plays) + 1) / self.n_plays).tolist()
        self._dirs = [self.robot.chamber_directions(s) for s in range(ns)]
        self._Dl = np.array(self._dirs, float).tolist()  # (ns, 3, 2) chamber directions

    def on_apply(self, u):
        # plays in plain floats (a few dozen scalar operations: far cheaper than numpy's per-call
        # cost on arrays this small)
        out = np.asarray(u, float).tolist()
        n = self.n_plays
        wcs, scale = self["chamber_width_bar"].tolist(), self["chamber_width_scale"].tolist()
        if any(w > 0 for w in wcs):  # scalar plays per chamber: y = clip(y, u - r, u + r)
            share = self["chamber_share"].tolist()
            for j, (x, ys) in enumerate(zip(out, self._c)):
                wc, a = wcs[j // 3] * scale[j], share[j // 3]
                acc = 0.0
                for i in range(n):
                    r = wc * self._fracl[i]
                    y = min(max(ys[i], x - r), x + r)
                    ys[i] = y
                    acc += y
                out[j] = (1 - a) * x + a * (acc / n)
        for s, (w, plays, D) in enumerate(zip(self["width_bar"].tolist(), self._m, self._Dl)):
            p = out[3 * s:3 * s + 3]
            mx = D[0][0] * p[0] + D[1][0] * p[1] + D[2][0] * p[2]  # moment D^T p, bar units
            my = D[0][1] * p[0] + D[1][1] * p[1] + D[2][1] * p[2]
            ax = ay = 0.0
            for i, pl in enumerate(plays):
                r = w * (i + 1) / n
                dx, dy = mx - pl[0], my - pl[1]
                d = math.hypot(dx, dy)
                if d > r:
                    c = 1 - r / d
                    pl[0] += dx * c
                    pl[1] += dy * c
                ax += pl[0]
                ay += pl[1]
            ex, ey = (2.0 / 3.0) * (ax / n - mx), (2.0 / 3.0) * (ay / n - my)
            for j in range(3):  # p + (2/3) D (m_eff - m)
                out[3 * s + j] = p[j] + (D[j][0] * ex + D[j][1] * ey)
        return np.array(out)

    def state(self):
        n = self.n_plays  # the mean moment of each segment's plays, in plain floats
        return {"play_moment_bar": [[sum(p[0] for p in plays) / n, sum(p[1] for p in plays) / n]
                                    for plays in self._m]}
