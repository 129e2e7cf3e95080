"""--realism reaches every command that flies the simulated drone, and a bad name is a clear error."""

import pytest

from floatgs.airframe.realism import DEFAULT_REALISM_FILE
from floatgs.cli import build_parser, main


@pytest.mark.parametrize("argv", [["experiment", "figure8"], ["scene", "gap"], ["serve"], ["sitl"], ["bench"]])
def test_every_flying_command_takes_realism(argv):
    args = build_parser().parse_args([*argv, "--realism", "hardware"])
    assert args.realism == "hardware"


def test_experiment_takes_the_paper_controller():
    args = build_parser().parse_args(["experiment", "attitude", "--controller", "paper"])
    assert args.controller == "paper"


def test_a_bad_profile_is_named(capsys):
    assert main(["experiment", "figure8", "--realism", "rough"]) == 2
    err = capsys.readouterr().err
    assert "realism: expected one of ideal, hardware or a .toml file, got 'rough'" in err


def test_a_profile_file_with_a_bad_key_is_named(tmp_path, capsys):
    bad = tmp_path / "mine.toml"
    bad.write_text(DEFAULT_REALISM_FILE.read_text().replace("backlash_deg = 1.0", "backlash_deg = -1.0"))
    assert main(["scene", "gap", "--realism", str(bad)]) == 2
    assert "servos.backlash_deg: must not be negative" in capsys.readouterr().err
