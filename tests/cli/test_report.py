"""The main job's report from a real (small) run: the headline, the paper-vs-ours table with
marks, the figures embedded in a standalone HTML page, the provenance."""

import base64
import math
from html.parser import HTMLParser
from pathlib import Path

import pytest

from asvrl.cli import main
from asvrl.cli.report import TOLERANCE, within, write_main_report


def test_tolerance_by_hand():
    assert TOLERANCE["ER"] == (0.20, 0.10)
    assert within("ER", 0.30, 0.21)  # 0.09 <= max(0.042, 0.10)
    assert not within("ER", 0.43, 2.22)  # 1.79 > max(0.444, 0.10)
    assert within("NE", 38.0, 32.52) and not within("NE", 40.0, 32.52)  # 20 % of 32.52 = 6.5
    assert not within("SR", math.nan, 1.0)


class _Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.srcs, self.tags = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "img":
            self.srcs.append(dict(attrs)["src"])


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("main")
    tiny = ["--num-envs", "64", "--iterations", "2", "--steps-per-env", "8", "--minibatches", "2", "--compile", "false",
            "--eval-every", "0", "--no-progress"]  # fmt: skip
    main(["train", *tiny, "--out", str(out / "rate_limited")])
    main(["train", *tiny, "--no-rate-limit", "--out", str(out / "no_rate_limit")])
    main(["ablation", "--policy", str(out / "rate_limited" / "policy.pt"), "--policy-norate",
          str(out / "no_rate_limit" / "policy.pt"), "--conditions", "01-Ideal", "03-NoRateLim", "07-ThrLoE50",
          "--stages", "1", "--no-progress", "--out", str(out / "ablation")])  # fmt: skip
    main(["export", str(out / "rate_limited" / "checkpoint.pt"), "--out", str(out / "export")])
    md, html = write_main_report(out, "A test run.", "asvrl reproduce (test)", "now", {"train": 1.0, "ablation": 2.0})
    return out, md.read_text(), html.read_text()


def test_the_report_has_the_headline_and_the_compact_table(small_run):
    out, md, _ = small_run
    head = md.split("## Headline", 1)[1].split("##", 1)[0]
    assert "Stage 1 against the paper's simulation column" in head and "cells within tolerance" in head
    assert "central finding" in head and "**not judged** (the rate-limited policy does not solve the task yet" in head
    assert "01-Ideal, stage 1: NT" in head and "(paper 1.9)" in head  # the paper's 01 row, read from its table
    table = md.split("### Stage 1", 1)[1].split("###", 1)[0]
    rows = [ln for ln in table.splitlines() if ln.startswith("| 0")]
    assert [r.split("|")[1].strip() for r in rows] == ["01-Ideal", "03-NoRateLim", "07-ThrLoE50"]
    assert all(r.count("✓") + r.count("✗") == len(TOLERANCE) for r in rows)
    assert "(2.22)" in rows[1]  # the paper's 03 ER beside ours
    assert "## Provenance" in md and "- Commit:" in md and "- Versions: Python" in md and "cores" in md
    assert "(+-" not in md and "\n# " not in md.split("\n", 1)[1]  # no glitches, one H1
    assert "trained under `train-authors`" in md  # the bundle's manifest records the training condition


def test_the_html_page_opens_alone_with_every_figure_inline(small_run):
    out, md, html = small_run
    p = _Images()
    p.feed(html)
    assert {"table", "h1", "h2", "img"} <= set(p.tags)
    linked = [ln.split("](", 1)[1].rstrip(")") for ln in md.splitlines() if ln.startswith("![")]
    assert linked and all((out / rel).is_file() for rel in linked)
    assert len(p.srcs) == len(linked)
    for src in p.srcs:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_mark_says_better_or_worse_than_the_paper_and_the_html_colours_it():
    from asvrl.cli.report import compact_table, mark, to_html

    assert mark("NT", 1.0, 2.0, True) == "✓"
    assert mark("NT", 1.0, 2.0, False) == "✗ better" and mark("NT", 3.0, 2.0, False) == "✗ worse"  # lower is better
    assert mark("SR", 0.5, 1.0, False) == "✗ worse" and mark("SR", 1.0, 0.5, False) == "✗ better"  # higher is better
    row = {"experiment": "01-Ideal", **{f"s1_{k}": v for k, v in (("NT", 1.0), ("NE_20Hz", 80.0), ("ER", 0.1), ("FD", 0.05),
                                                                  ("PD_path", 0.3), ("SR", 1.0))}}  # fmt: skip
    paper = {"01-Ideal": {f"sim_{k}": v for k, v in (("NT", 1.05), ("NE", 32.5), ("ER", 0.9), ("FD", 0.05), ("PD", 0.3),
                                                     ("SR", 1.0))}}  # fmt: skip
    lines, counts = compact_table([row], paper, 1)
    cells = [c.strip() for c in lines[-1].split("|")[2:-1]]
    assert cells[1].endswith("✗ worse") and cells[2].endswith("✗ better") and cells[0].endswith("✓")
    html = to_html("\n".join(lines), Path("."))
    assert '<span class="worse">✗ worse</span>' in html and '<span class="better">✗ better</span>' in html
    assert '<span class="ok">✓</span>' in html and ".worse{color:#cf222e" in html
