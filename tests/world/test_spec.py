"""World file parsing: bad files get one clear error naming the file and the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from rdlnav.cli import main
from rdlnav.world import WorldFileError, list_worlds, load_world, load_world_spec
from tests.conftest import TINY_WORLD, write_world

SQUARE = "[[-4, 4], [4, 4], [4, -4], [-4, -4], [-4, 4]]"


def _bad(tmp_path: Path, old: str, new: str) -> Path:
    text = TINY_WORLD.format(extra_terrain="")
    assert old in text
    return write_world(tmp_path, text=text.replace(old, new))


@pytest.mark.parametrize(
    ("old", "new", "key", "words"),
    [
        ("seed = 1", "seed = 1\nbumpiness = 3", "terrain.bumpiness", "unknown key"),
        ("resolution = 0.1", 'resolution = "fine"', "terrain.resolution", "number"),
        ("resolution = 0.1", "resolution = 5.0", "terrain.resolution", "less than or equal"),
        ("[-4, -4], [-4, 4]]", "[-4, -4], [-4, 3]]", "route.points", "does not close"),
        ("size = [16.0, 16.0]", "size = [16.0, -1.0]", "terrain.size[1]", "greater than 0"),
        (
            "seed = 1",
            "seed = 1\npits = [{x = 0, y = 0, radius = -1, depth = 1}]",
            "terrain.pits[0].radius",
            "greater than 0",
        ),
        (
            "seed = 1",
            "seed = 1\nhills = [{x = nan, y = 0, radius = 1, height = 1}]",
            "terrain.hills[0].x",
            "finite",
        ),
        (
            "seed = 1",
            "seed = 1\npits = [" + ",\n".join(["{x = 0, y = 0, radius = 1, depth = 1}"] * 501)
            + "]",
            "terrain.pits",
            "at most 500",
        ),
        (
            "size = [16.0, 16.0]\nresolution = 0.1",
            "size = [100.0, 100.0]\nresolution = 0.02",
            "terrain",
            "heightfield cells",
        ),
        ("seed = 1", "seed = 1\ncolor = [nan, 0.5, 0.5]", "terrain.color[0]", "finite"),
        (
            "desired_offset_m",
            "wall_color = [0.5, inf, 0.5]\ndesired_offset_m",
            "route.wall_color[1]",
            "finite",
        ),
        ("[route]", "[guideline]\ncolor = [0, 0, nan]\n[route]", "guideline.color[2]", "finite"),
        (SQUARE, "[[-4, 0], [0, 0], [4, 0], [-4, 0]]", "route.points", "lie on one line"),
        (
            SQUARE,
            "[[-4, 4], [4, 4], [4, -4], [4, 2], [-4, -4], [-4, 4]]",
            "route.points[2]",
            "turns straight back on itself",
        ),
        (
            SQUARE,
            "[[-4, 4], [4, 4], [4, 4], [4, -4], [-4, -4], [-4, 4]]",
            "route.points[1]",
            "(4, 4) is also the vertex after it",
        ),
        (
            SQUARE,
            "[[-4, 4], [4, 4], [9, -4], [-4, -4], [-4, 4]]",
            "route.points[2]",
            "(9, -4) lies outside the terrain, which spans x from -8 to 8 and y from -8 to 8",
        ),
        (
            SQUARE,
            "[[-4, 4], [4, 4], [4, -4], [-4, -4, 9], [-4, 4]]",
            "route.points[3]",
            "corner radius 9",
        ),
    ],
)
def test_bad_world_file_names_file_and_key(
    tmp_path: Path, old: str, new: str, key: str, words: str
) -> None:
    path = _bad(tmp_path, old, new)
    with pytest.raises(WorldFileError) as err:
        load_world_spec(path)
    message = str(err.value)
    assert str(path) in message and key in message and words in message


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ("stuff = " + "[" * 50_000 + "]" * 50_000, "line 2: 100008 characters long; at most"),
        ("a." * 3_999 + "a = 1", "line 2: a dotted key of 4000 parts (a.a.a.a"),
        ("x = 1\n[" + ".".join("t" * 9) + "]", "line 3: a dotted key of 9 parts (t.t.t.t.t.t."),
        ("t = {a.'b c'.c . d.e.\"f\".g.h.i = 1}", "line 2: a dotted key of 9 parts"),
        ('d = "www.x.x.x.x.x.x.x.x.org"', "a dotted key of 10 parts"),  # strings count as well
        ("stuff = " + "[" * 17 + "]" * 17, "line 2: arrays or tables nested more than 16 deep"),
        ("t = " + "{a = " * 17 + "1" + "}" * 17, "line 2: arrays or tables nested more than 16"),
        # Brackets inside strings hide the nesting from the count; the parser's own limit holds.
        ("stuff = " + '[ "]",\n' * 50_000 + "]\n" * 50_000, "nested too deeply"),
        ("# padding\n" * 200_000, "a world file is at most 1048576 bytes"),
    ],
)
def test_hostile_files_are_refused_before_parsing_runs_away(
    tmp_path: Path, body: str, words: str
) -> None:
    path = write_world(tmp_path, text='name = "x"\n' + body)
    with pytest.raises(WorldFileError) as err:
        load_world_spec(path)
    assert str(err.value).startswith(f"{path}: ") and words in str(err.value)


def test_dots_and_brackets_within_limits_are_fine(tmp_path: Path) -> None:
    text = TINY_WORLD.format(extra_terrain="").replace(
        'name = "tiny"', 'name = "tiny"\ndescription = "v1.2.3 [draft] (see www.example.org)"'
    )
    assert load_world_spec(write_world(tmp_path, text=text)).description.startswith("v1.2.3")


def test_invalid_toml_is_reported(tmp_path: Path) -> None:
    path = write_world(tmp_path, text="name = \n")
    with pytest.raises(WorldFileError, match="not valid TOML"):
        load_world_spec(path)


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("seed = 1", "seed = 1\nbumpiness = 3", "terrain.bumpiness: unknown key"),
        (SQUARE, "[[-4, 0], [0, 0], [4, 0], [-4, 0]]", "route.points: all the vertices lie on"),
        (SQUARE, SQUARE.replace("4", "14"), "route.points[0]: (-14, 14) lies outside the terrain"),
        ("seed = 1", "seed = 1\ncolor = [nan, 0, 0]", "terrain.color[0]: Input should be a finite"),
    ],
)
def test_cli_exits_2_without_traceback(
    tmp_path: Path,
    capsys: pytest.CaptureFixture,
    monkeypatch: pytest.MonkeyPatch,
    old: str,
    new: str,
    words: str,
) -> None:
    path = _bad(tmp_path, old, new)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--world", str(path), "--steps", "5"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"rdlnav: error: {path}: ") and words in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny.toml"]


def test_unknown_world_name_lists_known_ones(capsys: pytest.CaptureFixture) -> None:
    assert main(["run", "--world", "atlantis", "--steps", "1"]) == 2
    err = capsys.readouterr().err
    assert "unknown world 'atlantis'" in err and "train" in err and "test" in err


def test_fillet_too_big_for_its_segments(tmp_path: Path) -> None:
    path = _bad(tmp_path, "[[-4, 4], [4, 4],", "[[-4, 4], [4, 4, 9],")
    with pytest.raises(WorldFileError, match=r"route.points\[1\]: corner radius 9"):
        load_world(path)


def test_shipped_worlds_meet_the_design_brief() -> None:
    assert {"train", "test"} <= set(list_worlds())
    for name in ("train", "test"):
        world = load_world(name)
        assert world.route.length >= 150
        assert len(world.spec.terrain.pits) >= 8 and len(world.spec.terrain.holes) >= 15
        _, pit_offsets = world.route.project([(p.x, p.y) for p in world.spec.terrain.pits])
        assert (abs(pit_offsets) < 4).all(), "every pit lies near the route"
    train, test = load_world("train"), load_world("test")
    assert train.spec.route.points != test.spec.route.points
