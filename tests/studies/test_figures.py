"""The figures say what their data say: Figure 15 puts a generation with no feasible candidate above its scale,
Figure 17 has the paper's own bars beside the project's for the paper's model, and no label leaves its figure."""

import types

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")


def _inside(fig, artist) -> bool:
    fig.canvas.draw()
    box, frame = artist.get_window_extent(), fig.bbox
    return box.x0 >= frame.x0 - 0.5 and box.y0 >= frame.y0 - 0.5 and box.x1 <= frame.x1 + 0.5 and \
        box.y1 <= frame.y1 + 0.5  # fmt: skip


def test_figure15_puts_all_penalised_generations_above_the_scale_and_names_the_last_feasible_best():
    from wavecat.orchestrator.studies.plots import convergence_figure, plt

    best = [10.0, 10.0, 1.2, 1.1, 1.05, 10.0]  # generations 0, 1 and 5: every member penalised
    mean = [np.nan, np.nan, 1.5, 1.3, 1.2, np.nan]
    fig = convergence_figure(best, mean, penalty=10.0)
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert list(lines["best"].get_xdata()) == [2, 3, 4] and list(lines["best"].get_ydata()) == [1.2, 1.1, 1.05]
    marks = next(ln for label, ln in lines.items() if label.startswith("no feasible candidate"))
    assert list(marks.get_xdata()) == [0, 1, 5] and set(marks.get_ydata()) == {0.97}  # axes fraction: at the top
    assert marks.get_transform() == ax.get_xaxis_transform() and marks.get_marker() == "^"
    assert ax.get_ylim()[1] < 10.0  # the penalty is off the scale, above it
    assert len(ax.patches) == 3  # a shaded band per penalised generation
    (note,) = ax.texts
    assert note.get_text() == "best 1.05000" and note.xy == (4, 1.05)  # the last feasible best, not generation 5
    assert _inside(fig, ax.yaxis.label) and _inside(fig, ax.title)
    plt.close(fig)


def _cmp(preset: str, kind: str = "quarter"):
    red = {"acc": 60.0, "travel": 50.0, "pontoon": 20.0}
    return types.SimpleNamespace(reduction_pct=red, discrete={"reduction_pct": red}, kind=kind,
                                 lyapunov={"reduction_pct": {"acc": 61.0, "travel": 51.0, "pontoon": 21.0}},
                                 preset=preset, weights_label="e = (1, 2, 3)")  # fmt: skip


@pytest.mark.parametrize("preset", ["paper-as-printed", "paper-reported"])
def test_figure17_has_the_papers_own_bars_for_the_papers_model(preset):
    from wavecat.orchestrator.studies.plots import comparison_bars_figure, plt
    from wavecat.presets import REPORTED_REDUCTION_PCT

    fig = comparison_bars_figure(_cmp(preset))
    ax = fig.axes[0]
    groups = {c.get_label(): [p.get_height() for p in c.patches] for c in ax.containers}
    paper = next(h for label, h in groups.items() if label.startswith("the paper"))
    want = [1 - REPORTED_REDUCTION_PCT[k] / 100 for k in ("acc", "travel", "pontoon")]
    assert paper == pytest.approx(want, abs=1e-12)  # 0.1418, 0.1497, 0.7558: the paper's section 5
    assert len(groups) == 5 and groups["passive"] == [1.0, 1.0, 1.0]
    assert _inside(fig, ax.get_legend()) and _inside(fig, ax.title)
    plt.close(fig)
    other = comparison_bars_figure(_cmp("wamv-12m"))  # a craft the paper never had: no bars of the paper
    assert not any(c.get_label().startswith("the paper") for c in other.axes[0].containers)
    plt.close(other)
    whole = comparison_bars_figure(_cmp(preset, kind="whole"))  # the paper's figures are the quarter vessel's
    assert not any(c.get_label().startswith("the paper") for c in whole.axes[0].containers)
    plt.close(whole)
