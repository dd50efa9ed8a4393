"""Walton-Braun path independence, and the 1988 rule's different re-loading."""

import numpy as np

from snoflo.solver.codes import LAW_SNOFLO1988, LAW_WALTON_BRAUN
from snoflo.solver.contact import pair_force

D, K1, K2 = 1e-3, 45000.0, 45000.0 / 0.49


def drive(law, overlaps):
    """Forces along a scripted overlap history [m] (one evaluation per value)."""
    hist = (0.0, 0.0, np.inf, np.inf, 0.0)
    out = []
    for delta in overlaps:
        force, _, _, *hist = pair_force(D - delta, *hist, law, D, K1, K2, 1 - K1 / K2)
        out.append(force)
    return np.array(out)


def history():
    """Load to 2e-5, unload to 0.8e-5, reload to 3e-5, unload to 1e-5, reload to 2.5e-5."""
    legs = [(0, 2e-5), (2e-5, 0.8e-5), (0.8e-5, 3e-5), (3e-5, 1e-5), (1e-5, 2.5e-5)]
    return np.concatenate([np.linspace(a, b, 400, endpoint=False) for a, b in legs])


def test_walton_braun_force_is_a_function_of_overlap_and_its_maximum():
    delta = history()
    force = drive(LAW_WALTON_BRAUN, delta)
    dmax = np.maximum.accumulate(delta)
    envelope = np.clip(np.minimum(K1 * delta, K2 * (delta - dmax * (1 - K1 / K2))), 0, None)
    np.testing.assert_allclose(force, envelope, rtol=1e-12, atol=1e-12)
    assert np.all(force <= K1 * delta * (1 + 1e-12))


def test_snoflo1988_reloads_stiffer_than_its_unloading_line():
    delta = history()
    force = drive(LAW_SNOFLO1988, delta)
    reload = slice(801, 1200)  # third leg after its turning point: approach below the max 2e-5
    below_max = delta[reload] < 2e-5
    # the program's rule: offset dropped on approach, K2 * delta below the old maximum
    np.testing.assert_allclose(force[reload][below_max], K2 * delta[reload][below_max], rtol=1e-12)
    wb = drive(LAW_WALTON_BRAUN, delta)
    assert np.all(force[reload][below_max] > wb[reload][below_max])
