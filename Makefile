# One command each, from a fresh clone: `make demo` (the main job) and `make test` (every test).
# The interpreter: PYTHON when given, else the first of python3, python3.13, python3.12, python3.11
# that tools/check_python.py accepts (else python3, so that the check says what is wrong with it).
ifeq ($(origin PYTHON),undefined)
PYTHON := $(or $(shell for p in python3 python3.13 python3.12 python3.11; do \
	command -v $$p >/dev/null 2>&1 && $$p tools/check_python.py --quiet 2>/dev/null && { echo $$p; break; }; \
	done),python3)
endif
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.irb140-installed
ORACLES := $(VENV)/.irb140-oracles

.PHONY: setup oracles demo test unit lessons lab lab-reset solutions assignments collect autograde grades \
	return-feedback formgrader bench check-lock clean

setup: $(STAMP)

$(STAMP): requirements.txt pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "make: no '$(PYTHON)' found: install Python 3.11, 3.12 or 3.13 (Debian 12: apt install python3 python3-venv), or name one with make PYTHON=/path/to/python3" >&2; exit 1; }
	@$(PYTHON) tools/check_python.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

# the test-only oracles (Pinocchio, example-robot-data; requirements-oracles.txt): `make test` only
oracles: $(ORACLES)

$(ORACLES): requirements-oracles.txt $(STAMP)
	$(PY) -m pip install --quiet -r requirements.txt -r requirements-oracles.txt
	touch $(ORACLES)

demo: setup
	$(PY) -m irb140 demo

test: unit lessons

unit: setup oracles
	$(PY) -m pytest -q tests
	$(PY) -m pytest -q --doctest-modules irb140 -p no:cacheprovider

lessons: setup
	$(PY) -m pytest -q --nbval notebooks --nbval-sanitize-with notebooks/sanitize.cfg -p no:cacheprovider

# JupyterLab on lab/, a git-ignored copy of the lessons (a student's edits are never overwritten);
# EXCHANGE names the course's nbgrader exchange for the lab's nbgrader_config.py (written once)
lab: setup
	IRB140_EXCHANGE="$$EXCHANGE" $(PY) tools/lab.py start lab

# LESSON reaches the script as one argument through the environment, never through the shell's parser
lab-reset: setup
	$(PY) tools/lab.py reset "$$LESSON" lab

# the graded course (nbgrader) in COURSE (default course/, git-ignored); its exchange is EXCHANGE
# (default COURSE/exchange). COURSE and EXCHANGE reach the script through the environment, never the
# shell's parser. FORCE=1 rebuilds source notebooks a teacher edited.
COURSE ?= course
export COURSE EXCHANGE FORCE

# the student versions in COURSE/release/, built by nbgrader's generate_assignment from source notebooks
# made of the lessons, their answers and rubrics, and released to the exchange
assignments: setup
	IRB140_EXCHANGE="$$EXCHANGE" IRB140_FORCE="$$FORCE" $(PY) tools/course.py release "$$COURSE"

# what the students submitted, from the exchange into COURSE/submitted/<student>/<lesson>/
collect: setup
	$(PY) tools/course.py collect "$$COURSE"

# grade COURSE/submitted/ apart from the students (a bubblewrap sandbox per answer): scores in
# COURSE/grades.csv, each exercise and what was flagged in COURSE/grading/report.csv, nbgrader's feedback
# pages in COURSE/feedback/
autograde: setup
	$(PY) tools/course.py autograde "$$COURSE"

# COURSE/grades.csv again, with the marks given to the written answers in Formgrader
grades: setup
	$(PY) tools/course.py grades "$$COURSE"

# the feedback pages back to the students through the exchange
return-feedback: setup
	$(PY) tools/course.py return "$$COURSE"

# JupyterLab in COURSE with nbgrader's teacher tools: the written answers are marked in Formgrader
formgrader: setup
	$(PY) tools/course.py formgrader "$$COURSE"

# the solved lessons in notebooks/solutions/, built from the lessons and notebooks/solutions/answers.py
solutions: setup
	$(PY) tools/make_solutions.py
	cd notebooks/solutions && for nb in [0-9][0-9]_*.ipynb; do ../../$(VENV)/bin/jupyter nbconvert --to notebook --execute --inplace $$nb || exit 1; done

# the study goes to a new folder under results/runs/; the stored study in results/ stays as it is
# (to refresh it: python -m irb140 bench all --results results --replace)
bench: setup
	$(PY) -m irb140 bench all

check-lock: setup
	$(PY) .ci/check_lock.py

# only what the build and the demo made: never the stored study (results/*.json, its figures) or lab/
clean:
	rm -rf $(VENV) .pytest_cache *.egg-info results/runs results/summary.json results/irb140_demo.html
	rm -f results/trajectory_*.csv results/fig5_torques.png results/fig6_power.png results/fig7_energy.png
	rm -f results/bench_demo.json results/bench_demo_growth.png results/bench_demo_crossover.png
	find irb140 tests tools -name __pycache__ -type d -prune -exec rm -rf {} +
