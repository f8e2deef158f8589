"""bisector.live(): events from a replayed session, the interaction log, and the GIL released
while the pipeline runs."""
import json
import pathlib
import shutil
import sys
import threading
import time

import pytest

import bisector


def loose_config(tmp_path):
    """The bundled pipeline config with one loose threshold for every class: 5 clips are too
    few for the thresholds the database would compute, and the test wants events."""
    default = pathlib.Path(bisector.data_dir()[0]) / "pipeline" / "default.toml"
    text = default.read_text()
    assert "override_threshold = 0.0" in text
    path = tmp_path / "loose.toml"
    path.write_text(text.replace("override_threshold = 0.0", "override_threshold = 2.0"))
    return path


def test_live_replay_events_match_cli(cli, dataset, tmp_path):
    _, sessions, db = dataset
    cfg = loose_config(tmp_path)
    for session in sessions[:2]:
        spec = f"replay:{session}?factor=0"
        lines = cli("live", "--source", spec, "--db", db, "--object", "*", "--config", cfg,
                    "--json", "-", "--no-log").stdout.splitlines()
        want = [json.loads(l) for l in lines if '"type":"interaction"' in l]
        dbc = tmp_path / "copy.db"
        shutil.copy(db, dbc)
        got = list(bisector.live(spec, db=str(dbc), object="*", config=bisector.Config(str(cfg))))
        assert want and len(got) == len(want), (got, want)
        for g, w in zip(got, want):
            assert g["type"] == "interaction"
            assert (g["class"], g["object"], g["best_clip"]) == (w["label"], w["object"], w["best_clip"])
            assert g["start"] == pytest.approx(w["start"], abs=1e-3)
            assert g["end"] == pytest.approx(w["end"], abs=1e-3)
            assert g["score"] == pytest.approx(w["score"], abs=1e-4)
        # Logged into the database, as `bisector live` does.
        log = bisector.Database(str(dbc)).log()
        assert sorted(x["class"] for x in log) == sorted(x["class"] for x in got)
        dbc.unlink()


def test_live_features_and_counters(dataset):
    _, sessions, _ = dataset
    it = bisector.live(f"replay:{sessions[1]}?factor=0", features=True)
    items = list(it)
    assert items and all(x["type"] == "feature" for x in items)
    c = it.counters
    assert c["features"] == len(items) and c["samples"] > 0
    assert not it.running


def test_gil_released_while_live_iterates(dataset, tmp_path):
    """A Python thread keeps counting while the main thread waits in the live iterator.

    One long wait: the clip replayed in real time gives its first (and only) interaction
    after about 5 s. Were the GIL held during it, the counter could only run in the
    interpreter's 5 ms switch slices around the call; released, it runs at its free speed
    (measured first, during a sleep) for the whole wait, minus what the pipeline's threads take
    of the cores."""
    _, sessions, db = dataset
    count = 0
    stop = False

    def spin():
        nonlocal count
        while not stop:
            count += 1

    t = threading.Thread(target=spin, daemon=True)
    it = bisector.live(f"replay:{sessions[0]}?factor=1", db=str(db), object="*", log=False,
                       config=bisector.Config(str(loose_config(tmp_path))))
    try:
        t.start()
        b = count
        time.sleep(0.2)  # sleeping releases the GIL: the counter's free speed
        free_rate = (count - b) / 0.2
        b, t0 = count, time.monotonic()
        ev = next(it)
        waited = time.monotonic() - t0
        progress = count - b
    finally:
        stop = True
        t.join()
        it.close()
    assert ev["type"] == "interaction"
    assert waited > 1.0, waited
    assert progress > 0.2 * free_rate * waited, (progress, free_rate, waited)


def test_live_close_early(dataset):
    _, sessions, _ = dataset
    it = bisector.live(f"replay:{sessions[0]}?factor=1", features=True)
    next(it)
    t0 = time.monotonic()
    it.close()
    assert time.monotonic() - t0 < 5
    assert not it.running
