"""The main demo's reading of its slippery-grid curves is computed from them: contrary numbers
give contrary sentences."""

from __future__ import annotations

import numpy as np

from qlearn_edu.demo import slippery_reading

EPISODES = np.array([5, 50, 500, 1000, 1500, 3000])


def curves(alpha_n, c01, c05):
    return {
        "alpha_n = 1/(1+visits)": np.asarray(alpha_n, dtype=float),
        "constant alpha = 0.1": np.asarray(c01, dtype=float),
        "constant alpha = 0.5": np.asarray(c05, dtype=float),
    }


def test_the_expected_picture_reads_as_expected():
    text = " ".join(slippery_reading(EPISODES, curves([1, 0.5, 0.2, 0.1, 0.08, 0.05], [0.1] * 6, [0.3] * 6)))
    assert "alpha_n keeps closing in: its error fell by 50% from episode 1000 to 3000" in text
    assert "Both constant alphas level off" in text and "a noise floor that grows with alpha" in text


def test_contrary_numbers_change_every_sentence():
    text = " ".join(slippery_reading(EPISODES, curves([1, 0.5, 0.2, 0.1, 0.1, 0.1], [0.1] * 6, [0.05] * 6)))
    assert "did not keep closing in" in text and "keeps closing in:" not in text
    assert "the larger alpha does not end higher here" in text and "grows with alpha" not in text
    text = " ".join(
        slippery_reading(EPISODES, curves([1, 0.5, 0.2, 0.1, 0.08, 0.05], [0.2] * 4 + [0.15, 0.1], [0.3] * 6))
    )
    assert "not (yet) level" in text and "level off" not in text
