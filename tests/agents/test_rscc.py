"""RSCC (eqs. 4-8) on a simulated two-segment robot with crosstalk."""

import numpy as np
import pytest

from softenvs.agents.seed000.bench import execute, make_env, make_sim, reachable_targets
from softenvs.agents.seed000 import RSCC
from softenvs.replay import synth
from fixtures_seed000 import logs2  # noqa: F401  (pytest fixtures)

CROSSTALK = {"crosstalk": {"p2d": [0.3, 0.1], "d2p": [0.3, -0.1]}}
ENV = "SoftPneumatic2Seg-v0"


@pytest.fixture(scope="module")
def trained():
    sim = make_sim(2, CROSSTALK)
    logs = [synth(sim, ENV, 300, seed=1, segments=[0]),
            synth(sim, ENV, 300, seed=2, segments=[1])]
    fast = {"lr": 1e-2, "hidden_size": 32}
    rscc = RSCC(m=2, H=4, epochs=300, ik_params=fast, xt_params=fast, verbose=False,
                random_state=0).fit(logs)
    targets = rscc.to_rel(reachable_targets(make_sim(2, CROSSTALK), 20, seed=7)[:, 1])
    return rscc, targets


def test_four_iterations_follow_eq8(trained):
    rscc, targets = trained
    Q, info = rscc.predict_path(targets[:6], return_info=True)
    assert Q.shape == (6, 6) and np.all((Q >= 0) & (Q <= 1.8))
    assert info["q"].shape == (6, 5, 6)  # h = 0..H with H = 4
    np.testing.assert_allclose(info["q"][:, -1], Q)
    Z = info["Z"]
    np.testing.assert_allclose(info["targets"][:, 0], Z)
    for h in range(1, 5):  # (x, y)^(h) = (x, y)^(0) - eta^(h-1)
        np.testing.assert_allclose(info["targets"][:, h], Z - info["eta"][:, h - 1])
    # eq. (6) output drives eq. (5) to the targets
    np.testing.assert_allclose(rscc.cc_solver().tip(Z), targets[:6], atol=0.01)
    # later iterations change the commands less and less (the paper's convergence criterion)
    steps = np.abs(np.diff(info["q"], axis=1)).max(axis=(0, 2))
    assert steps[-1] < steps[0]
    # H = 0 is no correction: the per-segment IK models on the optimiser's targets
    Q0 = rscc.predict_path(targets[:6], H=0)
    np.testing.assert_allclose(Q0[0], info["q"][0, 0], atol=1e-12)
    np.testing.assert_allclose(Q0, np.c_[rscc.ik1_.predict_path(Z[:, :2]),
                                         rscc.ik2_.predict_path(Z[:, 2:])], atol=1e-6)  # float32


def test_correction_removes_most_crosstalk_induced_error(trained):
    rscc, targets = trained
    Z = rscc.segment_targets(targets)
    Q0, Q4 = rscc.predict_path(z=Z, H=0), rscc.predict_path(z=Z, H=4)
    with_xt = make_env(ENV, CROSSTALK)
    without = make_env(ENV, None)
    ref = execute(without, Q0)  # what the uncorrected commands do without crosstalk
    dev0 = np.linalg.norm(execute(with_xt, Q0) - ref, axis=-1)  # crosstalk-induced error
    dev4 = np.linalg.norm(execute(with_xt, Q4) - ref, axis=-1)
    for seg in (0, 1):
        assert np.sqrt(np.mean(dev0[:, seg] ** 2)) > 0.2  # mm: crosstalk matters here
        assert np.sqrt(np.mean(dev4[:, seg] ** 2)) < 0.5 * np.sqrt(np.mean(dev0[:, seg] ** 2))
    # and the distal tip error against the targets falls
    rest = rscc.rest_["distal_tip"][:2]
    e0 = np.linalg.norm(execute(with_xt, Q0)[:, 1, :2] - rest - targets, axis=1)
    e4 = np.linalg.norm(execute(with_xt, Q4)[:, 1, :2] - rest - targets, axis=1)
    assert np.sqrt(np.mean(e4 ** 2)) < 0.85 * np.sqrt(np.mean(e0 ** 2))


def test_crosstalk_models_predict_the_offsets(trained):
    rscc, _ = trained
    sim = make_sim(2, CROSSTALK)
    held_out = synth(sim, ENV, 40, seed=11, segments=[0])  # proximal only: eta_2 on the distal
    W, Y, _, _ = rscc.xt2_._dataset([held_out])
    rmse = np.sqrt(np.mean(np.sum((rscc.xt2_.predict(W) - Y) ** 2, axis=1)))
    spread = np.sqrt(np.mean(np.sum((Y - Y.mean(axis=0)) ** 2, axis=1)))
    assert rmse < 0.5 * spread


def test_fit_needs_single_segment_logs(logs2):
    with pytest.raises(ValueError, match="proximal-only"):
        RSCC(epochs=1, verbose=False).fit([logs2[2]])


# ---------------------------------------------------------------- fast path (latency)
def _J(cc, Z, pd):
    """Eq. (6)'s objective with the default tie-break (z_ref = 0), mm^2."""
    x, y = cc.geometry.distal_tip_xy(*Z)
    w = cc.reg * np.repeat(cc.reg_weights, 2)
    return (x - pd[0]) ** 2 + (y - pd[1]) ** 2 + float(w @ (Z * Z))


