"""examples/plot_regions.py runs on a clip and writes a PNG."""
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_plot_regions(dataset, tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "regions.png"
    p = subprocess.run([sys.executable, str(ROOT / "examples" / "plot_regions.py"), str(dataset[1][0]),
                        "-o", str(out), "--every", "10"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "features of" in p.stdout
