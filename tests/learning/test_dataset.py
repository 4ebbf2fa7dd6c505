"""Episode selection, effective labels and episode-wise splits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rdlnav.data import make_engine
from rdlnav.learning import load_episodes, parse_selector, split_episodes
from rdlnav.learning.dataset import EpisodeData, SelectorError, select_episode_ids
from tests.conftest import record_demos, write_world


def test_selector_parsing() -> None:
    sel = parse_selector("world=train,tag=demo,tag=night,split=val,status=complete,ids=2-4|9")
    assert sel.world == "train" and sel.tags == ("demo", "night") and sel.split == "val"
    assert sel.status == ("complete",) and sel.ids == ((2, 4), (9, 9))
    assert sel.as_text().endswith(",ids=2|3|4|9")
    assert parse_selector(None).status == ("complete", "interrupted")
    for bad, words in [("colour=blue", "colour=blue"), ("ids=a-b", "ids"), ("world", "key=value")]:
        with pytest.raises(SelectorError, match=words):
            parse_selector(bad)


def test_id_ranges_stay_ranges() -> None:
    assert parse_selector("ids=5-100000").ids == ((5, 100_000),)
    widest = parse_selector("ids=1-2147483647|7")
    assert widest.ids == ((1, 2**31 - 1), (7, 7))
    assert widest.as_text() == "status=complete|interrupted,ids=1-2147483647|7"
    assert parse_selector(widest.as_text()) == widest


@pytest.mark.parametrize(
    ("ids", "words"),
    [
        ("1-99999999999999999999", "99999999999999999999 is beyond the largest episode id"),
        ("2147483648", "2147483648 is beyond the largest episode id, 2147483647"),
        ("9" * 5000, "is beyond the largest episode id"),
        ("7-3", "the range 7-3 ends before it starts"),
        ("|".join(["1"] * 257), "257 ids and ranges; a selector takes at most 256"),
    ],
)
def test_absurd_ids_are_refused(ids: str, words: str) -> None:
    with pytest.raises(SelectorError, match=words):
        parse_selector(f"ids={ids}")


def test_load_selected_episodes_with_their_features(tmp_path: Path, db_url: str) -> None:
    db = db_url
    record_demos(db, write_world(tmp_path))
    engine = make_engine(db)
    demos = load_episodes(engine, parse_selector("tag=demo"))
    assert [e.episode_id for e in demos] == [1, 2]
    assert demos[0].features.shape == (40, 100) and demos[0].commands.shape == (40,)
    assert set(np.unique(demos[0].commands)) <= {-20.0, 0.0, 30.0}
    assert [e.episode_id for e in load_episodes(engine, parse_selector("ids=3"))] == [3]
    assert load_episodes(engine, parse_selector("world=elsewhere")) == []
    assert select_episode_ids(engine, parse_selector("ids=2-2147483647")) == [2, 3]
    assert select_episode_ids(engine, parse_selector("ids=3|1,tag=demo")) == [1]
    assert select_episode_ids(engine, parse_selector("ids=4-9|0")) == []


def test_split_is_by_whole_episodes() -> None:
    eps = [
        EpisodeData(
            episode_id=i,
            features=np.zeros((5, 100), np.float32),
            commands=np.zeros(5, np.float32),
            frame_index=np.arange(5),
        )
        for i in range(10)
    ]
    train, val = split_episodes(eps, val_fraction=0.2, seed=3)
    assert len(val) == 2 and len(train) == 8
    assert {e.episode_id for e in train}.isdisjoint({e.episode_id for e in val})
    assert split_episodes(eps[:1], val_fraction=0.2, seed=0) == (eps[:1], [])
