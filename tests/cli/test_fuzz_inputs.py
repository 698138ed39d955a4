"""Bad input, fuzzed: malformed worlds, heightmaps, configs and options through the `pico` entry point.

Every example calls ``pico_cli.main.main(argv)`` in-process and requires what
contracts.md promises for bad input: exit status 2, exactly one line on
stderr, no traceback, and no run folder left behind; what is accepted writes
a report without NaN. The fuzzing pass of issue 9 found segfaults (text
OpenCV could not draw), tracebacks (huge integers, deep nesting, a far
room), unbounded memory and hangs; each case it named is among the examples.
"""
from __future__ import annotations

import contextlib
import io
import json
import math
import struct
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from pico_cli.main import main
from sim.builtin import builtin_world_path
from sim.world import MAX_COORD_M

BASE_WORLD = json.loads(builtin_world_path("escape-room").read_text())
FUZZ = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def pico(argv: list[str]) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of one in-process ``pico`` command."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:          # argparse's --help and friends
            code = exc.code if isinstance(exc.code, int) else 2
    return code, out.getvalue(), err.getvalue()


def assert_refused(code: int, err: str) -> None:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, (code, err)
    assert len(lines) == 1, err
    assert "Traceback" not in err and "Error:" not in lines[0].split(":", 1)[0], err


def assert_clean(code: int, err: str) -> None:
    """Accepted (0) or refused in one line (2); never a traceback."""
    assert "Traceback" not in err, err
    assert code in (0, 2), (code, err)
    if code == 2:
        assert_refused(code, err)


# --------------------------------------------------------------------------- worlds

#: values no coordinate may hold; each becomes JSON text (ints past 4300 digits, NaN and Infinity included)
BAD_NUMBERS = st.one_of(
    st.integers(min_value=20, max_value=5000).map(lambda k: "9" * k),          # huge integers
    st.sampled_from(["1e308", "-1e308", "1e400", "NaN", "Infinity", "-Infinity", "1e15", "-20000.5",
                     "\"3\"", "null", "true", "[]", "{}"]),
    st.floats(min_value=MAX_COORD_M * 1.0001, max_value=1e300).map(repr),
)
LONE_SURROGATES = st.integers(min_value=0xD800, max_value=0xDFFF).map(lambda c: f"\"ab\\u{c:04x}\"")


def _world_text(mutate: str, value: str, index: int) -> str:
    """The built-in room as JSON text with one part replaced by ``value`` (already JSON text)."""
    data = json.loads(json.dumps(BASE_WORLD))
    marker = "\"@@VALUE@@\""
    if mutate == "point":
        p = data["points"][index % len(data["points"])]
        p["x" if index % 2 else "y"] = "@@VALUE@@"
    elif mutate == "start":
        data["start"]["xya"[index % 3]] = "@@VALUE@@"
    elif mutate == "finish":
        data["finish"][index % 2][index % 2] = "@@VALUE@@"
    elif mutate == "name":
        data["name"] = "@@VALUE@@"
    elif mutate == "room":
        data["rooms"] = [{"name": "@@VALUE@@", "polygon": [[0, 0], [1, 0], [0, 1]]}]
    elif mutate == "nest":
        return json.dumps(data).replace("\"walls\"", "\"deep\": " + "[" * 5000 + "]" * 5000 + ", \"walls\"", 1)
    return json.dumps(data).replace(marker, value, 1)


@pytest.mark.slow
@FUZZ
@given(mutate=st.sampled_from(["point", "start", "finish", "room"]), value=BAD_NUMBERS,
       index=st.integers(0, 100))
@example(mutate="point", value="1e308", index=0)      # the default-start search crashed on it
@example(mutate="point", value="9" * 400, index=1)    # OverflowError
@example(mutate="point", value="9" * 5000, index=1)   # Python's digit limit
@example(mutate="room", value="1e15", index=0)        # a room 1e15 m away crashed cv2.putText
def test_a_world_with_a_coordinate_no_float_can_hold_is_refused_in_one_line(mutate, value, index):
    if mutate == "room":
        text = json.dumps({**BASE_WORLD, "rooms": [{"name": "far", "polygon": [[0, 0], [1, 0], [0, 1]]}]})
        text = text.replace("[[0, 0], [1, 0], [0, 1]]", f"[[{value}, 0], [1, 0], [0, 1]]", 1)
    else:
        text = _world_text(mutate, value, index)
    with tempfile.TemporaryDirectory() as tmp:
        world = Path(tmp, "w.json")
        world.write_text(text)
        out = Path(tmp, "run")
        code, _o, err = pico(["run", "escape-room", "--world", str(world), "--out", str(out)])
        assert_refused(code, err)
        assert not out.exists(), "a refused run leaves no folder"


