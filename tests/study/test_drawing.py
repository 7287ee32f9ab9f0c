"""The drawing pool: the same bytes as drawing in this process, and a dead worker is one line."""

from __future__ import annotations

import os

import pytest

from precrash import run_study
from precrash.errors import PrecrashError
from precrash.report.case_plot import story_of
from precrash.report.drawing import Drawer
from precrash.report.figures import figure_jobs, render_figure, submit_figures
from precrash.report.gallery import draw_picture
from precrash.study.model import study_from_dict

from .conftest import small_study


@pytest.fixture(scope="module")
def jobs(case_store):
    results = run_study(study_from_dict(small_study(case_store)), workers=1, progress=False)
    chosen = dict(list(figure_jobs(results.outcomes, tuple(results.parameters)).items())[:3])
    return chosen, story_of("default", "SYN0010", system="two-stage")


@pytest.mark.usefixtures("drawing_cache_off")
def test_the_pool_draws_the_same_bytes_as_this_process(jobs):
    figures, story = jobs
    with Drawer(1) as here, Drawer(2) as pool:
        pending = {name: (here.submit(render_figure, job, name), pool.submit(render_figure, job, name)) for name, job in figures.items()}
        pictures = here.submit(draw_picture, story, "png", 90, True), pool.submit(draw_picture, story, "png", 90, True)
        for name, (mine, theirs) in pending.items():
            assert mine.result() == theirs.result(), name
            assert set(mine.result()) == {"png", "svg"}
        assert pictures[0].result() == pictures[1].result()
    assert set(submit_figures(Drawer(1), figures)) == set(figures)


def test_a_worker_that_dies_is_one_line():
    with Drawer(2) as pool:
        job = pool.submit(os._exit, 3)
        with pytest.raises(PrecrashError, match="a drawing process died"):
            job.result()
