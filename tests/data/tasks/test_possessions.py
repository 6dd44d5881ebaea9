"""Possession states from generator episodes: every recorded rollout replays exactly in a fresh env."""
from __future__ import annotations

import pytest

from synmandex_data.cli import load_config


@pytest.mark.slow
def test_every_generator_episode_replays_exactly_in_a_fresh_env(tmp_path):
    # The executor reuses one Lift env per object; without a scene rebuild per recorded rollout the later
    # episodes departed 0.011 and 0.096 rad from their recorded joint states when replayed (mug_000, seed 0).
    from synmandex_data.dataset import iter_shard_episodes
    from synmandex_data.pipeline import main
    from synmandex_data.tasks.possessions import possession_from_episode

    out = tmp_path / "gen"
    main(load_config("generate", [f"out_dir={out}", "objects.object_ids=[mug_000]", "n_seeds=8",
                                  "refine.optimizer.steps=80", "execute.ik.num_seeds=16", "strips=0"]))
    episodes = [ep for shard in sorted((out / "shards").glob("*.npz")) for ep in iter_shard_episodes(shard)]
    assert len(episodes) >= 2, "the check needs rollouts that are not their env's first"
    for frames, meta in episodes:
        state = possession_from_episode(frames, meta, max_joint_error=1e-4)
        assert state.extras["max_joint_error"] < 1e-4
