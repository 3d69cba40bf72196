"""Every HTML report the CLI writes, opened in a real browser (Debian's headless Chromium through
Playwright, no browser download): no console or page errors, every image decodes, nothing wider
than a desktop window, no two images on top of each other; the figures' own text (titles, axis
and tick labels) does not overlap, checked on matplotlib's laid-out figures."""

import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from matplotlib.layout_engine import ConstrainedLayoutEngine

from softenvs import report
from softenvs.cli import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None:  # CI installs it (.ci/run); elsewhere say how
    if os.environ.get("CI"):
        raise RuntimeError("chromium is missing: apt-get install -y chromium")
    pytest.skip("no chromium (apt-get install -y chromium)", allow_module_level=True)
sync_playwright = pytest.importorskip("playwright.sync_api").sync_playwright

WIDTH = 1280


def _texts(fig):
    """(text, extent, axes index, kind) of the visible, non-empty text of every axes (title,
    axis labels, tick labels) and the figure's suptitle."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    out = []
    for k, ax in enumerate(fig.axes):
        items = ([(ax.title, "title"), (ax.xaxis.label, "label"), (ax.yaxis.label, "label")]
                 + [(t, "xtick") for t in ax.get_xticklabels()]
                 + [(t, "ytick") for t in ax.get_yticklabels()])
        box = ax.get_window_extent(r)
        for t, kind in items:
            if not (t.get_visible() and t.get_text().strip()):
                continue
            e = t.get_window_extent(r)
            # a tick label matplotlib keeps for a tick beyond the view limits is not drawn
            if kind == "xtick" and not box.x0 - 1 <= (e.x0 + e.x1) / 2 <= box.x1 + 1:
                continue
            if kind == "ytick" and not box.y0 - 1 <= (e.y0 + e.y1) / 2 <= box.y1 + 1:
                continue
            out.append((t.get_text(), e, k, kind))
    if fig._suptitle is not None:
        out.append((fig._suptitle.get_text(), fig._suptitle.get_window_extent(r), -1, "title"))
    return out


def overlapping_labels(fig) -> list[tuple[str, str]]:
    """Pairs of texts whose boxes overlap by more than a pixel each way; an x and a y tick
    label of one axes meeting at its corner is matplotlib's normal layout, not counted."""
    texts = _texts(fig)
    bad = []
    for i in range(len(texts)):
        for j in range(i + 1, len(texts)):
            if texts[i][2] == texts[j][2] and {texts[i][3], texts[j][3]} == {"xtick", "ytick"}:
                continue
            a, b = texts[i][1], texts[j][1]
            ov_w = min(a.x1, b.x1) - max(a.x0, b.x0)
            ov_h = min(a.y1, b.y1) - max(a.y0, b.y0)
            if ov_w > 1 and ov_h > 1:  # more than a pixel each way
                bad.append((texts[i][0], texts[j][0]))  # noqa: PERF401
    return bad


@pytest.fixture
def checked_figures(monkeypatch):
    """Every figure a report embeds, with its overlapping label pairs."""
    seen = []
    png = report._png

    def wrapped(fig):
        assert isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine), fig
        seen.append((fig.get_suptitle() or (fig.axes[0].get_title() if fig.axes else ""),
                     overlapping_labels(fig)))
        return png(fig)

    monkeypatch.setattr(report, "_png", wrapped)
    return seen


def _open(pages: list[Path], shots: Path):
    results = {}
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        for html in pages:
            page = browser.new_page(viewport={"width": WIDTH, "height": 900})
            errors = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(html.as_uri())
            page.wait_for_load_state("load")
            imgs = page.evaluate("""Array.from(document.images).map(i => {
                const r = i.getBoundingClientRect();
                return {ok: i.complete && i.naturalWidth > 0, x0: r.left, y0: r.top + scrollY,
                        x1: r.right, y1: r.bottom + scrollY}; })""")
            width = page.evaluate("document.documentElement.scrollWidth")
            headings = page.evaluate("Array.from(document.querySelectorAll('h2')).map(h => h.textContent)")
            page.screenshot(path=str(shots / f"{html.stem}.png"), full_page=True)
            results[html.name] = {"errors": errors, "imgs": imgs, "width": width,
                                  "headings": headings}
            page.close()
        browser.close()
    return results


def _assert_page_ok(name, r):
    assert r["errors"] == [], (name, r["errors"])
    assert r["imgs"] and all(i["ok"] for i in r["imgs"]), (name, r["imgs"])
    assert r["width"] <= WIDTH, (name, r["width"])
    boxes = r["imgs"]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            a, b = boxes[i], boxes[j]
            assert min(a["y1"], b["y1"]) - max(a["y0"], b["y0"]) <= 1 or \
                min(a["x1"], b["x1"]) - max(a["x0"], b["x0"]) <= 1, (name, "images overlap")


def test_every_cli_report_renders_cleanly_in_chromium(tmp_path, checked_figures):
    flag = tmp_path / "flag.csv"
    paul = tmp_path / "paul.csv"
    assert main(["synth", "--commands", "14", "--effects", "creep", "--seed", "1",
                 "--out", str(flag)]) == 0
    assert main(["synth", "--env", "PaulSegment-v0", "--commands", "8", "--effects", "crosstalk",
                 "--out", str(paul)]) == 0
    pages = {"compare_flagship.html": ["compare", str(flag)],
             "compare_paul.html": ["compare", str(paul)],
             "diagnose_flagship.html": ["diagnose", str(flag), "--candidates", "creep,delay"],
             "diagnose_paul.html": ["diagnose", str(paul), "--candidates", "crosstalk"]}
    for name, argv in pages.items():
        assert main([*argv, "--report", str(tmp_path / name)]) == 0, name
    shots = tmp_path / "shots"
    shots.mkdir()
    results = _open([tmp_path / n for n in pages], shots)
    for name, r in results.items():
        _assert_page_ok(name, r)
    # the diagnosis pages lead with the verdict and the next command
    for name in ("diagnose_flagship.html", "diagnose_paul.html"):
        h = [x.lower() for x in results[name]["headings"]]
        assert h[0].startswith("verdict"), (name, h)
        assert any("next" in x for x in h[:3]), (name, h)
    assert checked_figures, "no figure was embedded"
    assert all(not bad for _, bad in checked_figures), [f for f in checked_figures if f[1]]
    # a second look by a person: the screenshots are kept under the test's tmp_path/shots
    assert all((shots / f"{Path(n).stem}.png").stat().st_size > 10_000 for n in pages)


def test_overlap_check_catches_overlapping_labels():
    """The label check itself: two axes' labels drawn on top of each other are found."""
    fig = report.plt.figure(figsize=(3, 2))
    a = fig.add_axes([0.1, 0.1, 0.8, 0.8])
    b = fig.add_axes([0.1, 0.1, 0.8, 0.8])
    a.set_title("a long title here")
    b.set_title("another long title")
    assert overlapping_labels(fig)
    report.plt.close(fig)
    fig, ax = report.plt.subplots(figsize=(4, 3), layout="constrained")
    ax.plot(np.arange(3))
    ax.set_title("ok")
    ax.set_xlabel("x (s)")
    assert overlapping_labels(fig) == []
    report.plt.close(fig)
