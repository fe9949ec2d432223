# perceive: two commands on a fresh machine — `make demo` (the main job end to end, everything
# that exists so far) and `make test` (format check, clippy with -D warnings, every test).
# Both install what they need. `make bench` runs the criterion benches beside the peers.

SHELL := /bin/bash
CARGO ?= cargo
TARGET_DIR := $(or $(CARGO_TARGET_DIR),target)
VENV := $(TARGET_DIR)/venv
PY_PIN := $(VENV)/pin/bin/python
PY_CLIENTS := $(VENV)/clients/bin/python
PY_TORCH := $(VENV)/torch/bin/python
PY_CV := $(VENV)/cv/bin/python
# Debian packages the build needs (OpenCV 4.6 with contrib, PCL 1.13, libclang for the
# opencv crate's binding generator); installed when missing.
APT_PACKAGES := pkg-config g++ clang libclang-dev libopencv-dev libpcl-dev libeigen3-dev
# Extra packages for the benchmark peers (Eigen headers for native Pinocchio).
APT_BENCH_PACKAGES := pkg-config libeigen3-dev g++

.PHONY: all demo test bench fuzz fuzz-tools fuzz-pack fuzz-coverage golden deps deps-bench apt fmt clippy check-gpu clean peers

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
	$(CARGO) clippy --release --workspace --all-targets -- -D warnings

test: deps fmt clippy check-gpu $(PY_CLIENTS)
	python3 fuzz/corpus/generate.py --check
	python3 fuzz/dictionary.py --check
	PERCEIVE_PYTHON=$(abspath $(PY_CLIENTS)) PERCEIVE_REQUIRE_PYTHON=1 $(CARGO) test --release --workspace

# The GPU training backend compiles (wgpu; CUDA's build script downloads LLVM, so it is built
# only where that is possible: `cargo build -p perceive-train --features cuda`).
check-gpu:
	$(CARGO) check --release -p perceive-train --features wgpu

# Python test clients (the official mcap readers) in a venv under the build directory.
$(PY_CLIENTS): tests/clients/requirements.txt
	python3 -m venv $(VENV)/clients
	$(VENV)/clients/bin/pip install -q -r tests/clients/requirements.txt
	touch $(PY_CLIENTS)

