# D-LGP reactive TAMP stack. `make run` does the main job, `make test` the tests; both set up first.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
BIN := $(VENV)/bin
STAMP := $(VENV)/.setup-stamp
PACKAGES := $(wildcard ros2_ws/src/*/setup.py)
# No DDS traffic may leave the loopback interface; MuJoCo renders headless.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export RMW_IMPLEMENTATION := rmw_fastrtps_cpp
export MUJOCO_GL := egl

.PHONY: setup test lint typecheck run run-loop run-open-loop bench bench-tables bench-loop clean

setup: $(STAMP)

$(STAMP): requirements.txt $(PACKAGES)
	@command -v python3 >/dev/null || { echo "python3 (>= 3.11) is required"; exit 1; }
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-deps --no-build-isolation --config-settings editable_mode=lenient $(foreach p,$(PACKAGES),-e $(dir $(p)))
	@touch $(STAMP)
	@echo "set up: $(VENV) (activate with: source $(VENV)/bin/activate)"

lint: setup
	$(BIN)/ruff check ros2_ws/src tests
	$(BIN)/ruff format --check ros2_ws/src tests

typecheck: setup
	$(BIN)/mypy

test: lint typecheck
	$(BIN)/pytest

# The main job (docs/launcher.md): the reactive stack closed loop on Tower-Tool-4. The four nodes run as
# processes (sim, perception, control, the 10 Hz planner), the sim in lock-step with the controller;
# once the first action is done the tower's top block is teleported out of the arm's reach, and the
# planner re-plans from what the camera sees (a pull with the hook). Report, logs, bag and video in
# out/run/.
run: setup
	@mkdir -p out
	$(BIN)/dlgp-gen tower_tool 4 --seed 0 -o out/tower_tool-4-s0.json
	rm -rf out/run
	$(BIN)/dlgp run out/tower_tool-4-s0.json --disturb ros2_ws/src/dlgp_bringup/examples/tower_tool-4-s0-out-of-reach.yaml --out out/run --record out/run/bag --video out/run/run.mp4
	@echo "report: out/run/report.md (and report.json)"
	@echo "video:  out/run/run.mp4 (camera view beside a 3D view, the current action on it)"
	@echo "logs:   out/run/*.log; bag: out/run/bag"

run-loop: run

# The same problem open loop, without ROS: one plan (DTS + full optimisation) carried out by the
# controller in MuJoCo on ground-truth poses.
run-open-loop: setup
	@mkdir -p out
	$(BIN)/dlgp-gen tower_tool 4 --seed 0 -o out/tower_tool-4-s0.json
	$(BIN)/dlgp-plan out/tower_tool-4-s0.json -o out/tower_tool-4-s0.plan.json --full-opt --plot out/tower_tool-4-s0.png
	$(BIN)/dlgp-validate out/tower_tool-4-s0.json out/tower_tool-4-s0.plan.json
	$(BIN)/dlgp-execute out/tower_tool-4-s0.json out/tower_tool-4-s0.plan.json -o out/tower_tool-4-s0.mp4
	@echo "plan:    out/tower_tool-4-s0.plan.json, picture: out/tower_tool-4-s0.png"
	@echo "video:   out/tower_tool-4-s0.mp4 (the plan carried out by the controller in MuJoCo)"

# The committed figures of docs/benchmarks.md (each bench rewrites only its own marked section).
bench: setup
	$(BIN)/dlgp-bench --table 3 --seeds 15 --clock cpu --out docs/benchmarks.md
	$(BIN)/dlgp-bench --table 3 --seeds 15 --clock cpu --rules panda --tag panda --csv docs/benchmarks/planner-panda.csv --out docs/benchmarks.md
	$(BIN)/dlgp-sim-bench --out docs/benchmarks.md
	$(BIN)/dlgp-perception-bench --out docs/benchmarks.md
	$(BIN)/dlgp-control-bench --seeds 10 --ros-seconds 30 --rtf 1 0.5 --out docs/benchmarks.md
	$(BIN)/dlgp-execute-bench --seeds 20 --jobs 2 --out docs/benchmarks.md
	$(BIN)/dlgp-dts-bench --draws 1000 --rules spec --tag spec --jobs 2 --resume --out docs/benchmarks.md
	$(BIN)/dlgp-dts-bench --draws 1000 --rules spec --tag spec-op50 --rows op-50 --jobs 2 --out docs/benchmarks.md
	$(BIN)/dlgp-dts-bench --draws 100 --rules panda --tag panda --jobs 2 --resume --out docs/benchmarks.md
	$(BIN)/dlgp-dts-bench --reference 300 --jobs 2 --out docs/benchmarks.md
	$(BIN)/dlgp-bench --table 2 --seeds 15 --jobs 2 --out docs/benchmarks.md

# The paper's Table I in full, with its 100 s MBTS limit on each run's CPU time: about 4 hours on 2
# cores, resumable (runs of the same limit, clock and planner code already in the CSV are kept).
# Tables II and III (minutes; Table II on wall clock: IPOPT's own limit is a wall-clock one) are part of
# make bench.
bench-tables: setup
	$(BIN)/dlgp-bench --table 1 --seeds 15 --jobs 2 --clock cpu --resume --out docs/benchmarks.md
	$(BIN)/dlgp-bench --table 1 --methods DTS --tag dts --seeds 15 --clock cpu --out docs/benchmarks.md

# The closed loop (docs/closed-loop-bench.md): 10 seeds of OP-6, OP-12, Tower-4, Tower-8 and
# Tower-Tool-4 and of the adversarial OP-6, Tower-8 and Tower-Tool-4 under 4 conditions, each episode a `dlgp run` with perception (3-6 min of wall time each
# on a 2-core machine: hours). Resumable: an episode whose folder holds a report is not run again.
bench-loop: setup
	$(BIN)/dlgp-loop-bench --seeds 10 --budget 120 --timeout 900 --runs out/loop-bench --out docs/closed-loop-bench.md --csv docs/benchmarks/closed-loop.csv

clean:
	rm -rf out build install log .pytest_cache .mypy_cache .ruff_cache
