"""Features: ibs() and the feature against `bisector ibs` (feature.json, ibs.ply), the body and
object sampling, the frame distance."""
import json

import numpy as np
import pytest

import bisector


def read_ply_faces(path):
    lines = path.read_text().splitlines()
    end = lines.index("end_header")
    nv = int(next(l for l in lines if l.startswith("element vertex")).split()[2])
    nf = int(next(l for l in lines if l.startswith("element face")).split()[2])
    faces = []
    for l in lines[end + 1 + nv:end + 1 + nv + nf]:
        v = l.split()
        k = int(v[0])
        faces.append((k, float(v[k + 4]), int(v[k + 5])))  # count, weight, region
    return faces


@pytest.fixture(scope="module")
def one_frame(dataset, tmp_path_factory):
    """A frame of the first clip with a valid feature, and `bisector ibs`'s output for it."""
    session = dataset[1][0]
    s = bisector.open_session(str(session))
    frames = s.frames()
    n = len(frames) // 2
    out = tmp_path_factory.mktemp("ibs")
    from conftest import run_cli
    # The PLY and JSON alone: they are what is compared, and a bisector built without Cairo
    # (BISECTOR_WITH_CAIRO=OFF) writes them only with --no-png.
    run_cli("ibs", f"{session}:{n}", "--out", out, "--level", 3, "--no-png")
    return frames[n], out


def test_feature_matches_cli_json(one_frame):
    frame, out = one_frame
    js = json.loads((out / "feature.json").read_text())
    f = bisector.feature(frame)
    assert f.valid and js["valid"]
    assert f.frame_no == js["frame_no"]
    for level, lv in enumerate(js["levels"], start=1):
        names = bisector.region_names(level)
        assert list(lv["V"].keys()) == names
        np.testing.assert_allclose(f.V[level - 1], [lv["V"][k] for k in names], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(f.pfh, js["pfh"], rtol=1e-6, atol=1e-9)
    assert f.ibs["ridges"] == js["ibs"]["ridges"]
    assert f.ibs["area"] == pytest.approx(js["ibs"]["area"], rel=1e-7)
    assert f.pfh.sum() == pytest.approx(1.0, abs=1e-5)


def test_ibs_arrays_match_cli_ply(one_frame):
    frame, out = one_frame
    a = bisector.ibs(frame)
    faces = read_ply_faces(out / "ibs.ply")
    R = len(a["weights"])
    assert R == len(faces) == a["feature"].ibs["ridges"]
    counts = np.diff(a["polygon_start"])
    np.testing.assert_array_equal(counts, [c for c, _, _ in faces])
    np.testing.assert_allclose(a["weights"], [w for _, w, _ in faces], rtol=1e-6, atol=1e-12)
    np.testing.assert_array_equal(a["regions"][:, 2], [r for _, _, r in faces])  # --level 3
    assert a["faces"].shape == (int((counts - 2).sum()), 3)
    assert a["faces"].max() < len(a["vertices"])
    assert a["vertices"].shape[1] == 3 and np.isfinite(a["vertices"]).all()
    assert a["regions"].shape == (R, 5)
    for level in range(5):
        assert a["regions"][:, level].max() < bisector.level_sizes[level]
    # The region weights of the feature are the ridge weights summed per region, normalised.
    v3 = np.bincount(a["regions"][:, 2], weights=a["weights"], minlength=14)
    np.testing.assert_allclose(v3 / v3.sum(), a["feature"].V[2], rtol=1e-4, atol=1e-6)


def test_views_and_copies(one_frame):
    frame, _ = one_frame
    f = bisector.feature(frame)
    v = f.V[3]
    assert not v.flags.writeable and v.base is not None
    with pytest.raises(ValueError):
        v[0] = 1.0
    del f
    assert np.isfinite(v).all()  # the view keeps its Feature alive


def test_engine_sampling(dataset):
    s = bisector.open_session(str(dataset[1][0]))
    e = bisector.FeatureEngine(s.rig)
    b = e.body_samples()
    assert b["points"].shape[0] == b["labels"].shape[0] > 100
    assert set(np.unique(b["labels"][:, 2])) == set(range(14))
    o = e.object_samples()
    assert o is not None and o["points"].shape[1] == 3 and len(o["mesh_triangles"]) > 0
    frames = s.frames()[::10]
    feats = e.features(frames, threads=2)
    one = [e.feature(fr) for fr in frames]
    for x, y in zip(feats, one):
        np.testing.assert_array_equal(x.pfh, y.pfh)


def test_frame_distance(dataset):
    s = bisector.open_session(str(dataset[1][0]))
    frames = s.frames()
    a, b = bisector.feature(frames[5]), bisector.feature(frames[-5])
    assert bisector.frame_distance(a, a) == 0.0
    d = bisector.frame_distance(a, b)
    assert d == pytest.approx(bisector.frame_distance(b, a))
    assert d > 0
    assert d == pytest.approx(0.05 * bisector.d_multi(a, b) + 0.95 * bisector.d_pfh(a, b))
    assert bisector.pfh(frames[5]) == pytest.approx(list(a.pfh))
