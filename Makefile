# ceer: every target installs what it needs into $(VENV) first.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.ceer-installed
TORCH_PIN := torch==2.13.0

.PHONY: install system-deps assets test test-slow train train-teacher table1 bench lint clean

install: $(STAMP)

# torch first, pinned: a bare `torch` requirement would pull a multi-GB CUDA build
$(STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check $(TORCH_PIN)
	$(PY) -m pip install -q --disable-pip-version-check -e '.[dev,render,export]'
	touch $(STAMP)

# headless rendering (MP4s of `ceer-eval tracking --video`, `ceer-motions play --mp4`), ffprobe and a
# virtual display for the viewer's test: Debian's libosmesa6, ffmpeg and xvfb, installed when missing (as root; otherwise a note, and the
# rendering tests skip)
system-deps:
	@missing=""; ldconfig -p | grep -q libOSMesa || missing="$$missing libosmesa6"; \
	command -v ffprobe >/dev/null || missing="$$missing ffmpeg"; \
	command -v xvfb-run >/dev/null || missing="$$missing xvfb"; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && apt-get install -y -qq $$missing >/dev/null; \
	  else echo "note: missing Debian packages:$$missing (not root: install them to render videos)" >&2; fi; \
	fi

# the G1 model, the walker's locomotion expert and the motion library (pinned G1 clips, retargeted
# human clips, the procedural folders of motion_data/generated.yaml), cached in $$CEER_CACHE_DIR
# (default ~/.cache/ceer)
assets: install
	$(VENV)/bin/ceer-assets fetch
	$(VENV)/bin/ceer-assets fetch-expert
	$(VENV)/bin/ceer-motions fetch
	$(VENV)/bin/ceer-motions generate-all

test: assets system-deps
	$(PY) -m pytest -q

test-slow: assets system-deps
	$(PY) -m pytest -q -m slow

# the main job: the EE-root student's two stages from the shipped teacher (resumable: run it again)
train: assets
	$(VENV)/bin/ceer-train $(ARGS)

# the shipped teacher's recipe from scratch (17,251 iterations; resumable: run it again)
train-teacher: assets
	$(VENV)/bin/ceer-train stage=teacher $(ARGS)

# paper Table I: the no-force teacher, then the three ablation students on their stated budgets
# (conf/ablation/, the three at once, one thread each), then the table against the shipped student
# (resumable: run it again)
TABLE1_RUNS := checkpoints/student runs/student/no_fq-seed0 runs/student/no_force-seed0 runs/student/e2e-seed0
table1: assets
	$(VENV)/bin/ceer-train stage=teacher ablation=no_force $(ARGS)
	$(VENV)/bin/ceer-train -m hydra/launcher=ceer_joblib hydra.launcher.n_jobs=3 env.sim_threads=1 \
	  learner_threads=1 stage=student ablation=no_fq,no_force,e2e seed=0 $(ARGS)
	$(VENV)/bin/ceer-eval table1 --runs $(TABLE1_RUNS) --motions $${CEER_CACHE_DIR:-$$HOME/.cache/ceer}/motions/eval_tasks \
	  --episodes 48 --num-envs 24 --out eval_out/table1
bench: assets
	$(PY) -m ceer_rl.bench $(ARGS)

lint: install
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
