"""Recognition: query() against `bisector query --json`, key-frames, DTW, the database."""
import json

import numpy as np
import pytest

import bisector


def test_motion_query_matches_cli(cli, dataset):
    _, sessions, db = dataset
    for session in sessions[:2]:
        js = json.loads(cli("query", "--db", db, "--session", session, "--json", "-k", 4).stdout)
        py = bisector.query(str(db), session=str(session), k=4)
        assert len(py) == len(js["results"]) == 4
        for a, b in zip(py, js["results"]):
            assert set(a) == set(b)
            for key in ("rank", "clip", "class", "object", "session", "segment"):
                assert a[key] == b[key], key
            assert a["distance"] == pytest.approx(b["distance"], rel=1e-8)
        # Leave-in: the session's own clip is its nearest neighbour.
        assert py[0]["session"] == str(session) and py[0]["distance"] == pytest.approx(0.0, abs=1e-9)


def test_frame_query_matches_cli(cli, dataset):
    _, sessions, db = dataset
    spec = f"{sessions[2]}:20"
    js = json.loads(cli("query", "--db", db, "--frame", spec, "--json", "-k", 0).stdout)
    py = bisector.Database(str(db)).query(frame=spec, k=0)
    assert [r["clip"] for r in py] == [r["clip"] for r in js["results"]]
    assert [r["keyframe"] for r in py] == [r["keyframe"] for r in js["results"]]
    np.testing.assert_allclose([r["distance"] for r in py], [r["distance"] for r in js["results"]], rtol=1e-8)


def test_database(cli, dataset):
    _, sessions, db = dataset
    d = bisector.Database(str(db), read_only=True)
    info = d.info()
    assert info["clip_count"] == 5
    clips = d.clips()
    assert len(clips) == 5 and all(len(c["keyframe_times"]) >= 1 for c in clips)
    assert sorted(c["session"] for c in clips) == sorted(map(str, sessions))
    assert d.log() == []
    with pytest.raises(bisector.Error):
        bisector.Database(str(sessions[0]), read_only=True)


def test_keyframes_and_dtw(dataset):
    _, sessions, _ = dataset
    s = bisector.open_session(str(sessions[0]))
    feats = bisector.features(s.frames()[::6])
    kf = bisector.keyframes(feats)
    assert len(kf) >= 2 and kf == sorted(kf) and kf[-1] < len(feats)
    seq = [feats[i] for i in kf]
    assert bisector.dtw_distance(seq, seq) == 0.0
    other = bisector.features(bisector.open_session(str(sessions[3])).frames()[::6])
    oseq = [other[i] for i in bisector.keyframes(other)]
    d = bisector.dtw_distance(seq, oseq)
    assert d > 0 and d == pytest.approx(bisector.dtw_distance(oseq, seq))
    sv = bisector.state_vectors(seq)
    assert sv.shape[0] == len(seq) and sv.dtype == np.float32