demo: deps
	$(CARGO) build --release --workspace
	$(TARGET_DIR)/release/perceive inspect robot robots/human_arm_7dof.urdf
	$(TARGET_DIR)/release/perceive identify --urdf robots/human_arm_7dof.urdf --trials 6 --seed 1 -o reports/identify
	$(TARGET_DIR)/release/perceive affordance all --seed 1 -o reports/affordance
	$(TARGET_DIR)/release/perceive inspect robot robots/pneumatic_arm.urdf
	for rod in 1 3 decoy 4; do \
	  $(TARGET_DIR)/release/perceive sim --scenario scenarios/mounoud_bower.toml --object $$rod --trials 8 -o reports/sim/mounoud_bower_rod_$$rod || exit 1; \
	done
	$(TARGET_DIR)/release/perceive sim --scenario scenarios/elbow_step.toml -o reports/sim/elbow_step
	$(TARGET_DIR)/release/perceive measure-rod --scenario scenarios/mounoud_bower.toml --rod 1 2 3 decoy 4 --seed 1 -o reports/vision/table_5_3
	$(TARGET_DIR)/release/perceive measure-rod --pcd tests/fixtures/pcl-table-cylinders/table_scene_mug_stereo_textured.pcd --object any -o reports/vision/mug
	$(TARGET_DIR)/release/perceive sim --scenario scenarios/free_120s.toml -o reports/sim/free_120s
	$(TARGET_DIR)/release/perceive tune --adaptive --scenario scenarios/mounoud_bower.toml --objects 1 2 3 -o reports/tuning
	for rod in 1 2 3 4; do \
	  $(TARGET_DIR)/release/perceive record --scenario scenarios/free_holding_120s.toml --object $$rod --seed $$rod --seconds 600 -o datasets/free_holding_obj$$rod.mcap || exit 1; \
	done
	$(TARGET_DIR)/release/perceive record --scenario scenarios/free_holding_120s.toml --object decoy --seed 7 -o datasets/free_holding_objdecoy.mcap
	$(TARGET_DIR)/release/perceive record --scenario scenarios/free_holding_120s.toml --object 3 --seed 33 -o datasets/free_holding_obj3_held_out.mcap
	$(TARGET_DIR)/release/perceive record --scenario scenarios/mounoud_bower.toml --object 3 --seed 1 -o datasets/mounoud_bower_obj3.mcap
	$(TARGET_DIR)/release/perceive inspect datasets/mounoud_bower_obj3.mcap
	for rod in 1 2 3 4; do \
	  $(TARGET_DIR)/release/perceive-train expert --config train/configs/expert.toml --dataset datasets/free_holding_obj$$rod.mcap --out checkpoints/expert_obj$$rod || exit 1; \
	done
	$(TARGET_DIR)/release/perceive-train gating --config train/configs/gating.toml --expert checkpoints/expert_obj1 checkpoints/expert_obj2 checkpoints/expert_obj3 --dataset datasets/free_holding_obj1.mcap datasets/free_holding_obj2.mcap datasets/free_holding_obj3.mcap --out checkpoints/gating
	$(TARGET_DIR)/release/perceive-train expert --with-features --config train/configs/expert.toml --dataset datasets/free_holding_obj1.mcap datasets/free_holding_obj2.mcap datasets/free_holding_obj3.mcap --out checkpoints/expert_with_features
	$(TARGET_DIR)/release/perceive-train gating --config train/configs/gating_linear.toml --expert checkpoints/expert_obj1 checkpoints/expert_obj2 checkpoints/expert_obj3 --dataset datasets/free_holding_obj1.mcap datasets/free_holding_obj2.mcap datasets/free_holding_obj3.mcap --out checkpoints/gating_linear
	$(TARGET_DIR)/release/perceive-train evaluate --checkpoint checkpoints/expert_obj3 checkpoints/gating checkpoints/gating_linear checkpoints/expert_with_features --dataset datasets/free_holding_obj3_held_out.mcap datasets/free_holding_obj4.mcap datasets/free_holding_objdecoy.mcap datasets/free_holding_obj3.mcap --out reports/training/held_out
	$(TARGET_DIR)/release/perceive-eval run --suite eval/suites/mounoud_bower.toml -o eval/reports/mounoud_bower_single
	$(TARGET_DIR)/release/perceive-eval replicate --suite eval/suites/mounoud_bower.toml --pipelines 3 --work reports/replication -o eval/reports/mounoud_bower
	$(TARGET_DIR)/release/perceive saliency fit-sun --images tests/fixtures/saliency-mit1003/stimuli -o checkpoints/sun_mit1003/sun.json
	$(TARGET_DIR)/release/perceive saliency map tests/fixtures/saliency-nus-scene/stimuli/001.jpg --model emi --heat -o reports/saliency/emi_001.png
	$(TARGET_DIR)/release/perceive saliency eval --dataset tests/fixtures/saliency-nus-scene --sun checkpoints/sun_mit1003/sun.json -o reports/saliency/nus_scene
	$(TARGET_DIR)/release/perceive saliency eval --dataset tests/fixtures/saliency-mit1003 --sun checkpoints/sun_mit1003/sun.json -o reports/saliency/mit1003
	$(TARGET_DIR)/release/perceive saliency movie --images tests/fixtures/saliency-nus-scene/stimuli --sun checkpoints/sun_mit1003/sun.json -o reports/saliency/movies
	$(TARGET_DIR)/release/perceive-train emi --dataset tests/fixtures/saliency-nus-scene --held-out tests/fixtures/saliency-mit1003 --config train/configs/emi.toml --out checkpoints/emi_nus_scene
	$(TARGET_DIR)/release/perceive saliency eval --dataset tests/fixtures/saliency-mit1003 --model emi --emi checkpoints/emi_nus_scene/emi.toml -o reports/saliency/mit1003_fitted_emi
	$(TARGET_DIR)/release/perceive oculomotor saccades -o reports/oculomotor/saccades
	$(TARGET_DIR)/release/perceive oculomotor pursuit -o reports/oculomotor/pursuit
	$(TARGET_DIR)/release/perceive oculomotor eye-hand -o reports/oculomotor/eye_hand
	$(TARGET_DIR)/release/perceive oculomotor fit -o reports/oculomotor/fit_main_sequence
	$(TARGET_DIR)/release/perceive oculomotor compare -o reports/oculomotor/compare
	$(TARGET_DIR)/release/perceive oculomotor fit --params robots/eye_burst_limit.toml --parameters beta,gamma,q,snr,drive_limit -o reports/oculomotor/fit_burst_limit
	$(TARGET_DIR)/release/perceive oculomotor saccades --params reports/oculomotor/fit_burst_limit/fitted.toml -o reports/oculomotor/saccades_burst_limit
	$(TARGET_DIR)/release/perceive oculomotor fit --params robots/eye_main_sequence.toml --fit-durations --max-evaluations 400 -o reports/oculomotor/fit_segments
	$(TARGET_DIR)/release/perceive oculomotor saccades --params reports/oculomotor/fit_segments/fitted.toml --segments reports/oculomotor/fit_segments/segments.toml -o reports/oculomotor/saccades_fitted
	$(TARGET_DIR)/release/perceive-train oculomotor-fit --steps 30 --out reports/oculomotor/gradient_fit
	$(TARGET_DIR)/release/perceive results -o docs/results

