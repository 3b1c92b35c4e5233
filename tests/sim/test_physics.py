"""Physics invariants of the simulated hybrid motion (not judged by eye)."""
import numpy as np
import pytest
import scipy.linalg

from bellopt import SimulationOptions, heart_of_lodz, simulate
from bellopt.sim.model import build_model

MODEL = build_model()


def energy(bell, lr, x):
    """Total mechanical energy at states ``x`` (n, 4), from the CasADi model."""
    p = bell.vector(lr)
    T, V = MODEL.energy.map(len(x))(np.asarray(x).T, p)
    return np.asarray(T + V).ravel()


def momentum(bell, lr, x):
    return np.asarray(MODEL.momentum.map(len(x))(np.asarray(x).T, bell.vector(lr))).ravel()


CONSERVATIVE = heart_of_lodz().replace(D_b=0.0, D_c=0.0, k=1.0)


@pytest.mark.parametrize("lr", [0.0, -0.6])
def test_energy_conserved_without_damping_and_motor(lr):
    """600 s, motor and damping off, elastic impacts: energy kept to 1e-8 relative."""
    res = simulate(CONSERVATIVE, lr=lr, torque=0.0, t_end=600.0, x0=[0.6, 0.3, 0.0, 0.0],
                   sample_rate=5.0)
    assert res.ok
    n_imp = res.events.count("impact")
    assert n_imp > 100  # the clapper does hit the bell: impacts are part of the check
    E = energy(CONSERVATIVE, lr, res.sample_x)
    E0 = energy(CONSERVATIVE, lr, res.x0[None, :])[0]
    scale = abs(E0 - energy(CONSERVATIVE, lr, np.zeros((1, 4)))[0])  # energy above rest
    assert np.max(np.abs(E - E0)) / scale < 1e-8
    imp = res.events.select("impact")
    dE = energy(CONSERVATIVE, lr, imp.x_after) - energy(CONSERVATIVE, lr, imp.x_before)
    assert np.max(np.abs(dE)) / scale < 1e-12
    assert np.all(np.abs(imp.energy_dissipated) / scale < 1e-12)


