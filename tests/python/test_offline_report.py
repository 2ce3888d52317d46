"""REPORT.html survives being mailed (analysis/report.py write_html): the links to files beside REPORT.md
become their names, and in a real browser (headless chromium) every figure is loaded, not blank,
captioned by what it shows, and the page requests nothing outside itself."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from analysis import report  # noqa: E402
from browser import render  # noqa: E402


def test_links_to_files_beside_the_report_become_their_names():
    md = ("# Report\n\nIntro.\n\n![Fig. 1: the silo](figures/fig1.png)\n\nText (also as [PDF](figures/fig1.pdf)); "
          "see [tables/calibration.csv](tables/calibration.csv), [docs](https://example.org/x) and [below](#claims).\n")
    out = report.offline_markdown(md)
    assert "(also as PDF: `figures/fig1.pdf`)" in out and "see `tables/calibration.csv`," in out
    assert "![Fig. 1: the silo](figures/fig1.png)" in out                    # images stay: pandoc embeds them
    assert "[docs](https://example.org/x)" in out and "[below](#claims)" in out
    assert out.startswith("# Report\n\n" + report.OFFLINE_NOTE)


def test_the_page_renders_offline_in_chromium(tmp_path):
    (tmp_path / "figures").mkdir()
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot(np.arange(10), np.arange(10) ** 2)
    fig.savefig(tmp_path / "figures" / "fig1.png", dpi=60)
    fig.savefig(tmp_path / "figures" / "fig1.pdf")
    plt.close(fig)
    (tmp_path / "REPORT.md").write_text("# Reproduction report\n\nA line.\n\n### Fig. 1\n\n"
                                        "![Fig. 1: Q against h_o](figures/fig1.png)\n\nCaption (also as [PDF](figures/fig1.pdf))\n")
    report.write_html(tmp_path / "REPORT.md", tmp_path / "REPORT.html", "Reproduction report: run test")
    mailed = tmp_path / "mailed" / "REPORT.html"          # moved away from its figures
    mailed.parent.mkdir()
    (tmp_path / "REPORT.html").rename(mailed)
    seen = render(mailed)
    assert seen["title"] == "Reproduction report: run test"
    assert len(seen["images"]) == 1
    img = seen["images"][0]
    png = (tmp_path / "figures" / "fig1.png").read_bytes()          # its own size, from the PNG header
    size = (int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big"))
    assert img["complete"] and (img["width"], img["height"]) == size and img["flat"] is False, img
    assert img["source"].startswith("data:image/png")
    assert seen["captions"] == ["Fig. 1: Q against h_o"]
    assert seen["requests"] == [], seen["requests"]
    assert "href=\"figures/" not in mailed.read_text()                   # no link to a file left behind


def test_the_probe_sees_a_blank_figure(tmp_path):
    """The browser check itself: a flat (all white) image is reported as such."""
    fig = plt.figure(figsize=(1, 1))
    fig.savefig(tmp_path / "white.png", dpi=50)
    plt.close(fig)
    (tmp_path / "REPORT.md").write_text("# R\n\n![Blank](white.png)\n")
    report.write_html(tmp_path / "REPORT.md", tmp_path / "REPORT.html", "R")
    (img,) = render(tmp_path / "REPORT.html")["images"]
    assert img["complete"] and img["flat"] is True