# Python venv with Pinocchio (the peer and the golden-fixture generator).
$(PY_PIN):
	python3 -m venv $(VENV)/pin
	$(VENV)/pin/bin/pip install -q -r benches/peers/requirements.txt

golden: $(PY_PIN)
	$(PY_PIN) tests/fixtures/pinocchio/generate.py > tests/fixtures/pinocchio/human_arm_7dof.json.tmp
	mv tests/fixtures/pinocchio/human_arm_7dof.json.tmp tests/fixtures/pinocchio/human_arm_7dof.json

peers: deps deps-bench $(PY_PIN) $(PY_TORCH) $(PY_CV)
	bash benches/peers/run_peers.sh $(PY_PIN) $(TARGET_DIR)/peers
	$(CARGO) build --release -p perceive
	bash benches/peers/run_vision_peer.sh $(TARGET_DIR)/release/perceive $(TARGET_DIR)/peers
	$(PY_TORCH) benches/peers/torch_mlp.py --threads 1 --variants branched_bmm,plain_mlp > $(TARGET_DIR)/peers/torch_mlp.json.tmp
	mv $(TARGET_DIR)/peers/torch_mlp.json.tmp $(TARGET_DIR)/peers/torch_mlp.json
	$(PY_CV) benches/peers/opencv_saliency.py --sizes 640x480 --threads 1 > $(TARGET_DIR)/peers/opencv_saliency.json.tmp
	mv $(TARGET_DIR)/peers/opencv_saliency.json.tmp $(TARGET_DIR)/peers/opencv_saliency.json
	$(PY_CV) benches/peers/ilqr_eye_numpy.py > $(TARGET_DIR)/peers/ilqr_eye_numpy.json.tmp
	mv $(TARGET_DIR)/peers/ilqr_eye_numpy.json.tmp $(TARGET_DIR)/peers/ilqr_eye_numpy.json

$(PY_CV):
	python3 -m venv $(VENV)/cv
	$(VENV)/cv/bin/pip install -q -r benches/peers/requirements-saliency.txt

$(PY_TORCH):
	python3 -m venv $(VENV)/torch
	$(VENV)/torch/bin/pip install -q -r benches/peers/requirements-torch.txt

bench: deps peers
	PERCEIVE_PEER_DIR=$(abspath $(TARGET_DIR))/peers $(CARGO) bench --bench dynamics --bench sim --bench dataset --bench vision
	PERCEIVE_PEER_DIR=$(abspath $(TARGET_DIR))/peers RAYON_NUM_THREADS=1 $(CARGO) bench --bench saliency --bench ilqg --bench affordance
	PERCEIVE_PEER_DIR=$(abspath $(TARGET_DIR))/peers RAYON_NUM_THREADS=1 $(CARGO) bench -p perceive-train --bench training --bench oculomotor
	PERCEIVE_PEER_DIR=$(abspath $(TARGET_DIR))/peers RAYON_NUM_THREADS=1 $(CARGO) bench -p perceive-eval --bench inference

