"""The engine's block draws of the world's uniforms give the numbers of drawing on demand.

:class:`~qlearn_edu.learning.engine.lockstep.Uniforms` hands out uniforms from blocks; a batch's
results (and the seeded claims of notebooks and experiments built on them) stay those of one
``env_rng.random(n)`` call per use only if (1) the numbers handed out are the on-demand ones, in
order, and (2) after ``rewind`` the generator continues exactly where on-demand draws would be.
"""

from __future__ import annotations

import numpy as np
import pytest

from qlearn_edu.learning.engine.lockstep import Uniforms


@pytest.mark.parametrize("block", [5, 64, 4096])
def test_blocks_hand_out_the_on_demand_numbers_and_rewind_to_their_end(block):
    sizes = [3, 1, 7, 64, 2, 100, 5, 1, 33]
    for cut in range(len(sizes) + 1):
        on_demand = np.random.default_rng(42)
        expected = [on_demand.random(n) for n in sizes[:cut]]
        blocks = np.random.default_rng(42)
        u = Uniforms(blocks, block)
        for n, want in zip(sizes[:cut], expected, strict=True):
            np.testing.assert_array_equal(u.take(n), want)
        u.rewind()
        # the next numbers of both generators agree: nothing skipped, nothing repeated
        np.testing.assert_array_equal(blocks.random(10), on_demand.random(10))


def test_rewind_is_needed():
    """Without the rewind the block's generator is ahead: the check above has power."""
    on_demand, blocks = np.random.default_rng(1), np.random.default_rng(1)
    Uniforms(blocks, 64).take(3)
    on_demand.random(3)
    assert blocks.random() != on_demand.random()


def test_a_batch_drawing_on_demand_equals_the_same_batch_drawing_in_blocks(monkeypatch):
    """From DRAW_ON_DEMAND lanes on the world's uniforms are drawn per step: same results."""
    from qlearn_edu import GridWorld
    from qlearn_edu.learning import run_batch
    from qlearn_edu.learning.engine import lockstep

    mdp = GridWorld("BookGrid", noise=0.2).mdp
    kw = dict(runs=lockstep.DRAW_ON_DEMAND + 8, episodes=6, alpha=0.3, epsilon=0.2, max_steps=30, seed=4)
    on_demand = run_batch(mdp, **kw)
    monkeypatch.setattr(lockstep, "DRAW_ON_DEMAND", 10**9)  # blocks at every size
    blocks = run_batch(mdp, **kw)
    np.testing.assert_array_equal(on_demand.Q, blocks.Q)
    np.testing.assert_array_equal(on_demand.returns, blocks.returns)
    np.testing.assert_array_equal(on_demand.lengths, blocks.lengths)
