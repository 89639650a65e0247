"""Pinocchio as an independent oracle (when ``pin`` is installed; it is not in the lock, so CI skips
these): its RNEA, CRBA and ABA on the same robot agree with the derived model's functions."""

import numpy as np
import pytest

from irb140.arms import datasheet, planar_2link, random_chain
from irb140.cache import load_or_derive
from irb140.study.peers import pinocchio_model

pin = pytest.importorskip("pinocchio")


@pytest.mark.parametrize("robot", [planar_2link(), datasheet(), random_chain(5, seed=3)], ids=lambda r: r.name)
def test_pinocchio_gives_the_same_m_tau_and_forward_dynamics(robot, rng):
    peer = pinocchio_model(robot)
    data = peer.createData()
    model = load_or_derive(robot)
    for numeric in (model.numeric(), model.numeric(backend="c")):
        for _ in range(5):
            q, qd, qdd = rng.uniform(-2.0, 2.0, (3, robot.dof))
            tau = numeric.tau(q, qd, qdd)
            scale = max(1.0, np.max(np.abs(tau)))
            np.testing.assert_allclose(pin.rnea(peer, data, q, qd, qdd), tau, atol=1e-12 * scale)
            M = pin.crba(peer, data, q)
            np.testing.assert_allclose(np.triu(M) + np.triu(M, 1).T, numeric.M(q), atol=1e-12 * scale)
            np.testing.assert_allclose(pin.aba(peer, data, q, qd, tau), numeric.accel(q, qd, tau), atol=1e-9)


def test_only_classic_dh_robots_are_built():
    from irb140.arms import panda
    with pytest.raises(ValueError, match="convention: 'modified'"):
        pinocchio_model(panda())
