"""``patchsort perceive`` and ``patchsort fit-colours`` on pictures of our renders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from patchsort import Config, Simulation
from patchsort.camera.sensor import Sensor, percept_dict
from patchsort.cli import main
from patchsort.draw.palette import label_palette


@pytest.fixture(scope="module")
def renders(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, np.ndarray, list[str]]:
    """A seeded trial's first frames as colour-view PNGs and .npy labels, and the
    behaviours its fresh controllers chose on them."""
    folder = tmp_path_factory.mktemp("renders")
    sim = Simulation(Config.paper(), seed=5)
    sim.step(150)  # laden robots and blobs in view
    labels = sim.sensor.labels.copy()
    pal = label_palette(sim.config.pucks.colours)
    for i, lab in enumerate(labels):
        Image.fromarray(pal[lab]).save(folder / f"robot{i}.png")
        np.save(folder / f"robot{i}.npy", lab)
    first = Simulation(Config.paper(), seed=5)
    sensed = first.sense()
    first.decide(sensed)
    Image.fromarray(pal[first.sensor.labels[0]]).save(folder / "start0.png")
    return folder, labels, first.behaviours()


def perceive(*args: str) -> int:
    return main(["perceive", *args])


def test_perceive_gives_the_percept_of_the_render(renders: tuple[Path, np.ndarray, list[str]],
                                                  tmp_path: Path) -> None:
    folder, labels, _ = renders
    out = tmp_path / "out"
    images = [str(folder / f"robot{i}.png") for i in range(len(labels))]
    assert perceive(*images, "--out", str(out)) == 0
    config = Config.paper()
    want = Sensor(config).percepts(labels)
    for i, p in enumerate(want):
        data = json.loads((out / f"robot{i}.json").read_text())
        expect = percept_dict(p, config.pucks.colours)
        assert {k: data[k] for k in expect} == expect
        assert data["colour_model"] == "palette" and data["controller"] == "seeker"
        assert isinstance(data["behaviour"], str) and data["behaviour"] != "none"
        if data["target"] is not None:  # colour-seek's rule: unladen smallest, laden largest
            areas = [b["area"] for b in data["blobs"] if not b["near_robot"]
                     and (p.carrying is None or b["colour"] == data["carrying"])]
            pick = data["blobs"][data["target"]]["area"]
            assert pick == (min(areas) if p.carrying is None else max(areas))
        assert Image.open(out / f"robot{i}.png").size == (2 * 640, 480 + 16)
    assert any(json.loads((out / f"robot{i}.json").read_text())["carrying"] for i in range(3))


def test_the_behaviour_is_a_fresh_controllers(renders: tuple[Path, np.ndarray, list[str]],
                                              tmp_path: Path) -> None:
    """On a trial's first frame, perceive with the trial's seed chooses what robot 0's
    controller chose (same generator, initial state)."""
    folder, _, behaviours = renders
    out = tmp_path / "first"
    assert perceive(str(folder / "start0.png"), "--seed", "5", "--out", str(out)) == 0
    assert json.loads((out / "start0.json").read_text())["behaviour"] == behaviours[0]


def test_fit_colours_then_perceive(renders: tuple[Path, np.ndarray, list[str]],
                                   tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder, labels, _ = renders
    fragment = tmp_path / "model.toml"
    assert main(["fit-colours", "--example", str(folder / "robot0.png"),
                 str(folder / "robot0.npy"), "--example", str(folder / "robot1.png"),
                 str(folder / "robot1.png"), "--out", str(fragment)]) == 0
    assert "tolerance" in capsys.readouterr().err
    config = Config.from_toml(fragment.read_text())
    assert config.camera.colour_model is not None
    assert set(config.camera.colour_model.centroids) >= {"floor", "wall", "red"}
    out = tmp_path / "out"
    assert perceive(str(folder / "robot2.png"), "--config", str(fragment), "--out",
                    str(out)) == 0
    data = json.loads((out / "robot2.json").read_text())
    want = percept_dict(Sensor(config).percepts(labels[2:])[0], config.pucks.colours)
    assert data["colour_model"] == "config" and data["blobs"] == want["blobs"]
    # --out exists: refused without --force
    assert main(["fit-colours", "--example", str(folder / "robot0.png"),
                 str(folder / "robot0.npy"), "--out", str(fragment)]) == 2


def _one_line_exit_2(code: int, capsys: pytest.CaptureFixture[str], *words: str) -> None:
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    for w in words:
        assert w in err


def test_bad_pictures_are_one_line_and_write_nothing(renders: tuple[Path, np.ndarray, list[str]],
                                                     tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    folder, _, _ = renders
    good = str(folder / "robot0.png")
    out = tmp_path / "out"
    text = tmp_path / "notes.png"
    text.write_text("not a picture")
    small = tmp_path / "small.png"
    Image.new("RGB", (80, 60)).save(small)
    other = tmp_path / "b"
    other.mkdir()
    Image.open(good).save(other / "robot0.png")
    cases = [
        ([str(tmp_path / "missing.png")], ["IMAGE", "no such file"]),
        ([good, str(text)], ["IMAGE", "not a picture"]),
        ([good, str(small)], ["IMAGE", "80 x 60", "160 x 120"]),
        ([good, str(other / "robot0.png")], ["IMAGE", "same outputs"]),
        ([good, "--body-mask", str(small)], ["--body-mask", "80 x 60"]),
        ([good, "--calibration", str(tmp_path / "nope.txt")], ["--calibration"]),
        ([good, "--magnify", "40"], ["--magnify"]),
        ([good, "--set", "camera.colour_model.tolerance=3"], ["--set"]),
    ]
    for flags, words in cases:
        _one_line_exit_2(perceive(*flags, "--out", str(out)), capsys, *words)
        assert not out.exists()
    # outputs are never overwritten without --force
    assert perceive(good, "--out", str(out)) == 0
    before = (out / "robot0.json").read_bytes()
    capsys.readouterr()
    _one_line_exit_2(perceive(good, "--seed", "9", "--out", str(out)), capsys, "--force")
    assert (out / "robot0.json").read_bytes() == before
    assert perceive(good, "--seed", "9", "--out", str(out), "--force") == 0


def test_bad_examples_are_one_line(renders: tuple[Path, np.ndarray, list[str]], tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    folder, _, _ = renders
    wrong = tmp_path / "wrong.npy"
    np.save(wrong, np.zeros((10, 10), dtype=np.uint8))
    floats = tmp_path / "floats.npy"
    np.save(floats, np.zeros((120, 160)))
    blank = tmp_path / "blank.png"
    Image.new("RGB", (160, 120), (1, 2, 3)).save(blank)  # no pixel of a palette colour
    for labels, words in ((wrong, ["LABELS", "10 x 10"]), (floats, ["LABELS", "uint8"]),
                          (tmp_path / "none.npy", ["LABELS", "no such file"]),
                          (blank, ["--example", "no labelled pixels"])):
        code = main(["fit-colours", "--example", str(folder / "robot0.png"), str(labels)])
        _one_line_exit_2(code, capsys, *words)


README_COMMANDS = ["snapshot --seed 3 --step 200 --out snaps/",
                   "perceive snaps/view_1.png --magnify 3 --out seen/",
                   "fit-colours --example snaps/view_0.png snaps/camera_0.npy"]


def test_the_readme_commands_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    monkeypatch.chdir(tmp_path)
    for command in README_COMMANDS:
        assert f"patchsort {command}" in readme
        assert main(command.split()) == 0
    assert "[camera.colour_model]" in capsys.readouterr().out
    data = json.loads(Path("seen/view_1.json").read_text())
    snap = json.loads(Path("snaps/percept_1.json").read_text())
    assert {k: data[k] for k in ("bz", "carrying", "blobs")} == \
        {k: snap[k] for k in ("bz", "carrying", "blobs")}
    assert Image.open("seen/view_1.png").size == (2 * 480, 360 + 16)


#: README's photo block, the fitted model written with --out where README redirects stdout
PHOTO_COMMANDS = [("fit-colours --example snaps/photo_0.png snaps/photo_0.npy",
                   " --example snaps/photo_2.png snaps/photo_2.npy --out photo.toml"),
                  ("perceive snaps/photo_1.png --config photo.toml --out seen/", "")]


def test_the_readme_photo_commands_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                       ) -> None:
    """A colour model fitted on snapshot's photo-like views and their labels (sides not
    labelled) reads another robot's photo: the same carried colour and blob colours as its
    label image, each blob its puck's top (no larger than the label image's blob)."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    monkeypatch.chdir(tmp_path)
    assert main("snapshot --seed 3 --step 200 --out snaps/".split()) == 0
    for command, rest in PHOTO_COMMANDS:
        assert f"patchsort {command}" in readme
        assert main((command + rest).split()) == 0
    data = json.loads(Path("seen/photo_1.json").read_text())
    snap = json.loads(Path("snaps/percept_1.json").read_text())
    assert data["carrying"] == snap["carrying"] is not None
    assert [b["colour"] for b in data["blobs"]] == [b["colour"] for b in snap["blobs"]]
    assert all(b["pixels"] <= s["pixels"] for b, s in zip(data["blobs"], snap["blobs"],
                                                          strict=True))
    assert sum(b["pixels"] for b in data["blobs"]) < sum(b["pixels"] for b in snap["blobs"])


