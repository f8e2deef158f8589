"""Bad input raises bisector.Error carrying the message (and offset) the command line prints
after 'bisector: error: '."""
import pytest

import bisector


def cli_error(cli, *args):
    p = cli(*args, check=False)
    assert p.returncode != 0
    line = [l for l in p.stderr.splitlines() if l.startswith("bisector: error: ")]
    assert line, p.stderr
    return line[-1][len("bisector: error: "):]


def test_missing_session(cli, tmp_path):
    path = tmp_path / "missing.bsn"
    with pytest.raises(bisector.Error) as e:
        bisector.open_session(str(path))
    assert str(e.value) == cli_error(cli, "export", "csv", path)
    assert e.value.where == str(path)
    assert isinstance(e.value, RuntimeError)


def test_not_a_session(cli, tmp_path):
    path = tmp_path / "garbage.bsn"
    path.write_bytes(b"this is not a session file at all, just some bytes" * 4)
    with pytest.raises(bisector.Error) as e:
        bisector.open_session(str(path))
    assert str(e.value) == cli_error(cli, "export", "csv", path)
    assert e.value.offset is not None and "byte" in str(e.value)


def test_truncated_header(cli, dataset, tmp_path):
    path = tmp_path / "cut.bsn"
    path.write_bytes(dataset[1][0].read_bytes()[:40])
    with pytest.raises(bisector.Error) as e:
        bisector.open_session(str(path))
    assert str(e.value) == cli_error(cli, "export", "csv", path)


def test_query_errors(cli, dataset, tmp_path):
    session = dataset[1][0]
    missing = tmp_path / "none.db"
    with pytest.raises(bisector.Error) as e:
        bisector.query(str(missing), session=str(session))
    assert str(e.value) == cli_error(cli, "query", "--db", missing, "--session", session)
    db = dataset[2]
    with pytest.raises(bisector.Error) as e:
        bisector.query(str(db), frame=f"{session}:100000")
    assert str(e.value) == cli_error(cli, "query", "--db", db, "--frame", f"{session}:100000")
    with pytest.raises(bisector.Error) as e:
        bisector.query(str(db), session=str(session), method="no_such_method")
    assert str(e.value) == cli_error(cli, "query", "--db", db, "--session", session, "--method", "no_such_method")


def test_bad_config_and_rig(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[feature]\nlevels = 'many'\n")
    with pytest.raises(bisector.Error, match="bad.toml"):
        bisector.Config(str(bad))
    with pytest.raises(bisector.Error, match="cannot open rig config"):
        bisector.load_rig(str(tmp_path / "none.toml"))
    with pytest.raises(bisector.Error, match="level must be"):
        bisector.region_names(7)


def test_live_bad_source():
    it = bisector.live("no-such-source:x")
    with pytest.raises(bisector.Error):
        next(it)