@pytest.mark.slow
@FUZZ
@given(value=LONE_SURROGATES, where=st.sampled_from(["name", "room"]))
def test_a_name_that_is_not_unicode_text_is_refused_not_a_segfault(value, where):
    with tempfile.TemporaryDirectory() as tmp:
        world = Path(tmp, "w.json")
        world.write_text(_world_text(where, value, 0))
        code, _o, err = pico(["worlds", "render", str(world), "--out", str(Path(tmp, "w.png"))])
        assert_refused(code, err)
        assert "Unicode" in err


def test_deeply_nested_json_is_refused_in_one_line(tmp_path):
    world = tmp_path / "deep.json"
    world.write_text(_world_text("nest", "", 0))
    assert_refused(*pico(["worlds", "render", str(world), "--out", str(tmp_path / "d.png")])[::2])


def test_a_file_name_with_a_byte_that_is_not_utf8_is_drawn_and_reported(tmp_path):
    """The world takes its name from the file (no name key); the name and --out hold a stray byte."""
    data = {k: v for k, v in BASE_WORLD.items() if k != "name"}
    world = tmp_path / "room\udcff.json"          # os.fsdecode(b"room\xff.json"): the file name holds byte 0xff
    world.write_text(json.dumps(data))
    code, out, err = pico(["worlds", "render", str(world), "--out", str(tmp_path / "r\udcfe.png")])
    assert code == 0, err
    assert (tmp_path / "r\udcfe.png").stat().st_size > 0


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=20)
WORLD_KEYS = ["name", "task", "points", "walls", "cabinets", "start", "finish", "rooms", "doors",
              "parking_wall", "object", "hint", "heightmap"]


@pytest.mark.slow
@FUZZ
@given(data=st.dictionaries(st.sampled_from(WORLD_KEYS), JSON_VALUES, max_size=6))
def test_any_json_object_as_a_world_is_drawn_or_refused_in_one_line(data):
    with tempfile.TemporaryDirectory() as tmp:
        world = Path(tmp, "w.json")
        world.write_text(json.dumps(data))
        code, _o, err = pico(["worlds", "render", str(world), "--out", str(Path(tmp, "w.png"))])
        assert_clean(code, err)


@pytest.mark.slow
@FUZZ
@given(blob=st.binary(max_size=200), suffix=st.sampled_from([".json", ".png", ".pgm"]))
def test_any_bytes_as_a_world_file_are_refused_in_one_line(blob, suffix):
    with tempfile.TemporaryDirectory() as tmp:
        world = Path(tmp, "w" + suffix)
        world.write_bytes(blob)
        code, _o, err = pico(["worlds", "render", str(world), "--out", str(Path(tmp, "w.png"))])
        assert_clean(code, err)


@pytest.mark.parametrize("cabinet, why", [
    ([[0, 1], [1, 2], [2, 3], [3, 0]], "crosses itself"),        # points 0 1 2 3 in bow-tie order below
    ([[0, 1], [1, 4], [4, 0]], "no area"),
])
def test_bow_tie_and_zero_area_cabinets_are_refused(cabinet, why, tmp_path):
    pts = [{"x": 1.0, "y": 1.0}, {"x": 2.0, "y": 2.0}, {"x": 2.0, "y": 1.0}, {"x": 1.0, "y": 2.0},
           {"x": 3.0, "y": 3.0}]
    data = json.loads(json.dumps(BASE_WORLD))
    n = len(data["points"])
    data["points"] += pts
    data["cabinets"] = [[[i + n, j + n] for i, j in cabinet]]
    world = tmp_path / "c.json"
    world.write_text(json.dumps(data))
    code, _o, err = pico(["worlds", "render", str(world), "--out", str(tmp_path / "c.png")])
    assert_refused(code, err)
    assert why in err and "cabinets[0]" in err


# --------------------------------------------------------------------------- sizes: memory and time bounded

def test_a_1000_m_room_without_a_start_gets_one_on_a_coarser_grid(tmp_path):
    """The default-start grid was unbounded (3.1 GB for 1000 m); it now coarsens to a bounded number of points."""
    from sim.world import default_start, load_world
    world = tmp_path / "big.json"
    side = 1000.0
    world.write_text(json.dumps({"points": [{"x": 0, "y": 0}, {"x": side, "y": 0}, {"x": side, "y": side},
                                            {"x": 0, "y": side}], "walls": [[0, 1], [1, 2], [2, 3], [3, 0]]}))
    pose = default_start(load_world(world), 0.2)
    assert abs(pose.x - side / 2) < 5 and abs(pose.y - side / 2) < 5


