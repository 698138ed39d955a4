"""Config overrides a user can get wrong: each is one ConfigError line naming the setting, never a traceback."""
from __future__ import annotations

import math
import re
from dataclasses import fields, is_dataclass

import pytest

import pico_cli.configs as configs_module
from pico_bt.common.errors import ConfigError
from pico_bt.common.params import apply_overrides
from pico_bt.config import ControllerConfig, load_controller_config
from pico_cli.configs import load_configs
from pico_cli.main import main
from sim.config import SimConfig


def write(tmp_path, text: str):
    path = tmp_path / "c.toml"
    path.write_text(text)
    return path


def refused(obj, overrides: dict) -> str:
    """The one-line message apply_overrides raises for ``overrides``."""
    with pytest.raises(ConfigError) as info:
        apply_overrides(obj, overrides)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


# --- a non-table where a section is expected ---------------------------------------------------

@pytest.mark.parametrize("overrides, needle", [
    ({"laser": 3}, "laser"),
    ({"laser": [1, 2]}, "laser"),
    ({"base": "fast"}, "base"),
])
def test_a_section_given_a_value_is_refused(overrides, needle):
    assert needle in refused(SimConfig(), overrides)


def test_apply_overrides_handed_a_non_table_names_where():
    with pytest.raises(ConfigError, match=r"^sim: expected a table"):
        apply_overrides(SimConfig(), 3, "sim")


@pytest.mark.parametrize("text, needle", [
    ("sim = 3\n", "sim"),
    ('controller = "fast"\n', "controller"),
    ("sim = [1, 2]\n", "sim"),
])
def test_a_top_level_value_instead_of_a_table_is_refused(text, needle, tmp_path):
    with pytest.raises(ConfigError, match=rf"c\.toml: {needle}: expected a table"):
        load_configs(write(tmp_path, text))


# --- lists --------------------------------------------------------------------------------------

@pytest.mark.parametrize("value, needle", [
    ([1, "x"], "right_sector_rad[1]"),
    (["x", 1], "right_sector_rad[0]"),
    ([[1, 2], [3]], "right_sector_rad[0]"),
    ([True, 1.0], "right_sector_rad[0]"),
    ([-1.0, math.inf], "right_sector_rad[1]"),
    ([math.nan, 1.0], "right_sector_rad[0]"),
    ([-1.0, 0.0, 1.0], "right_sector_rad"),
    ([-1.0], "right_sector_rad"),
    ([], "right_sector_rad"),
    (0.5, "right_sector_rad"),
])
def test_a_bad_sector_list_names_the_element(value, needle):
    msg = refused(ControllerConfig(), {"seed": {"right_sector_rad": value}})
    assert f"seed.{needle}" in msg


def test_a_sector_list_of_the_right_shape_is_taken_as_floats():
    cfg = load_controller_config({"seed": {"right_sector_rad": [-2, -0.5]}})
    assert cfg.seed.right_sector_rad == [-2.0, -0.5]
    assert all(type(v) is float for v in cfg.seed.right_sector_rad)


def test_a_list_of_the_wrong_length_says_how_long_it_must_be():
    msg = refused(ControllerConfig(), {"seed": {"front_sector_rad": [1.0, 2.0, 3.0]}})
    assert "2 numbers" in msg and "got 3" in msg


# --- non-finite numbers -------------------------------------------------------------------------

def leaves(obj, where=""):
    for f in fields(obj):
        value = getattr(obj, f.name)
        path = f"{where}.{f.name}" if where else f.name
        if is_dataclass(value):
            yield from leaves(value, path)
        else:
            yield path, value


def test_no_default_is_infinite_so_no_setting_needs_to_allow_inf():
    for obj in (ControllerConfig(), SimConfig()):
        for path, value in leaves(obj):
            values = value if isinstance(value, list) else [value]
            assert all(not (isinstance(v, float) and not math.isfinite(v)) for v in values), path


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
@pytest.mark.parametrize("section, key", [
    ("laser", "noise_m"),            # lo only
    ("rules", "standstill_limit_s"),  # lo and hi
    ("laser", "angle_min_rad"),      # may be negative
])
def test_non_finite_values_are_refused(section, key, value):
    msg = refused(SimConfig(), {section: {key: value}})
    assert f"{section}.{key}" in msg


