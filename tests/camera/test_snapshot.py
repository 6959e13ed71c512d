"""``patchsort snapshot`` and bad camera input through the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from patchsort.cli import main
from patchsort.draw.palette import PUCK_SIDE_RGB
from patchsort.labels import PUCK0


def test_snapshot_writes_views_labels_and_percepts(tmp_path: Path) -> None:
    out = tmp_path / "snaps"
    assert main(["snapshot", "--seed", "7", "--step", "5", "--robots", "2", "--out",
                 str(out)]) == 0
    assert (out / "world.png").is_file()
    sides_seen = 0
    for i in range(2):
        labels = np.load(out / f"camera_{i}.npy")
        assert labels.shape == (120, 160) and labels.dtype == np.uint8
        assert Image.open(out / f"camera_{i}.png").size == (640, 480)
        view = np.asarray(Image.open(out / f"view_{i}.png"))
        photo = np.asarray(Image.open(out / f"photo_{i}.png"))
        assert view.shape == photo.shape == (120, 160, 3)
        # the photo's labels: the label image but the pucks' sides, not labelled (255)
        sides = np.load(out / f"photo_{i}.npy")
        assert sides.dtype == np.uint8 and sides.shape == labels.shape
        kept = sides != 255
        assert np.array_equal(sides[kept], labels[kept]) and np.all(labels[~kept] >= PUCK0)
        assert (photo[~kept] == PUCK_SIDE_RGB).all() and (photo[kept] != view[kept]).any()
        sides_seen += int((~kept).sum())
        percept = json.loads((out / f"percept_{i}.json").read_text())
        assert set(percept["bz"]) == {"red", "green", "pink"}
        assert {"blobs", "carrying", "robot_fraction", "wall_left"} <= set(percept)
    assert sides_seen > 0
    # the same seed gives the same bytes; a non-empty folder needs --force
    assert main(["snapshot", "--seed", "7", "--step", "5", "--robots", "2", "--out",
                 str(out)]) == 2
    again = tmp_path / "again"
    main(["snapshot", "--seed", "7", "--step", "5", "--robots", "2", "--out", str(again)])
    assert (again / "camera_1.npy").read_bytes() == (out / "camera_1.npy").read_bytes()


@pytest.mark.parametrize("flags, message", [
    (["--set", "camera.model=\"ocamcalib\"", "--set", "camera.ocamcalib_file=\"/nope.txt\""],
     "camera.ocamcalib_file"),
    (["--set", "camera.model=\"ocamcalib\""], "ocamcalib_file"),
    (["--set", "camera.fov_deg=400"], "camera.fov_deg"),
    (["--set", "camera.fov_deg=340"], "camera.fov_deg"),
    (["--set", "camera.width=8"], "camera.width"),
    (["--set", "camera.pitch_deg=-60"], "sees none of BZ's floor"),
    (["--set", "camera.mount_height=12"], "camera.mount_height"),
])
def test_bad_camera_input_is_one_line_and_exit_2(tmp_path: Path, flags: list[str],
                                                 message: str,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["snapshot", "--step", "1", "--out", str(tmp_path / "x"), *flags])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_malformed_calibration_file_is_one_line(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "calib_results.txt"
    bad.write_text("#header\n\n5 1 2 3\n")
    code = main(["snapshot", "--step", "1", "--out", str(tmp_path / "x"), "--set",
                 "camera.model=\"ocamcalib\"", "--set", f"camera.ocamcalib_file=\"{bad}\""])
    err = capsys.readouterr().err
    assert code == 2 and "calib_results.txt" in err and err.count("\n") == 1