def test_too_many_walls_are_refused_before_the_work(tmp_path):
    data = json.loads(json.dumps(BASE_WORLD))
    n = len(data["points"])
    for k in range(6000):
        data["points"] += [{"x": 1.0 + 1e-4 * k, "y": 1.0}, {"x": 1.0 + 1e-4 * k, "y": 1.001}]
        data["walls"].append([n + 2 * k, n + 2 * k + 1])
    world = tmp_path / "many.json"
    world.write_text(json.dumps(data))
    code, _o, err = pico(["worlds", "render", str(world), "--out", str(tmp_path / "m.png")])
    assert_refused(code, err)
    assert "max_segments" in err


def _png(img: np.ndarray) -> bytes:
    ok, data = cv2.imencode(".png", img)
    assert ok
    return data.tobytes()


def test_a_heightmap_past_the_pixel_bound_is_refused_from_its_header(tmp_path):
    blob = bytearray(_png(np.full((8, 8), 255, np.uint8)))
    blob[16:24] = struct.pack(">II", 20000, 20000)                 # a 20000 x 20000 header, no pixels read
    (tmp_path / "h.png").write_bytes(bytes(blob))
    code, _o, err = pico(["worlds", "render", str(tmp_path / "h.png"), "--out", str(tmp_path / "o.png")])
    assert_refused(code, err)
    assert "20000 x 20000" in err


def test_a_checkerboard_heightmap_is_refused_by_its_outline_count(tmp_path):
    board = (np.indices((301, 301)).sum(axis=0) % 2 * 255).astype(np.uint8)
    (tmp_path / "c.png").write_bytes(_png(board))
    code, _o, err = pico(["worlds", "render", str(tmp_path / "c.png"), "--out", str(tmp_path / "o.png")])
    assert_refused(code, err)
    assert "max_segments" in err


@pytest.mark.slow
@FUZZ
@given(img=hnp.arrays(np.uint8, hnp.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=48)),
       cut=st.integers(0, 400), flip=st.integers(0, 400))
def test_small_random_and_corrupt_heightmaps_are_drawn_or_refused_in_one_line(img, cut, flip):
    blob = bytearray(_png(img))
    if flip < len(blob):
        blob[flip] ^= 0x5A                         # a bad CRC or a broken header: libpng warns on its own
    if cut:
        blob = blob[:max(1, len(blob) - cut)]      # a truncated file
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "h.png").write_bytes(bytes(blob))
        code, _o, err = pico(["worlds", "render", str(Path(tmp) / "h.png"), "--out", str(Path(tmp) / "o.png")])
        assert_clean(code, err)


# --------------------------------------------------------------------------- configs

SETTING_PATHS = ["sim.laser.n_beams", "sim.laser.noise_m", "sim.laser.angle_min_rad", "sim.base.max_v_m_s",
                 "sim.rules.time_limit_escape_s", "sim.limits.max_segments", "controller.loop.rate_hz",
                 "controller.estimation.initial_sigma_rad", "controller.perception.edge_beams",
                 "controller.safety.horizon_s", "controller.motion.max_vx_m_s", "sim.footprint.shape",
                 "controller.perception.beam_step_rule"]
TOML_VALUES = st.one_of(
    st.integers().map(str), st.integers(20, 5000).map(lambda k: "9" * k),
    st.floats(allow_nan=True, allow_infinity=True).map(lambda f: "nan" if math.isnan(f) else
                                                       ("inf" if f > 0 else "-inf") if math.isinf(f) else repr(f)),
    st.sampled_from(["1e308", "-1e308", "true", "\"circle\"", "\"\"", "[1, [2, [3]]]", "{ a = 1 }",
                     "[" * 3000 + "]" * 3000, "0x7fffffffffffffff", "1979-05-27"]),
    st.text(max_size=10).map(json.dumps),
)


@pytest.mark.slow
@FUZZ
@given(path=st.sampled_from(SETTING_PATHS), value=TOML_VALUES)
@example(path="controller.estimation.initial_sigma_rad", value="1e308")   # in range, overflowed
@example(path="sim.laser.n_beams", value="100000")                         # in range, took 194 s
def test_any_setting_value_is_taken_or_refused_in_one_line(path, value):
    table, key = path.rsplit(".", 1)
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp, "c.toml")
        cfg.write_text(f"[{table}]\n{key} = {value}\n")
        code, out, err = pico(["config", "--config", str(cfg)])
        assert_clean(code, err)
        if code == 0:
            assert path in out


