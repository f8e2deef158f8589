"""Sessions: the samples against `bisector export csv`, metadata against `bisector info
--json`, frames, and writing segments (read back by `bisector annotate --list`)."""
import json

import numpy as np
import pytest

import bisector

CSV_COLUMNS = ["sensor_id", "status", "quality", "frame_no", "device_time", "host_time",
               "x", "y", "z", "qw", "qx", "qy", "qz"]


def export_csv(cli, path):
    text = cli("export", "csv", path).stdout
    lines = text.splitlines()
    assert lines[0].split(",") == CSV_COLUMNS
    rows = [l.split(",") for l in lines[1:]]
    return rows


def test_sample_table_matches_export_csv(cli, dataset):
    path = dataset[1][0]
    rows = export_csv(cli, path)
    t = bisector.open_session(str(path)).sample_table()
    assert len(t) == len(rows) > 0
    status = {n: i for i, n in enumerate(bisector.status_names)}
    np.testing.assert_array_equal(t["sensor_id"], [int(r[0]) for r in rows])
    np.testing.assert_array_equal(t["status"], [status[r[1]] for r in rows])
    np.testing.assert_array_equal(t["frame_no"], [int(r[3]) for r in rows])
    # %.17g round-trips doubles exactly: compare bit for bit.
    for i, name in enumerate(CSV_COLUMNS[4:], start=4):
        np.testing.assert_array_equal(t[name], np.array([float(r[i]) for r in rows]), err_msg=name)
    np.testing.assert_array_equal(t["quality"], np.array([float(r[2]) for r in rows], dtype=np.float32))


def test_sample_grid_matches_export_csv(cli, dataset):
    path = dataset[1][1]
    rows = export_csv(cli, path)
    s = bisector.open_session(str(path))
    g = s.samples()
    n, S, seven = g["pose"].shape
    assert (S, seven) == (16, 7)
    assert list(g["sensor_ids"]) == s.rig.sensor_ids
    col = {int(sid): j for j, sid in enumerate(g["sensor_ids"])}
    # One row per run of one frame_no, in file order.
    frame_rows = []
    for r in rows:
        if not frame_rows or frame_rows[-1] != int(r[3]):
            frame_rows.append(int(r[3]))
    assert list(g["frame_no"]) == frame_rows
    row = -1
    last = None
    seen = np.zeros((n, S), dtype=bool)
    for r in rows:
        if int(r[3]) != last:
            row, last = row + 1, int(r[3])
        j = col[int(r[0])]
        seen[row, j] = True
        np.testing.assert_array_equal(g["pose"][row, j], [float(v) for v in r[6:13]])
        assert g["host_time"][row, j] == float(r[5])
        assert bisector.status_names[g["status"][row, j]] == r[1]
    # Cells without a reading are NaN with status 255.
    assert np.all(g["status"][~seen] == 255)
    assert np.all(np.isnan(g["pose"][~seen]))


def test_metadata_matches_info(cli, dataset):
    path = dataset[1][0]
    info = json.loads(cli("info", "--json", path).stdout)
    s = bisector.open_session(str(path))
    flat = json.dumps(info)
    assert s.metadata["subject"] in flat and s.metadata["object"] in flat
    assert s.sample_count == len(s) > 0
    summary = s.summary()
    assert summary["samples"] == s.sample_count
    assert s.rig.object == s.metadata["object"]
    assert len(s.segments) >= 1 and s.segments[0]["end"] > s.segments[0]["start"]
    assert s.damage is None


def test_frames(dataset):
    s = bisector.open_session(str(dataset[1][0]))
    frames = s.frames()
    assert len(frames) == s.summary()["frames"]
    f = frames[3]
    assert f.bones.shape == (14, 7) and f.object.shape == (7,)
    # Unit quaternions, times increasing.
    assert np.allclose(np.linalg.norm(f.bones[:, 3:], axis=1), 1.0, atol=1e-6)
    assert frames[4].time > frames[3].time
    assert s.frame(3).frame_no == f.frame_no
    with pytest.raises(bisector.Error, match="does not exist"):
        s.frame(len(frames))


def test_annotate_round_trip(cli, session_copy):
    s = bisector.open_session(str(session_copy))
    t0 = s.start_time
    before = len(s.segments)
    sid = s.annotate(t0 + 0.1, t0 + 0.5, "pick_up", "box")
    assert len(s.segments) == before + 1
    listed = cli("annotate", session_copy, "--list").stdout
    assert "pick_up" in listed and str(sid) in listed
    again = bisector.open_session(str(session_copy))
    assert [a["id"] for a in again.segments] == [a["id"] for a in s.segments]
    s.remove_segment(sid)
    assert len(bisector.open_session(str(session_copy)).segments) == before
    with pytest.raises(bisector.Error):
        s.remove_segment(sid)