@pytest.mark.parametrize("text", ["inf", "-inf", "+inf", "nan"])
def test_non_finite_toml_numbers_are_refused(text, tmp_path):
    with pytest.raises(ConfigError, match=r"controller\.safety\.horizon_s"):
        load_configs(write(tmp_path, f"[controller.safety]\nhorizon_s = {text}\n"))


def test_unbounded_settings_refuse_inf_too():
    # gate_chi2 has no upper bound: before, inf slipped through as "no gate".
    assert "gate_chi2" in refused(ControllerConfig(), {"estimation": {"gate_chi2": math.inf}})


# --- settings that cannot work ------------------------------------------------------------------

@pytest.mark.parametrize("overrides, needle", [
    ({"motion": {"max_vx_m_s": 0}}, "max_vx_m_s"),
    ({"motion": {"max_vy_m_s": 0.0}}, "max_vy_m_s"),
    ({"motion": {"max_va_rad_s": 0.0}}, "max_va_rad_s"),
    ({"escape": {"scan_rotate_rad_s": 0.0}}, "scan_rotate_rad_s"),
    ({"safety": {"backoff_speed_m_s": 0.0}}, "backoff_speed_m_s"),
    ({"seed": {"forward_speed_m_s": 0.0}}, "forward_speed_m_s"),
    ({"seed": {"rotate_speed_rad_s": 0.0}}, "rotate_speed_rad_s"),
    ({"loop": {"rate_hz": 0.0}}, "rate_hz"),
    ({"seed": {"rate_hz": 0.0}}, "rate_hz"),
    ({"perception": {"edge_beams": 600}}, "edge_beams"),
    ({"perception": {"edge_beams": -1}}, "edge_beams"),
    ({"perception": {"edge_angle_margin_rad": 2.0}}, "edge_angle_margin_rad"),
    ({"perception": {"self_hit_m": 20.0}}, "self_hit_m"),
    ({"watchdog": {"scan_slow_s": 0.0, "scan_stale_s": 0.0}}, "scan_stale_s"),
    ({"worldmodel": {"associate_m": -0.1}}, "associate_m"),
    ({"safety": {"footprint_radius_m": -0.2}}, "footprint_radius_m"),
])
def test_controller_settings_that_cannot_work_are_refused(overrides, needle):
    assert needle in refused(ControllerConfig(), overrides)


@pytest.mark.parametrize("overrides, needle", [
    ({"base": {"max_v_m_s": 0.0}}, "max_v_m_s"),
    ({"base": {"max_va_rad_s": 0.0}}, "max_va_rad_s"),
    ({"laser": {"rate_hz": 0.0}}, "rate_hz"),
    ({"odometry": {"rate_hz": 0.0}}, "rate_hz"),
    ({"render": {"video_fps": 0.0}}, "video_fps"),
    ({"rules": {"path_sample_hz": 0.0}}, "path_sample_hz"),
    ({"rules": {"still_speed_m_s": 0.0}}, "still_speed_m_s"),     # "speed below 0": never still
    ({"rules": {"still_speed_rad_s": 0.0}}, "still_speed_rad_s"),
    ({"rules": {"parking_max_speed_m_s": 0.0}}, "parking_max_speed_m_s"),
    ({"laser": {"range_max_m": -1.0}}, "range_max_m"),
    ({"footprint": {"radius_m": 0.0}}, "radius_m"),
])
def test_sim_settings_that_cannot_work_are_refused(overrides, needle):
    assert needle in refused(SimConfig(), overrides)


