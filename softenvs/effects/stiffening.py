"""stiffening: pressure-dependent bending stiffness of the morphable chambers.

Pressurised morphable chambers bulge and tension their walls, which raises the segment's lateral
stiffness (seed 000: "tune stiffness through pressurization"; seed 004: K(q) q = u). Every hinge
of a segment gets

    K = K0 * (1 + beta * (s - ref_bar)) * r(s),    s = sum_j (p_j - preload_bar)^+   (bar)

over the segment's own chamber pressures p_j (bar), the same in every bending direction:

* ``beta_per_bar`` (fitted): relative stiffness change per bar of summed pressure;
* ``preload_bar`` (configuration, default 0): pressure a chamber must exceed to count (seed 004's
  u is measured above a 0.05 bar preload); with 0 every chamber's pressure counts as it is;
* ``ref_bar`` (configuration, default 0): the summed pressure at which K = K0, i.e. where the
  nominal stiffness was calibrated (FiberSPA's EI gives the measured 92.3 deg at 0.4 bar, so its
  ref is 0.35 bar above the preload): a beta then reshapes the curve without moving that point;
* ``shape_rel`` over ``shape_top_bar`` (configuration, default off): a measured secant-stiffness
  curve r(s), linearly interpolated on ``len(shape_rel)`` equally spaced knots over
  [0, shape_top_bar] bar (held beyond). A curve K(q) q = u measured quasi-statically for one
  chamber (seed 004 Table 2) is a one-to-one map between u and the bend q, so r(s) = K(q(s)) /
  K(q(ref)) carries the seed's strain-dependent stiffness, including the S-shape (stiff near
  straight, softest around 70 deg, stiffening again towards the maximum bend) that no linear
  law in pressure can give.

With the defaults the law is the flagship's K = K0 (1 + beta sum_j p_j).
"""

from __future__ import annotations

import numpy as np

from .base import Effect, Param, register

N_SHAPE = 15  # knots of the secant-stiffness curve r(s)


@register
class Stiffening(Effect):
    name = "stiffening"
    params = (Param("beta_per_bar", "1/bar", [0.25], -0.3, 3.0,
                    "relative stiffness increase per bar of summed chamber pressure, per segment",
                    fit_start=[0.0]),
              Param("preload_bar", "bar", 0.0, 0.0, 1.0,
                    "chamber pressure below which a chamber adds no stiffening", fit=False),
              Param("ref_bar", "bar", 0.0, 0.0, 5.0,
                    "summed pressure above the preload at which K equals the nominal K0",
                    fit=False),
              Param("shape_top_bar", "bar", 0.0, 0.0, 5.0,
                    "summed pressure of the last knot of shape_rel (0: no curve)", fit=False),
              Param("shape_rel", "1", [1.0] * N_SHAPE, 0.01, 100.0,
                    "secant stiffness K/K0 at knots equally spaced over [0, shape_top_bar]",
                    fit=False))

    signature_text = ("residual grows nonlinearly with command magnitude, the same in every "
                      "direction")
    signature_beyond = "own_commands"

    @classmethod
    def signature(cls, view):
        """Each moment times its segment's summed chamber pressure."""
        N, ns = len(view.u), view.n_segments
        return view.moments * np.abs(view.u).reshape(N, ns, 3).sum(axis=2).repeat(2, 1)

    def param_shape(self, p):
        if p.name == "beta_per_bar":
            return (self.robot.n_segments,)
        return np.shape(p.default)

    def factor(self, sums: np.ndarray) -> np.ndarray:
        """K / K0 per segment for summed pressures above the preload ``sums`` (bar)."""
        f = 1.0 + self["beta_per_bar"] * (sums - float(self["ref_bar"]))
        top = float(self["shape_top_bar"])
        if top > 0:
            f = f * np.interp(sums, np.linspace(0.0, top, N_SHAPE), self["shape_rel"])
        return f

    def update_model(self, model, p, t, base):
        seg = base["joint_segment"]
        pre = float(self["preload_bar"])
        ex = np.maximum(p - pre, 0.0) if pre > 0 else p
        ns = self.robot.n_segments
        sums = ex[:3 * ns].reshape(ns, 3).sum(axis=1)
        k = model.jnt_stiffness  # a view: scaled in place
        k *= self.factor(sums)[seg]