# libFuzzer runs of every reader (fuzz/README.md): nightly Rust and cargo-fuzz, installed when
# missing; from the repository root, as the smoke runs, so that paths inside inputs (a tune part's
# arm, robots/pneumatic_arm.urdf) resolve in both; FUZZ_SECONDS per target (libFuzzer's -max_total_time), with the target's dictionary
# (fuzz/dict/NAME.dict); new inputs go to the working corpus $(FUZZ_CORPUS)/NAME, unpacked
# from the kept inputs of earlier runs (fuzz/grown/NAME.tar.gz) and seeded by fuzz/corpus/NAME.
# `make fuzz-pack` keeps what they found, `make fuzz-coverage` measures perceive's own lines.
# `make test` runs the stable smoke of the same harnesses instead.
FUZZ_SECONDS ?= 60
FUZZ_TARGETS ?= $(basename $(notdir $(wildcard fuzz/fuzz_targets/*.rs)))
FUZZ_CORPUS := $(abspath $(TARGET_DIR))/fuzz-corpus
FUZZ_FLAGS := -rss_limit_mb=2048 -malloc_limit_mb=1100 -timeout=10
PACK := tar --sort=name --mtime=@0 --owner=0 --group=0 --numeric-owner
fuzz-tools: deps
	rustup toolchain list | grep -q nightly || rustup toolchain install nightly --profile minimal --component llvm-tools-preview
	command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz --locked

fuzz: fuzz-tools
	cargo +nightly fuzz build --fuzz-dir fuzz -O
	for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(FUZZ_CORPUS)/$$t && tar -xzf fuzz/grown/$$t.tar.gz -C $(FUZZ_CORPUS)/$$t && \
	  cargo +nightly fuzz run --fuzz-dir fuzz -O $$t $(FUZZ_CORPUS)/$$t fuzz/corpus/$$t -- \
	    -max_total_time=$(FUZZ_SECONDS) $$([ -f fuzz/dict/$$t.dict ] && echo -dict=fuzz/dict/$$t.dict) \
	    $(FUZZ_FLAGS) || exit 1; \
	done

# Keeps the inputs of the working corpora that reach a feature the kept ones do not
# (libFuzzer's -set_cover_merge=1), each named by its SHA-1, packed again reproducibly.
fuzz-pack: fuzz-tools
	for t in $(FUZZ_TARGETS); do \
	  rm -rf $(FUZZ_CORPUS)/.kept-$$t && mkdir -p $(FUZZ_CORPUS)/.kept-$$t && \
	  tar -xzf fuzz/grown/$$t.tar.gz -C $(FUZZ_CORPUS)/.kept-$$t && \
	  cargo +nightly fuzz run --fuzz-dir fuzz -O $$t $(FUZZ_CORPUS)/.kept-$$t $(FUZZ_CORPUS)/$$t -- \
	    -set_cover_merge=1 $(FUZZ_FLAGS) && \
	  $(PACK) -C $(FUZZ_CORPUS)/.kept-$$t -cf - . | gzip -n -9 > fuzz/grown/.partial-$$t.tar.gz && \
	  mv fuzz/grown/.partial-$$t.tar.gz fuzz/grown/$$t.tar.gz || exit 1; \
	done

# Line coverage of perceive's own sources by each target's kept inputs: cargo fuzz coverage,
# then llvm-cov report without the dependencies' files.
fuzz-coverage: fuzz-tools
	for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(FUZZ_CORPUS)/$$t && tar -xzf fuzz/grown/$$t.tar.gz -C $(FUZZ_CORPUS)/$$t && \
	  (cd fuzz && cargo +nightly fuzz coverage $$t $(FUZZ_CORPUS)/$$t corpus/$$t && \
	    host=$$(rustc +nightly -vV | sed -n 's/host: //p') && \
	    $$(rustc +nightly --print sysroot)/lib/rustlib/$$host/bin/llvm-cov report \
	      target/$$host/coverage/$$host/release/$$t -instr-profile=coverage/$$t/coverage.profdata \
	      --ignore-filename-regex='(\.cargo|rustc|vendor|fuzz)/' | tail -1) || exit 1; \
	done

clean:
	$(CARGO) clean
