"""RSCC (eqs. 4-8) on a simulated two-segment robot with crosstalk."""

import numpy as np
import pytest

from agents.bench import execute, make_env, make_sim, reachable_targets
from agents.seed000 import RSCC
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
