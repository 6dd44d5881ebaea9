"""The corpus gallery (synmandex_data/human_prior/gallery.py): a PNG of taxonomy records on their object."""
from __future__ import annotations

import pytest

from synmandex_data.human_prior.corpus_config import CorpusConfig
from synmandex_data.human_prior.synthesize import synthesize_object

objects = pytest.importorskip("synmandex_envs.objects")


def test_gallery_png(tmp_path) -> None:
    from synmandex_data.human_prior.gallery import write_gallery

    asset = objects.get_object("bottle_000")
    recs = synthesize_object(asset, CorpusConfig(singles_per_type=1, candidates_per_type=12, pairs_per_role=0,
                                                 candidates_per_role=0), 0)
    assert recs
    png = write_gallery(None, tmp_path / "g.png", per_type=1, records=recs, mesh_of=lambda oid: asset.mesh)
    assert png.stat().st_size > 10_000
