#!/usr/bin/env python3
"""Rebuilds a perceive expert from its model.safetensors alone (tensors + JSON manifest) with
numpy and prints its predictions for the windows in a JSON file (rows x J*w, flattened).

Usage: checkpoint_forward.py MODEL.safetensors PROBE.json
"""
import json
import sys

import numpy as np
from safetensors import safe_open


def main():
    path, probe = sys.argv[1], sys.argv[2]
    with safe_open(path, framework="numpy") as f:
        manifest = json.loads(f.metadata()["perceive_manifest"])
        t = {k: f.get_tensor(k).astype(np.float64) for k in f.keys()}
    arch = manifest["architecture"]["expert"]
    j, w = arch["joints"], arch["width"]
    norm = manifest["normalisation"]
    x = np.array(json.load(open(probe)), dtype=np.float64).reshape(-1, j * w)
    x = (x - np.array(norm["input_mean"])) / np.array(norm["input_std"])
    h = x.reshape(-1, j, w).transpose(1, 0, 2)  # [J, B, w]
    for k in range(len(arch["branch"])):
        h = np.tanh(h @ t[f"branch.{k}.weight"] + t[f"branch.{k}.bias"][:, None, :])
    z = h.transpose(1, 0, 2).reshape(x.shape[0], -1)
    layers = len(arch["trunk"]) + 1
    for k in range(layers):
        z = z @ t[f"trunk.{k}.weight"] + t[f"trunk.{k}.bias"]
        if k < layers - 1:
            z = np.tanh(z)
    y = z * np.array(norm["target_std"]) + np.array(norm["target_mean"])
    print(json.dumps(y.reshape(-1).tolist()))


if __name__ == "__main__":
    main()