def test_a_users_calibration_and_another_controller(
        renders: tuple[Path, np.ndarray, list[str]], tmp_path: Path) -> None:
    """``--calibration`` reads an OCamCalib file (here: our lens written as one), and a
    controller that steers on a local map (bhd) is given one."""
    from patchsort.camera.lens import lens_for, ocamcalib_from_kannala_brandt, write_ocamcalib

    folder, _, _ = renders
    calib = tmp_path / "calib_results.txt"
    lens = lens_for(Config.paper().camera)
    write_ocamcalib(ocamcalib_from_kannala_brandt(lens), calib)  # type: ignore[arg-type]
    out = tmp_path / "out"
    assert perceive(str(folder / "robot1.png"), "--calibration", str(calib), "--controller",
                    "bhd", "--out", str(out)) == 0
    data = json.loads((out / "robot1.json").read_text())
    assert data["controller"] == "bhd" and data["target"] is None
    assert data["carrying"] is not None and data["blobs"]


def test_a_lens_file_of_another_aspect_sets_the_cameras_size(tmp_path: Path) -> None:
    """A 400 x 250 lens file (not 4:3): ``--calibration`` alone sizes the camera, and a
    picture of a trial seen through that lens gives that trial's percept."""
    import math

    from patchsort.camera.lens import KannalaBrandt, ocamcalib_from_kannala_brandt, write_ocamcalib

    calib = tmp_path / "calib_results.txt"
    kb = KannalaBrandt(400, 250, 110.0, -0.04, math.radians(187.0), (118.0, 199.5))
    write_ocamcalib(ocamcalib_from_kannala_brandt(kb), calib)
    config = Config.from_dict({"camera": {"model": "ocamcalib", "ocamcalib_file": str(calib),
                                          "width": 400, "height": 250}})
    sim = Simulation(config, seed=5)
    sim.step(150)
    lab = sim.sensor.labels[0].copy()
    picture = tmp_path / "robot0.png"
    Image.fromarray(label_palette(config.pucks.colours)[lab]).save(picture)
    out = tmp_path / "out"
    assert perceive(str(picture), "--calibration", str(calib), "--out", str(out)) == 0
    got = json.loads((out / "robot0.json").read_text())
    expect = percept_dict(Sensor(config).percepts(lab[None])[0], config.pucks.colours)
    assert expect["blobs"] and {k: got[k] for k in expect} == expect


