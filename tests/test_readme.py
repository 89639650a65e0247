"""The README's measured figures are the stored results, printed by `python -m irb140 bench report`."""

import re
from pathlib import Path

from irb140.study.report import measured_markdown

ROOT = Path(__file__).resolve().parent.parent


def test_the_readme_table_is_what_bench_report_prints_from_the_stored_results():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"<!-- measured:begin -->\n(.*?)\n<!-- measured:end -->", readme, re.DOTALL)
    assert block, "README.md lacks the <!-- measured:begin --> ... <!-- measured:end --> block"
    assert block.group(1) == measured_markdown(ROOT / "results"), \
        "README.md's measured table differs from `python -m irb140 bench report`: paste its output"


def test_the_readme_points_at_nothing_outside_the_repository():
    assert "../shared" not in (ROOT / "README.md").read_text()


def test_the_readme_states_the_gradings_points_and_bounds_as_the_code_has_them():
    from irb140.exercises.grading import exercises
    from irb140.exercises.sandbox import Limits
    from irb140.exercises.similarity import COPY
    readme = (ROOT / "README.md").read_text()
    catalogue = exercises()
    stated = (f"the RNEA {catalogue['rnea'].points:g}, M(q) by Algorithm 1 {catalogue['mass_matrix'].points:g}, "
              f"a pendulum by hand {catalogue['pendulum'].points:g}, …; "
              f"{sum(e.points for e in catalogue.values()):g} in all")
    assert stated in " ".join(readme.split()), stated
    assert f"memory ({Limits().memory_bytes >> 30} GB)" in readme
    assert f"{COPY:.0%} of the syntax tree".replace("%", " %") in readme