def test_tip_jacobian_is_the_derivative_of_eq5():
    from softenvs.agents.seed000.cc import Geometry

    g, rng = Geometry(), np.random.default_rng(3)
    # the straight proximal (r1 = 0, the analytic limit) needs a wider difference step: the
    # scalar eq. (5) loses ~1e-6 relative precision at bends below ~1e-5 rad
    for Z, h in [(z, 1e-4) for z in rng.uniform(-4, 4, (20, 4))] + [
            (np.array([0.0, 0.0, 1.0, -0.5]), 1e-2)]:
        x, y, G = g.distal_tip_xy_jac(*Z)
        assert (x, y) == pytest.approx(g.distal_tip_xy(*Z), abs=1e-12)
        N = np.empty((2, 4))
        for j in range(4):
            e = np.eye(4)[j] * h
            N[:, j] = (np.subtract(g.distal_tip_xy(*(Z + e)), g.distal_tip_xy(*(Z - e)))
                       / (2 * h))
        np.testing.assert_allclose(G, N, atol=1e-7 if h < 1e-3 else 1e-5)


def test_newton_eq6_equals_slsqp_and_keeps_the_constraints(trained):
    rscc, targets = trained
    fast, ref = rscc.cc_solver("newton"), rscc.cc_solver("slsqp")
    far = np.array([[40.0, 0.0]])  # beyond theta_max: the constraints are active
    path = np.r_[targets, far, targets[:3]]
    prev_f = prev_r = None
    n_newton = 0
    for i, pd in enumerate(path):
        a, b = fast.solve(pd, z0=prev_f), ref.solve(pd, z0=prev_r)
        prev_f, prev_r = a.Z, b.Z
        assert fast.satisfied(a.Z, pd) and ref.satisfied(b.Z, pd)
        # same optimum to SLSQP's own tolerance; Newton's objective is never worse (where the
        # fast solver hands over to SLSQP, the two runs differ only by their warm starts)
        np.testing.assert_allclose(a.Z, b.Z, atol=2e-3)
        if a.method == "newton":
            assert _J(fast, a.Z, pd) <= _J(fast, b.Z, pd) + 1e-10
        else:
            assert _J(fast, a.Z, pd) == pytest.approx(_J(fast, b.Z, pd), rel=1e-8)
        inside = (np.sum(b.Z[:2] ** 2) < 0.999 * fast.r_max[0] ** 2
                  and np.sum(b.Z[2:] ** 2) < 0.999 * fast.r_max[1] ** 2)
        assert a.method == ("newton" if inside else "slsqp")  # SLSQP keeps active constraints
        assert inside or i == len(targets) or a.residual < 0.01
        n_newton += a.method == "newton"
    assert n_newton >= len(targets)  # the fast solver handles the reachable interior
    far_sol = fast.solve(far[0])
    assert max(np.sum(far_sol.Z[:2] ** 2) / fast.r_max[0] ** 2,
               np.sum(far_sol.Z[2:] ** 2) / fast.r_max[1] ** 2) > 1 - 1e-6  # on a boundary


def test_numpy_lstm_equals_torch(trained):
    rscc, _ = trained
    ik, xt = rscc._numpy_models()
    rng = np.random.default_rng(5)
    W = rng.normal(size=(2, 16, 3, 8))
    ref = np.stack([rscc.ik1_.predict(W[0]), rscc.ik2_.predict(W[1])])
    np.testing.assert_allclose(ik.forward(W), ref, atol=1e-5)
    # history once + newest step = the whole window
    np.testing.assert_allclose(ik.last(W[:, 0, -1], ik.prefix(W[:, 0, :-1])), ref[:, 0],
                               atol=1e-5)
    Wq = rng.uniform(0, 1.8, size=(2, 16, 3, 3))
    ref = np.stack([rscc.xt1_.predict(Wq[0]), rscc.xt2_.predict(Wq[1])])
    np.testing.assert_allclose(xt.forward(Wq), ref, atol=1e-5)


def test_fast_rscc_equals_reference(trained):
    """Same targets -> same pressures: numpy nets + Newton vs torch nets + SLSQP (the original
    implementation), through the online stream with full histories (12 commands > m + 1)."""
    rscc, targets = trained
    Qf, If = rscc.predict_path(targets[:12], return_info=True)
    Qr, Ir = rscc.predict_path(targets[:12], return_info=True, backend="torch")
    np.testing.assert_allclose(If["Z"], Ir["Z"], atol=2e-3)  # mm (SLSQP's tolerance)
    np.testing.assert_allclose(Qf, Qr, atol=2e-3)  # bar
    # on identical segment targets only float32 rounding separates the two
    Qf, If = rscc.predict_path(z=Ir["Z"], return_info=True)
    for k in ("targets", "q", "eta"):
        np.testing.assert_allclose(If[k], Ir[k], atol=1e-5)
    with pytest.raises(ValueError, match="backend must be"):
        rscc.stream(backend="jax")
    st_f, st_r = rscc.stream(), rscc.stream(backend="torch")
    for pd in targets[:5]:
        np.testing.assert_allclose(st_f.command(pd)["q_final"], st_r.command(pd)["q_final"],
                                   atol=2e-3)
