"""`lamina report`: a self-contained page for a small run (simulate, segment, mesh), the
PNG encoder against zlib's own decoding, and the page opened in headless Chromium: it
loads, every image shows (the page's own load check), no console errors, nothing fetched
from the network."""

import os
import re
import shutil
import subprocess
import zlib

import lamina
import numpy as np
import pytest
from lamina.report import png_bytes, render


def test_png_round_trip():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, size=(7, 5, 3), dtype=np.uint8)
    b = png_bytes(img)
    assert b[:8] == b"\x89PNG\r\n\x1a\n"
    # IHDR: 5 × 7, 8-bit RGB; IDAT: filter byte 0 then the row, per row
    assert int.from_bytes(b[16:20], "big") == 5 and int.from_bytes(b[20:24], "big") == 7
    i = b.index(b"IDAT")
    n = int.from_bytes(b[i - 4:i], "big")
    raw = zlib.decompress(b[i + 4:i + 4 + n])
    rows = np.frombuffer(raw, np.uint8).reshape(7, 1 + 15)
    assert np.all(rows[:, 0] == 0) and np.array_equal(rows[:, 1:].reshape(7, 5, 3), img)


def test_render_puts_the_nearest_point_in_front():
    # two points on one line of sight of the front view (the camera at azimuth −90°,
    # elevation 25°): the one toward the camera hides the other
    a, e = np.radians(-90), np.radians(25)
    eye = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    p = np.array([eye, -eye, [1.0, 0.0, 1.0], [-1.0, 0.0, -1.0]])
    c = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, 0, 0], [0, 0, 0]])
    img = render(p, c, "front", size=(41, 41))
    red = np.argwhere((img[:, :, 0] == 255) & (img[:, :, 2] == 0))
    blue = np.argwhere((img[:, :, 2] == 255) & (img[:, :, 0] == 0))
    assert len(red) == 1 and len(blue) == 0


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("run")
    res = lamina.simulate(lamina.load_scene("builtin:jug"), seed=0)
    res.write(d)
    lamina.segment(res.cloud).write(d / "segment")
    from lamina.reconstruct import reconstruct_dir

    reconstruct_dir(d / "segment", d / "meshes", res.cloud)
    return d


def test_report_cli(run_dir, cli, tmp_path):
    r = cli("report", str(run_dir), "--out", str(tmp_path / "r.html"), timeout=200)
    assert r.returncode == 0, r.stderr
    page = (tmp_path / "r.html").read_text()
    assert page.count("<img ") >= 9  # cloud, objects, a mesh: three views each
    assert "data:image/png;base64," in page and "<svg" in page
    assert not re.search(r"(src|href)=[\"']https?:", page)  # nothing from the network
    assert "chamfer_mm" in page  # the mesh evaluated against truth/
    r = cli("report", str(tmp_path / "nothing"))
    assert r.returncode == 1 and "nothing: no such file" in r.stderr
    (tmp_path / "empty").mkdir()
    r = cli("report", str(tmp_path / "empty"))
    assert r.returncode == 1 and "nothing to report" in r.stderr


def _chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("LAMINA_REQUIRE_CHROMIUM") == "1":
            pytest.fail("chromium is required (LAMINA_REQUIRE_CHROMIUM=1) but absent")
        pytest.skip("Debian's chromium is not installed (apt-get install chromium; .ci/run does)")
    return exe


@pytest.mark.timeout(180)
def test_report_in_headless_chromium(run_dir, tmp_path):
    exe = _chromium()
    page = tmp_path / "r.html"
    from lamina.report import write_report

    write_report(run_dir, page)
    r = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0",
                        "--virtual-time-budget=5000", "--dump-dom", page.as_uri()],
                       capture_output=True, text=True, timeout=150)
    assert r.returncode == 0, r.stderr[-2000:]
    m = re.search(r'<body[^>]*data-images="(\d+)"[^>]*data-images-ok="(\w+)"', r.stdout)
    assert m, r.stdout[:500]
    assert int(m.group(1)) >= 9 and m.group(2) == "yes"
    console = [x for x in r.stderr.splitlines() if "CONSOLE" in x]
    assert not [x for x in console if re.search(r"error|uncaught", x, re.I)], console
