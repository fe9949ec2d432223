# perceive: two commands on a fresh machine — `make demo` (the main job end to end, everything
# that exists so far) and `make test` (format check, clippy with -D warnings, every test).
# Both install what they need. `make bench` runs the criterion benches beside the peers.

SHELL := /bin/bash
CARGO ?= cargo
TARGET_DIR := $(or $(CARGO_TARGET_DIR),target)
VENV := $(TARGET_DIR)/venv
PY_PIN := $(VENV)/pin/bin/python
PY_CLIENTS := $(VENV)/clients/bin/python
# Debian packages the build needs (none beyond the toolchain yet); installed when missing.
APT_PACKAGES := pkg-config
# Extra packages for the benchmark peers (Eigen headers for native Pinocchio).
APT_BENCH_PACKAGES := pkg-config libeigen3-dev g++

.PHONY: all demo test bench golden deps deps-bench apt fmt clippy clean peers

all: test

deps:
	@$(MAKE) --no-print-directory apt PACKAGES="$(APT_PACKAGES)"

deps-bench:
	@$(MAKE) --no-print-directory apt PACKAGES="$(APT_BENCH_PACKAGES)"

apt:
	@missing=""; for p in $(PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi

fmt:
	$(CARGO) fmt --all -- --check

clippy: deps
	$(CARGO) clippy --release --all-targets -- -D warnings

test: deps fmt clippy $(PY_CLIENTS)
	PERCEIVE_PYTHON=$(abspath $(PY_CLIENTS)) PERCEIVE_REQUIRE_PYTHON=1 $(CARGO) test --release

# Python test clients (the official mcap readers) in a venv under the build directory.
$(PY_CLIENTS): tests/clients/requirements.txt
	python3 -m venv $(VENV)/clients
	$(VENV)/clients/bin/pip install -q -r tests/clients/requirements.txt
	touch $(PY_CLIENTS)

demo: deps
	$(CARGO) build --release
	$(TARGET_DIR)/release/perceive inspect robot robots/human_arm_7dof.urdf
	$(TARGET_DIR)/release/perceive identify --urdf robots/human_arm_7dof.urdf --trials 6 --seed 1 -o reports/identify
	$(TARGET_DIR)/release/perceive inspect robot robots/pneumatic_arm.urdf
	for rod in 1 3 decoy 4; do \
	  $(TARGET_DIR)/release/perceive sim --scenario scenarios/mounoud_bower.toml --object $$rod --trials 8 -o reports/sim/mounoud_bower_rod_$$rod || exit 1; \
	done
	$(TARGET_DIR)/release/perceive sim --scenario scenarios/elbow_step.toml -o reports/sim/elbow_step
	$(TARGET_DIR)/release/perceive sim --scenario scenarios/free_120s.toml -o reports/sim/free_120s
	for rod in 1 2 3; do \
	  $(TARGET_DIR)/release/perceive record --scenario scenarios/free_holding_120s.toml --object $$rod --seed $$rod -o datasets/free_holding_obj$$rod.mcap || exit 1; \
	done
	$(TARGET_DIR)/release/perceive record --scenario scenarios/mounoud_bower.toml --object 3 --seed 1 -o datasets/mounoud_bower_obj3.mcap
	$(TARGET_DIR)/release/perceive inspect datasets/mounoud_bower_obj3.mcap

# Python venv with Pinocchio (the peer and the golden-fixture generator).
$(PY_PIN):
	python3 -m venv $(VENV)/pin
	$(VENV)/pin/bin/pip install -q -r benches/peers/requirements.txt

golden: $(PY_PIN)
	$(PY_PIN) tests/fixtures/pinocchio/generate.py > tests/fixtures/pinocchio/human_arm_7dof.json.tmp
	mv tests/fixtures/pinocchio/human_arm_7dof.json.tmp tests/fixtures/pinocchio/human_arm_7dof.json

peers: deps-bench $(PY_PIN)
	bash benches/peers/run_peers.sh $(PY_PIN) $(TARGET_DIR)/peers

bench: deps peers
	PERCEIVE_PEER_DIR=$(TARGET_DIR)/peers $(CARGO) bench --bench dynamics --bench sim --bench dataset

clean:
	$(CARGO) clean
