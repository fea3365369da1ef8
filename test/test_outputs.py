"""Plots (thesis layout) and videos (MuJoCo off-screen renderer) of runs."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from hexapod_bringup.scenario.inprocess import run_inprocess
from hexapod_bringup.scenario.plots import plot_series, series_from_arrays
from hexapod_bringup.scenario.spec import load_scenario

SHORT = textwrap.dedent("""
    name: short_pendulum
    duration: 1.0
    settle_time: 0.2
    timeline:
      - {t: 0.0, speed: 0.2, heading: 0.0, turn_rate: 0.0}
    simulator: {pendulum: true}
    options: {balance: true}
""")


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("sc") / "short.yaml"
    path.write_text(SHORT)
    frames, sims = [], []
    metrics, arrays = run_inprocess(load_scenario(path), frames=frames, fps=10.0, sim_out=sims)
    return metrics, arrays, frames, sims[0]


def test_plot_has_all_panels(short_run, tmp_path):
    import matplotlib.image as mpimg

    _, arrays, _, _ = short_run
    png = tmp_path / "plot.png"
    panels = plot_series(series_from_arrays(arrays), png, "short")
    # x-y path, speed / direction / turn rate, z / roll / pitch, walk state, pendulum.
    assert panels == 9
    image = mpimg.imread(png)
    assert image.shape[0] > 500 and image.shape[1] > 500


def test_video_has_the_expected_frame_count(short_run, tmp_path):
    import imageio.v3 as iio

    from hexapod_bringup.scenario.video import render_video

    _, _, frames, sim = short_run
    assert len(frames) == 10                    # 1 s of simulation at 10 frames per second
    path = tmp_path / "video.mp4"
    assert render_video(sim.model, frames, path, fps=10.0, width=320, height=240) == 10
    count = sum(1 for _ in iio.imiter(path))
    assert count == 10
    first = next(iter(iio.imiter(path)))
    assert first.shape == (240, 320, 3) and float(np.std(first)) > 5.0   # not a blank frame


def test_plot_titles_end_on_a_whole_sentence_or_a_whole_word():
    """Every scenario's plot title: its name, then its description's first sentence.

    A sentence longer than 100 characters is cut after a whole word and ends with "...";
    "eq. 6.1" does not end a sentence. (Before, the title was cut at 90 characters
    mid-word: "... heading 0, turn rate 0. The".)
    """
    from pathlib import Path

    from hexapod_bringup.scenario.runner import plot_title

    assert plot_title("s", "Thesis Fig. 1: walk by eq. 6.1 here. Then more.") == \
        "s: walk by eq. 6.1 here."
    assert plot_title("s", "a " * 80) == "s: " + "a " * 49 + "a ..."
    for path in sorted((Path(__file__).parent.parent / "config" / "scenarios").glob("*.yaml")):
        sc = load_scenario(path)
        title = plot_title(sc.name, sc.description)
        text = title[len(sc.name) + 2:]
        words = " ".join(sc.description.split(": ", 1)[-1].split())
        assert title.startswith(sc.name + ": ") and len(text) <= 104, title
        if text.endswith(" ..."):
            assert (words + " ").startswith(text[:-4] + " "), title     # whole words
        else:
            assert text.endswith(".") and words.startswith(text), title