def test_a_size_the_config_gives_wins_over_the_lens_files(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A config that sets 160 x 120 keeps it (a 400 x 250 file then does not fit: one line,
    exit 2); a file larger than a camera may be is refused naming --calibration."""
    import math

    from patchsort.camera.lens import KannalaBrandt, ocamcalib_from_kannala_brandt, write_ocamcalib

    calib = tmp_path / "calib_results.txt"
    kb = KannalaBrandt(400, 250, 110.0, -0.04, math.radians(187.0), (118.0, 199.5))
    write_ocamcalib(ocamcalib_from_kannala_brandt(kb), calib)
    toml = tmp_path / "robot.toml"
    toml.write_text("[camera]\nwidth = 160\nheight = 120\n")
    picture = tmp_path / "p.png"
    Image.fromarray(np.zeros((120, 160, 3), np.uint8)).save(picture)
    out = str(tmp_path / "out")
    assert perceive(str(picture), "--config", str(toml), "--calibration", str(calib),
                    "--out", out) == 2
    err = capsys.readouterr().err.strip()
    assert "aspect" in err and len(err.splitlines()) == 1
    big = tmp_path / "big.txt"
    big.write_text(calib.read_text().replace("250 400", "3000 5000"))
    assert perceive(str(picture), "--calibration", str(big), "--out", out) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --calibration:") and "5000 x 3000" in err
