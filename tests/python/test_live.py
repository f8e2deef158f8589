"""bisector.live(): events from a replayed session, the interaction log, and the GIL released
while the pipeline runs."""
import shutil
import threading
import time

import bisector


def test_live_replay_events(dataset, tmp_path):
    _, sessions, db = dataset
    dbc = tmp_path / "copy.db"
    shutil.copy(db, dbc)
    events = list(bisector.live(f"replay:{sessions[0]}?factor=0", db=str(dbc)))
    assert events, "a clip of the database replayed against it is recognised"
    e = events[0]
    assert e["type"] == "interaction" and e["end"] >= e["start"] and 0 <= e["score"] < 1
    log = bisector.Database(str(dbc)).log()
    assert len(log) == len(events)
    assert {x["class"] for x in log} == {x["class"] for x in events}


def test_live_features_and_counters(dataset):
    _, sessions, _ = dataset
    it = bisector.live(f"replay:{sessions[1]}?factor=0", features=True)
    items = list(it)
    assert items and all(x["type"] == "feature" for x in items)
    c = it.counters
    assert c["features"] == len(items) and c["samples"] > 0
    assert not it.running


def test_gil_released_while_live_iterates(dataset):
    """A Python thread keeps counting while the main thread waits in the live iterator."""
    _, sessions, _ = dataset
    count = 0
    stop = False

    def spin():
        nonlocal count
        while not stop:
            count += 1

    # Real time (factor 1): the stream takes seconds, the iterator waits for its items.
    it = bisector.live(f"replay:{sessions[0]}?factor=1", features=True)
    t = threading.Thread(target=spin)
    t.start()
    waited = 0.0
    progress = 0
    try:
        for _ in range(15):
            before = count
            t0 = time.monotonic()
            next(it)
            waited += time.monotonic() - t0
            progress += count - before
    finally:
        stop = True
        t.join()
        it.close()
    assert waited > 0.2, waited
    # With the GIL held in next(), the counter could only move at the interpreter's switch
    # interval (5 ms) between our own bytecodes; released, it runs the whole wait.
    assert progress > 10000 * waited, (progress, waited)


def test_live_close_early(dataset):
    _, sessions, _ = dataset
    it = bisector.live(f"replay:{sessions[0]}?factor=1", features=True)
    next(it)
    t0 = time.monotonic()
    it.close()
    assert time.monotonic() - t0 < 5
    assert not it.running