def test_impact_law_on_reference_bell():
    """At every impact: momentum about o1 kept; relative speed scales by -sqrt(k); E_d >= 0."""
    bell = heart_of_lodz()
    res = simulate(bell, t_end=600.0)
    imp = res.events.select("impact")
    assert len(imp) > 200
    H0, H1 = momentum(bell, 0.0, imp.x_before), momentum(bell, 0.0, imp.x_after)
    np.testing.assert_allclose(H1, H0, rtol=1e-12, atol=1e-12)
    rel0 = imp.x_before[:, 3] - imp.x_before[:, 2]
    rel1 = imp.x_after[:, 3] - imp.x_after[:, 2]
    np.testing.assert_allclose(rel1, -np.sqrt(bell.k) * rel0, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(imp.x_after[:, :2], imp.x_before[:, :2])
    # The impacts happen on the contact line, on the logged side.
    r = imp.x_before[:, 1] - imp.x_before[:, 0]
    np.testing.assert_allclose(r, imp.side * bell.alpha, atol=1e-9)
    # E_d is the kinetic energy drop (model energy), and positive.
    Ed = energy(bell, 0.0, imp.x_before) - energy(bell, 0.0, imp.x_after)
    np.testing.assert_allclose(imp.energy_dissipated, Ed, rtol=1e-9, atol=1e-9)
    assert np.all(imp.energy_dissipated > 0)


@pytest.mark.parametrize("lr,torque", [(0.0, 229.6), (-0.8, 412.5), (0.2, 229.6)])
def test_mirror_symmetry(lr, torque):
    """Starting in the opposite direction gives the mirror image of the run."""
    eps = 1e-9
    a = simulate(lr=lr, torque=torque, t_end=300.0, x0=[0, 0, eps, 0])
    b = simulate(lr=lr, torque=torque, t_end=300.0, x0=[0, 0, -eps, 0])
    ia, ib = a.impacts, b.impacts
    assert len(ia) == len(ib) > 10
    np.testing.assert_allclose(ib.t, ia.t, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(ib.side, -ia.side)
    np.testing.assert_allclose(ib.x_before, -ia.x_before, atol=1e-8)
    np.testing.assert_allclose(b.x, -a.x, atol=1e-7)


@pytest.mark.parametrize("lr", [0.0, -0.5, -1.2])
def test_small_amplitude_periods_match_linearised_modes(lr):
    """Small oscillations: the period of each normal mode is 2 pi / omega of (K, M)."""
    bell = CONSERVATIVE
    e = bell.with_yoke(lr)
    Mq = np.array([[e.B_b + e.m * e.l_c ** 2, e.m * e.l_c * e.l], [e.m * e.l_c * e.l, e.B_c]])
    Kq = np.diag([(e.M * e.L + e.m * e.l_c) * e.g, e.m * e.g * e.l])
    w2, modes = scipy.linalg.eigh(Kq, Mq)
    for omega2, v in zip(w2, modes.T):
        v = v / np.max(np.abs(v)) * 1e-4
        res = simulate(bell, lr=lr, torque=0.0, t_end=60.0, x0=[v[0], v[1], 0, 0])
        turns = res.events.select("clapper_turn").t
        period = 2 * np.mean(np.diff(turns))
        assert period == pytest.approx(2 * np.pi / np.sqrt(omega2), rel=1e-6)


def test_sticking_records_stick_and_release_with_force_sign_change():
    """lr = 0.2: bounces end in sticking; the contact torque changes sign at release."""
    bell = heart_of_lodz()
    res = simulate(bell, lr=0.2, torque=229.6, t_end=200.0, sample_rate=100.0)
    ev = res.events
    assert ev.count("stick") > 5 and ev.count("release") > 5
    stuck_rhs = MODEL.stuck_rhs
    p = bell.vector(0.2)
    kinds = [ev.kind[i] for i in range(len(ev))]
    from bellopt.sim.events import EVENT_KINDS
    stick, release = EVENT_KINDS.index("stick"), EVENT_KINDS.index("release")
    checked = 0
    for i in np.flatnonzero(ev.kind == release):
        j = max(k for k in range(i) if kinds[k] == stick)   # the stick it ends
        sigma = ev.side[i]
        assert ev.side[j] == sigma
        # During the stuck phase the clapper rests on the contact line and presses.
        mask = (res.sample_t > ev.t[j] + 1e-6) & (res.sample_t < ev.t[i] - 1e-6)
        xs = res.sample_x[mask]
        assert len(xs) > 2
        np.testing.assert_allclose(xs[:, 1] - xs[:, 0], sigma * bell.alpha, atol=1e-9)
        np.testing.assert_allclose(xs[:, 3], xs[:, 2], atol=1e-9)
        lam = [float(stuck_rhs(x, p, 0.0, sigma)[1]) for x in xs]
        assert min(lam) > 0
        # At release the contact torque crosses zero: positive just before, and
        # continuing the stuck motion a little further it would be negative.
        x_rel = ev.x_before[i]
        lam_rel = float(stuck_rhs(x_rel, p, 0.0, sigma)[1])
        assert abs(lam_rel) < 1e-6 * max(lam)
        xd = np.asarray(stuck_rhs(x_rel, p, 0.0, sigma)[0]).ravel()
        lam_after = float(stuck_rhs(x_rel + 1e-4 * xd, p, 0.0, sigma)[1])
        assert lam_after < 0
        checked += 1
    assert checked > 5


def test_zeno_bounces_end_in_sticking_not_a_loop():
    """A bounce sequence ends in a stick after a few impacts of shrinking speed."""
    res = simulate(lr=0.2, torque=229.6, t_end=120.0)
    ev = res.events
    i = int(np.flatnonzero(ev.kind == 1)[0])  # the first stick
    rel = np.abs(ev.x_before[:i + 1, 3] - ev.x_before[:i + 1, 2])
    seq = [k for k in range(i, -1, -1) if ev.kind[k] in (0, 1)][:4]
    speeds = rel[seq]
    assert np.all(np.diff(speeds) > 0)   # going back in time, bounces were faster
    assert res.ok


@pytest.mark.parametrize("lr,torque", [(0.0, 229.6), (-1.2, 600.0), (0.2, 229.6)])
def test_convergence_under_tighter_tolerances(lr, torque):
    """Impact times move by less than 1e-8 s when the tolerances tighten 1000-fold
    (more only for grazing impacts, by the position error over the approach speed).

    (Some cells, e.g. lr = -0.6 m, T = 412.5 N m, have a chaotic transient in which
    any perturbation grows 15-fold every 9 s; they are not used here.)
    """
    a = simulate(lr=lr, torque=torque, t_end=120.0)
    b = simulate(lr=lr, torque=torque, t_end=120.0, options=SimulationOptions(rtol=1e-13, atol=1e-15))
    assert len(a.impacts) == len(b.impacts) > 5
    np.testing.assert_array_equal(a.impacts.kind, b.impacts.kind)
    # A grazing impact's time is ill-conditioned: a position error e moves it
    # by e / (approach speed). Allow 1e-8 s plus 2e-12 rad of position error.
    v = np.abs(b.impacts.x_before[:, 3] - b.impacts.x_before[:, 2])
    assert np.all(np.abs(a.impacts.t - b.impacts.t) <= 1e-8 + 2e-12 / v)
    assert np.max(np.abs(a.impacts.t - b.impacts.t)) < 1e-6
