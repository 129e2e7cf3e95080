"""Parameter files: a broken file names the file and the key."""

import math

import pytest

from floatgs.airframe.params import DEFAULT_AIRFRAME_FILE, load_airframe
from floatgs.config import ConfigError


def _write(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


def _base():
    return DEFAULT_AIRFRAME_FILE.read_text()


def test_default_file_loads():
    p = load_airframe()
    assert p.body.mass_kg == pytest.approx(0.952)
    assert p.surfaces.lift_model == "flat_plate"


def test_missing_key_names_file_and_key(tmp_path):
    path = _write(tmp_path, _base().replace("mass_kg = 0.952", ""))
    with pytest.raises(ConfigError) as e:
        load_airframe(path)
    assert str(path) in str(e.value) and "body.mass_kg" in str(e.value) and "missing" in str(e.value)


def test_unknown_key_names_file_and_key(tmp_path):
    path = _write(tmp_path, _base().replace("[rotors]", "[rotors]\nthrust_maxx_n = 3.0"))
    with pytest.raises(ConfigError, match=r"rotors\.thrust_maxx_n: unknown key"):
        load_airframe(path)


def test_nan_and_wrong_type_name_the_key(tmp_path):
    path = _write(tmp_path, _base().replace("kcs_per_rad = 1.0", "kcs_per_rad = nan"))
    with pytest.raises(ConfigError, match=r"surfaces\.kcs_per_rad: value must be finite"):
        load_airframe(path)
    path = _write(tmp_path, _base().replace("l1_m = 0.055", 'l1_m = "short"'))
    with pytest.raises(ConfigError, match=r"surfaces\.l1_m: expected a number"):
        load_airframe(path)
    path = _write(tmp_path, _base().replace("inertia_kg_m2 = [8.5e-3, 7.5e-3, 7.0e-3]", "inertia_kg_m2 = [1, 2]"))
    with pytest.raises(ConfigError, match=r"body\.inertia_kg_m2: expected 3 values"):
        load_airframe(path)


def test_invalid_value_and_syntax_error(tmp_path):
    path = _write(tmp_path, _base().replace("mass_kg = 0.952", "mass_kg = -1.0"))
    with pytest.raises(ConfigError, match=r"body\.mass_kg: must be positive"):
        load_airframe(path)
    path = _write(tmp_path, _base().replace("[body]", "[body"))
    with pytest.raises(ConfigError, match="bad.toml"):
        load_airframe(path)
    with pytest.raises(ConfigError, match="file not found"):
        load_airframe(tmp_path / "nope.toml")


def test_overrides_and_mismatch():
    p = load_airframe(overrides={"body": {"mass_kg": 1.5}})
    assert p.body.mass_kg == 1.5
    m = load_airframe().with_mismatch()
    assert m.body.mass_kg == pytest.approx(0.952 * 1.05)
    assert m.surfaces.kcs_per_rad == pytest.approx(0.9)
    with pytest.raises(ConfigError, match=r"sensors\.gyro_noise_rad_s"):
        load_airframe(overrides={"sensors": {"gyro_noise_rad_s": math.inf}})
