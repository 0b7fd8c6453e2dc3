"""The batch report as a study document: report.md and a self-contained report.html with the
same content, figures only where they say something, galleries drawn from track.json under
--no-logs, paired statistics and the ladder section; deterministic."""

from __future__ import annotations

import html
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

import nav
from dnfsim.batch import run_batch
from dnfsim.batch.figures import arrival_rates, top_view
from dnfsim.batch.report import build_report
from tests.dnfsim.batch.batch_folder import batch_folder, short_paper

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """kinematic, c172p and J3Cub on the c172p approach and a short paper case, k x bank
    (bank is ignored by the kinematic model), a single-valued duration; no logs."""
    folder = tmp_path_factory.mktemp("study")
    approach = nav.load_scenario(ROOT / "scenarios" / "c172p-approach.toml")
    batch = batch_folder(
        folder,
        'name = "study"\nseed = 3\nmodels = ["kinematic", "jsbsim:c172p", "jsbsim:J3Cub"]\n'
        'scenarios = ["?-*.toml"]\n[sweep]\n"navigation.k" = [4, 5]\n'
        '"flight.bank" = ["coordinated", "paper"]\n"simulation.duration" = [60.0]\n',
        {"a-approach.toml": approach, "b-paper.toml": short_paper(20.0)},
    )
    out = folder / "out"
    summary = run_batch(batch, out, workers=2, progress=False, logs=False)
    assert summary.errors == 0 and summary.total == 4 + 16
    return out


def _section(markdown: str, heading: str) -> str:
    start = markdown.index(heading)
    end = markdown.find("\n## ", start + 1)
    return markdown[start : end if end > 0 else None]


def test_html_is_self_contained_with_the_same_content(study):
    md = (study / "report.md").read_text()
    page = (study / "report.html").read_text()
    assert not re.search(r"https?://|<link|<script|url\(", page)
    sources = re.findall(r'src="([^"]*)"', page)
    assert sources and all(s.startswith("data:image/png;base64,") for s in sources)
    assert len(sources) == md.count("![")
    assert "href=" not in page
    for heading in re.findall(r"^#+ (.*)$", md, flags=re.M):
        assert html.escape(heading.replace("`", "")) in re.sub(r"</?code>", "", page)
    cells = {c.strip() for line in md.splitlines() if line.startswith("| ")
             for c in line.strip("|").split(" | ")}  # fmt: skip
    text = html.unescape(re.sub(r"<[^>]+>", "\n", page))
    missing = [c for c in cells if c and c.replace("\\|", "|") not in text]
    assert not missing


def test_figures_only_for_varied_parameters_and_models_they_affect(study):
    names = {p.name for p in (study / "figures").glob("*.png")}
    assert "outcomes_vs_navigation_k.png" in names and "outcomes_vs_flight_bank.png" in names
    assert not any("duration" in n for n in names)  # single-valued sweep key: no figure
    md = (study / "report.md").read_text()
    bank = _section(md, "## Outcomes against bank translation")
    assert "| kinematic |" not in bank and "The kinematic model ignores bank translation" in bank
    assert "| kinematic |" in _section(md, "## Outcomes against exponent k")
    assert "## Outcomes against simulation duration" not in md


def test_wilson_intervals_and_metric_tables(study):
    md = (study / "report.md").read_text()
    overall = _section(md, "## Outcomes per model")
    assert re.search(r"\| jsbsim:c172p \| 8 \| \d+ \(\d+ % \[\d+–\d+\]\)", overall)
    flight = _section(md, "## jsbsim:c172p: deviation and capture")
    assert "(units)" in flight and " m) |" in flight and "capture-time ratio" in flight
    assert "throttle saturated" in flight
    kinematic = _section(md, "## kinematic: final errors and convergence")
    assert "final position error (units)" in kinematic and "final azimuth error (deg)" in kinematic
    assert "bank translation" not in kinematic  # a parameter it ignores


def test_paired_and_ladder_sections(study):
    md = (study / "report.md").read_text()
    paired = _section(md, "## Paired comparisons")
    assert "### kinematic twin of jsbsim:c172p vs jsbsim:c172p" in paired
    assert "### jsbsim:c172p vs jsbsim:J3Cub" in paired
    assert "McNemar" in paired and "median of B - A" in paired
    ladder = _section(md, "## Ladder: where the outcome changes")
    assert "| kinematic twin |" in ladder and "| jsbsim:J3Cub |" in ladder
    assert "cases first losing arrived here" in ladder
    assert (study / "figures" / "ladder_increments.png").exists()


def test_worst_cases_gallery_from_track_json_without_logs(study):
    assert not list(study.glob("cases/*/*/run.mcap"))
    for model in ("kinematic", "jsbsim-c172p", "jsbsim-J3Cub"):
        assert (study / "figures" / f"worst_{model}.png").exists()
    md = (study / "report.md").read_text()
    assert "## jsbsim:J3Cub: worst runs" in md and "closest approach (units)" in md


def test_report_rebuilds_identically(study):
    before = (study / "report.md").read_text(), (study / "results.csv").read_bytes()
    build_report(study)
    assert ((study / "report.md").read_text(), (study / "results.csv").read_bytes()) == before


def test_top_view_shows_obstacles_at_the_paths_altitude():
    scenario = nav.load_scenario(ROOT / "scenarios" / "paper.toml")
    ob = scenario.workspace.obstacles[0]  # centre (-60, 60, 20), radius 15
    # a straight path past the obstacle, 9 units above its centre: cross-section radius 12
    path = np.array([[-60.0 + t, 60.0 - t, ob.center_ned[2] - 9.0] for t in range(-40, 41)])
    ax = Figure().subplots()
    top_view(ax, scenario, {"kinematic": [], "jsbsim:c172p": path.tolist()}, "jsbsim:c172p")
    circles = [(p.center, p.radius, p.get_fill()) for p in ax.patches if hasattr(p, "radius")]
    at = [(r, fill) for c, r, fill in circles if np.allclose(c, (60.0, -60.0))]
    assert (15.0, False) in at  # its full extent, as an outline
    assert any(fill and r == pytest.approx(12.0) for r, fill in at)  # the cross-section
    # passing wholly above it: the outline only
    ax = Figure().subplots()
    above = path - [0.0, 0.0, 20.0]
    top_view(ax, scenario, {"jsbsim:c172p": above.tolist()}, "jsbsim:c172p")
    at = [p for p in ax.patches if hasattr(p, "radius") and np.allclose(p.center, (60.0, -60.0))]
    assert [p.get_fill() for p in at] == [False]


def test_the_arrival_chart_of_one_law_on_two_aircraft_lays_out():
    """A suite's pooled arrival chart with one law and two aircraft: every panel wide
    enough for its tick label, one legend for all, no collapsed layout (it warned, and drew
    the legend over the points, in a 2.7 in wide figure)."""
    cell = {"runs": 20, "statuses": {"arrived": {"rate": 0.5, "low": 0.3, "high": 0.7}}}
    aircraft, rungs = ["J3Cub", "t6texan2"], ["envelope", "jsbsim"]
    board = {"laws": ["dnf-fixedwing+backup"], "aircraft": aircraft, "rungs": rungs,
             "pooled": [{**cell, "law": "dnf-fixedwing+backup", "aircraft": a, "rung": r}
                        for a in aircraft for r in rungs]}  # fmt: skip
    fig = arrival_rates(board)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig.canvas.draw()
    assert fig.get_figwidth() >= 1.2 + 2 * 2.4
    assert len(fig.legends) == 1 and not any(ax.get_legend() for ax in fig.axes)