@pytest.mark.slow
@FUZZ
@given(blob=st.binary(max_size=300))
@example(blob="[sim.laser]\nnoise_m = 0.02\n".encode("utf-16"))
def test_any_bytes_as_a_config_file_are_taken_or_refused_in_one_line(blob):
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp, "c.toml")
        cfg.write_bytes(blob)
        assert_clean(*pico(["config", "--config", str(cfg)])[::2])


@pytest.mark.parametrize("special", ["/dev/zero", "fifo"])
def test_a_config_that_is_not_a_regular_file_is_refused_without_reading_it(special, tmp_path):
    import os
    path = special
    if special == "fifo":
        path = str(tmp_path / "pipe.toml")
        os.mkfifo(path)                      # reading it would block forever
    code, _o, err = pico(["run", "escape-room", "--config", path, "--out", str(tmp_path / "o")])
    assert_refused(code, err)
    assert "not a regular file" in err and not (tmp_path / "o").exists()


# --------------------------------------------------------------------------- options

BAD_POSES = st.one_of(
    st.text(max_size=20),
    st.tuples(*[st.sampled_from(["nan", "inf", "-inf", "1e308", "20000", "1e5", "0.5", "x", ""])] * 3)
    .map(",".join),
)


@pytest.mark.slow
@FUZZ
@given(text=BAD_POSES)
def test_a_start_option_that_is_no_pose_in_range_is_refused_in_one_line(text, tmp_path_factory):
    try:
        vals = [float(v) for v in text.split(",")]
        legal = len(vals) == 3 and all(math.isfinite(v) for v in vals) and \
            max(abs(vals[0]), abs(vals[1])) <= MAX_COORD_M and abs(vals[2]) <= 100
    except ValueError:
        legal = False
    if legal:
        vals = [1e5, 0.0, 0.0]                  # keep the example, make it illegal: past the coordinate bound
        text = ",".join(map(str, vals))
    out = tmp_path_factory.mktemp("o") / "run"
    code, _o, err = pico(["run", "escape-room", f"--start={text}", "--out", str(out)])
    assert_refused(code, err)
    assert not out.exists()


@pytest.mark.slow
@FUZZ
@given(text=st.one_of(st.text(max_size=12), st.tuples(st.integers(-10**6, -1), st.integers(-10**6, 10**6))
                      .map(lambda t: f"{t[0]}:{t[1]}")))
def test_a_seed_range_that_is_not_a_non_negative_range_is_refused(text):
    try:
        a, b = (int(v) for v in text.split(":")) if ":" in text else (int(text), int(text) + 1)
        legal = 0 <= a < b
    except ValueError:
        legal = False
    if legal:
        return
    code, _o, err = pico(["bench", "escape-room", f"--seeds={text}", "--jobs", "1"])
    assert_refused(code, err)


@pytest.mark.parametrize("args", [["worlds", "render", "{world}", "--out", "{tmp}"],
                                  ["worlds", "render", "{world}", "--out", "{tmp}/x.txt"]])
def test_render_to_a_folder_or_a_name_that_is_no_png_is_refused(args, tmp_path):
    world = str(builtin_world_path("escape-room"))
    argv = [a.format(world=world, tmp=tmp_path) for a in args]
    assert_refused(*pico(argv)[::2])


@pytest.mark.slow
def test_a_run_whose_report_would_land_on_a_folder_writes_nothing(tmp_path):
    (tmp_path / "report.json").mkdir()
    code, _o, err = pico(["run", "escape-room", "--out", str(tmp_path)])
    assert_refused(code, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


# --------------------------------------------------------------------------- accepted runs report no NaN

def _no_nan(text: str) -> dict:
    def refuse(name):
        raise AssertionError(f"report holds {name}")
    return json.loads(text, parse_constant=refuse)


@pytest.mark.slow
@settings(max_examples=3, deadline=None)
@given(x=st.floats(1.0, 3.0), y=st.floats(1.0, 3.0), a=st.floats(-3.1, 3.1), seed=st.integers(0, 10**6))
def test_short_runs_from_random_starts_report_no_nan(x, y, a, seed, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("r")
    cfg = tmp / "short.toml"
    cfg.write_text("[sim.rules]\ntime_limit_escape_s = 1.5\n[sim.faults]\nnan_prob = 0.2\nspike_prob = 0.05\n")
    out = tmp / "run"
    code, _o, err = pico(["run", "escape-room", "--start", f"{x},{y},{a}", "--seed", str(seed),
                          "--config", str(cfg), "--out", str(out)])
    if code == 2:                               # a start on or near a wall: refused, nothing written
        assert_refused(code, err)
        assert not out.exists()
        return
    assert code in (0, 1), err
    report = _no_nan((out / "report.json").read_text())
    assert report["outcome"] in ("finished", "bumped", "stalled", "timeout", "error")