def test_slow_but_positive_caps_are_still_accepted():
    cfg = load_controller_config({"motion": {"max_vx_m_s": 0.05, "max_vy_m_s": 0.05, "max_va_rad_s": 0.1},
                                  "perception": {"edge_beams": 250}})
    assert (cfg.motion.max_vx_m_s, cfg.perception.edge_beams) == (0.05, 250)


def test_defaults_pass_their_own_bounds():
    """Re-applying every default as an override changes nothing and raises nothing."""
    for obj in (ControllerConfig(), SimConfig()):
        def as_overrides(o):
            return {f.name: (as_overrides(getattr(o, f.name)) if is_dataclass(getattr(o, f.name))
                             else getattr(o, f.name)) for f in fields(o)}
        assert apply_overrides(obj, as_overrides(obj)) == obj


def test_edge_beams_must_leave_half_of_the_simulated_scan(tmp_path):
    ok = load_configs(write(tmp_path, "[sim.laser]\nn_beams = 400\n[controller.perception]\nedge_beams = 100\n"))
    assert ok.controller.perception.edge_beams == 100
    with pytest.raises(ConfigError, match=r"edge_beams.*n_beams = 400"):
        load_configs(write(tmp_path, "[sim.laser]\nn_beams = 400\n[controller.perception]\nedge_beams = 101\n"))


def test_a_scan_cannot_need_more_informative_beams_than_it_has(tmp_path):
    with pytest.raises(ConfigError, match=r"min_informative_beams.*n_beams = 1000"):
        load_configs(write(tmp_path, "[controller.watchdog]\nmin_informative_beams = 1001\n"))


# --- the module docstring's example -------------------------------------------------------------

def docstring_toml() -> str:
    """The indented block after '::' in pico_cli.configs' docstring, dedented."""
    doc = configs_module.__doc__
    block = doc.split("::\n", 1)[1]
    lines = []
    for line in block.splitlines():
        if line.strip() and not line.startswith("    "):
            break
        lines.append(line[4:])
    return "\n".join(lines).strip() + "\n"


def test_the_docstring_example_is_a_valid_config(tmp_path):
    text = docstring_toml()
    assert "[controller.motion]" in text and "[sim.laser]" in text
    configs = load_configs(write(tmp_path, text))
    # every value in the example lands where it says
    section = None
    for line in text.splitlines():
        if m := re.fullmatch(r"\[(\w+)\.(\w+)\]", line.strip()):
            section = getattr(getattr(configs, m.group(1)), m.group(2))
        elif "=" in line:
            key, value = (s.strip() for s in line.split("=", 1))
            assert getattr(section, key) == pytest.approx(float(value)), key


# --- through the command line -------------------------------------------------------------------

@pytest.mark.parametrize("text, needle", [
    ("sim = 3\n", "sim"),
    ('[controller.seed]\nright_sector_rad = [1, "x"]\n', "right_sector_rad[1]"),
    ("[controller.seed]\nright_sector_rad = [[1, 2], [3]]\n", "right_sector_rad[0]"),
    ("[controller.motion]\nmax_vx_m_s = 0\n", "max_vx_m_s"),
    ("[controller.perception]\nedge_beams = 600\n", "edge_beams"),
    ("[sim.laser]\nnoise_m = inf\n", "noise_m"),
])
def test_bad_config_through_the_cli_is_one_line_and_status_2(text, needle, tmp_path, capsys):
    cfg = write(tmp_path, text)
    code = main(["run", "escape-room", "--config", str(cfg), "--out", str(tmp_path / "out")])
    _out, err = capsys.readouterr()
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert needle in lines[0] and "c.toml" in lines[0], lines[0]
    assert not (tmp_path / "out").exists()


def test_pico_config_accepts_the_docstring_example(tmp_path, capsys):
    code = main(["config", "--config", str(write(tmp_path, docstring_toml()))])
    out, _err = capsys.readouterr()
    assert code == 0
    row = next(ln.split() for ln in out.splitlines() if ln.startswith("controller.motion.max_vx_m_s "))
    assert float(row[1]) == pytest.approx(0.4)
