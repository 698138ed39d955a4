"""A run's MCAP log, read back with mcap's reader and the schemas it carries: the channels, the counts, the times,
and a replay from it (and from a log of the JSON schemas written before the Foxglove SDK)."""
from __future__ import annotations

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from paths import DATA, REPO

from pico_cli.configs import load_configs
from pico_cli.main import main
from pico_cli.replay import read_log, replay_png, replay_video
from pico_cli.run import RunRequest, run_task
from pico_cli.runlog import REPORT_METADATA, TOPICS


@pytest.fixture(scope="module")
def logged_run(tmp_path_factory):
    """The built-in escape room, cut short at 4 s of simulated time (a timeout), with --log."""
    configs = load_configs(None)
    configs.sim = replace(configs.sim, rules=replace(configs.sim.rules, time_limit_escape_s=4.0))
    out = tmp_path_factory.mktemp("logged")
    report = run_task(RunRequest(task="escape-room", configs=configs, out_dir=out, log=True))
    return out, report


def _messages(path):
    """(summary, [(topic, schema name, log time, decoded message)] in file order, metadata): protobuf decoded with
    the schema in the file, JSON parsed."""
    factory = DecoderFactory()
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = []
        for schema, ch, m in reader.iter_messages(log_time_order=False):
            data = json.loads(m.data) if ch.message_encoding == "json" else \
                factory.decoder_for(ch.message_encoding, schema)(m.data)
            messages.append((ch.topic, schema.name, m.log_time, data))
        metadata = {r.name: dict(r.metadata) for r in reader.iter_metadata()}
    return summary, messages, metadata


def _stamp_ns(data) -> int:
    """A message's own stamp [ns]: the command's JSON stamp, or a protobuf Timestamp."""
    if isinstance(data, dict):
        return data["timestamp"]["sec"] * 1_000_000_000 + data["timestamp"]["nsec"]
    for name in ("transforms", "entities"):
        if hasattr(data, name) and len(getattr(data, name)):
            return getattr(data, name)[0].timestamp.ToNanoseconds()
    return data.timestamp.ToNanoseconds()


@pytest.mark.slow
def test_the_log_has_every_channel_with_the_sdk_schema_of_foxglove(logged_run):
    """Protobuf in the SDK's own schemas; only the command, which Foxglove has no type for, is JSON."""
    import foxglove.messages as fm

    out, _report = logged_run
    summary, _messages_, _meta = _messages(out / "run.mcap")
    channels = {c.topic: c for c in summary.channels.values()}
    assert set(channels) == set(TOPICS)
    for topic, schema_name in TOPICS.items():
        schema = summary.schemas[channels[topic].schema_id]
        assert schema.name == schema_name
        if topic == "/cmd":
            assert schema.encoding == "jsonschema" and channels[topic].message_encoding == "json"
            assert json.loads(schema.data)["type"] == "object"
        else:
            sdk = getattr(fm, schema_name.split(".")[1]).get_schema()
            assert (schema.encoding, channels[topic].message_encoding) == ("protobuf", "protobuf")
            assert schema.data == sdk.data                        # the SDK's schema, not one written here


@pytest.mark.slow
def test_counts_match_the_ticks_and_the_scans(logged_run):
    out, report = logged_run
    _summary, messages, _meta = _messages(out / "run.mcap")
    count = {t: sum(m[0] == t for m in messages) for t in TOPICS}
    assert report["outcome"] == "timeout" and report["ticks"] > 50
    assert count["/cmd"] == report["ticks"]                  # one command per tick
    assert count["/tf"] == report["ticks"] + 1               # one per tick, and where the run ended
    # the laser (30 Hz) is faster than the loop (20 Hz) and no scan is dropped: a new scan every tick
    assert count["/scan"] == report["ticks"]
    scans = [m for m in messages if m[0] == "/scan"]
    assert all(len(m[3].ranges) == 1000 and m[3].frame_id == "base_link" for m in scans)
    assert count["/world"] == 1 and count["/beliefs"] >= 4 * 10 // 2   # 10 Hz over 4 s, and the end


