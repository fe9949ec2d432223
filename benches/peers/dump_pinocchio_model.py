"""Dumps the model Pinocchio parses from a URDF as plain text for pinocchio_urdf_bench.cpp
(the wheel ships no urdfdom headers, so the C++ peer rebuilds the same model with addJoint).

usage: python dump_pinocchio_model.py FILE.urdf > model.txt
One line per joint: name parent type ax ay az  R(9, row-major) p(3)  mass c(3) I(6: xx xy yy xz yz zz)
then one line of position limits. type is RX, RY, RZ or RU (revolute, unaligned axis).
"""
import sys

import numpy as np
import pinocchio as pin


def main():
    model = pin.buildModelFromUrdf(sys.argv[1])
    print(model.njoints - 1)
    for i in range(1, model.njoints):
        j = model.joints[i]
        short = j.shortname()
        kind = {"JointModelRX": "RX", "JointModelRY": "RY", "JointModelRZ": "RZ"}.get(short, "RU")
        axis = np.array(j.axis) if kind == "RU" else np.zeros(3)
        m = model.jointPlacements[i]
        inertia = model.inertias[i]
        I = inertia.inertia
        fields = [
            model.names[i],
            str(model.parents[i]),
            kind,
            *map(repr, axis.tolist()),
            *map(repr, m.rotation.reshape(-1).tolist()),
            *map(repr, m.translation.tolist()),
            repr(inertia.mass),
            *map(repr, inertia.lever.tolist()),
            *map(repr, [float(I[0, 0]), float(I[0, 1]), float(I[1, 1]), float(I[0, 2]), float(I[1, 2]), float(I[2, 2])]),
        ]
        print(" ".join(fields))
    print(" ".join(map(repr, model.lowerPositionLimit.tolist())))
    print(" ".join(map(repr, model.upperPositionLimit.tolist())))


if __name__ == "__main__":
    main()