@pytest.mark.slow
def test_log_times_never_go_back_and_are_the_messages_own_stamps(logged_run):
    out, report = logged_run
    _summary, messages, _meta = _messages(out / "run.mcap")
    times = [m[2] for m in messages]
    assert all(b >= a for a, b in zip(times, times[1:]))
    assert times[-1] == round(report["sim_time_s"] * 1e9)
    for topic, _schema, t, data in messages:
        assert _stamp_ns(data) == t, topic


@pytest.mark.slow
def test_planning_states_tree_status_and_the_outcome_are_log_lines(logged_run):
    out, report = logged_run
    _summary, messages, metadata = _messages(out / "run.mcap")
    logs = [(m[3].name, m[3].message) for m in messages if m[0] == "/log"]
    assert logs[0] == ("planning", "(none) -> Scan")
    assert ("tree", "RUNNING: Escape Room -> Escape") in logs
    assert logs[-1] == ("run", "run ended: timeout")
    assert json.loads(metadata[REPORT_METADATA]["json"]) == json.loads((out / "report.json").read_text())


@pytest.mark.slow
def test_replay_redraws_run_png_from_the_log_alone(logged_run, tmp_path):
    out, _report = logged_run
    rp = read_log(out / "run.mcap")
    assert rp.world.n_walls > 0 and rp.caption.startswith("timeout")
    again = cv2.imread(str(replay_png(rp, tmp_path / "replay.png")))
    original = cv2.imread(str(out / "run.png"))
    assert again.shape == original.shape
    differ = np.any(again != original, axis=2).mean()
    assert differ < 0.01, differ               # only the path's sampling (per tick, not per path sample) differs
    video = replay_video(rp, tmp_path / "replay.mp4")
    cap = cv2.VideoCapture(str(video))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == len(rp.beliefs)


def test_a_log_of_the_json_schemas_before_the_sdk_still_replays(tmp_path):
    """tests/data/run-json-2026-12.mcap: the built-in escape room, 1 s, written by pico run --log at cff3f85."""
    from sim.builtin import builtin_world_path
    from sim.world import load_world

    old = DATA / "run-json-2026-12.mcap"
    summary, _m, _meta = _messages(old)
    assert {c.message_encoding for c in summary.channels.values()} == {"json"}
    rp = read_log(old)
    world = load_world(builtin_world_path("escape-room"))
    assert rp.world.n_walls == world.n_walls and rp.caption.startswith("timeout, after 1.0 s")
    assert len(rp.truth) == 21 and len(rp.scans) == 20 and len(rp.beliefs) >= 10
    assert rp.beliefs[-1][1].state and len(rp.beliefs[-1][1].segments) > 0
    assert replay_png(rp, tmp_path / "old.png").stat().st_size > 0


def test_replay_of_a_file_that_is_not_a_log_is_one_line_and_status_2(tmp_path, capsys):
    bad = tmp_path / "run.mcap"
    bad.write_text("not an mcap file")
    for path in (bad, tmp_path / "missing.mcap"):
        code = main(["replay", str(path)])
        err = capsys.readouterr().err
        assert code == 2 and len(err.strip().splitlines()) == 1 and str(path) in err, err


def test_the_foxglove_layout_names_only_channels_the_log_has():
    import re

    layout = json.loads((REPO / "docs" / "foxglove-layout.json").read_text())
    panels = layout["configById"]
    assert {p.split("!")[0] for p in panels} >= {"3D", "Plot", "StateTransitions", "RosOut"}
    named = set(re.findall(r'"(/[a-z_]+)[.{"]', json.dumps(panels).replace('\\"', '"')))
    named |= set(panels["3D!pico"]["topics"])
    assert named and named <= set(TOPICS), named - set(TOPICS)
