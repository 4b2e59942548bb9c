"""The machine's limit for a sweep, as a plain serial process (the "limit" row of bench.py).

    python scripts/limit_serial.py ROBOT N OUT.h5

Loads the robot, runs ``cdprstiff.kernels.fields.evaluate`` (whatever kernel that is:
numpy today, compiled later, with the same API) over blocks of 256 grid rows into one
reused buffer, writes each block with one h5py call per field into ``OUT.h5.partial``, and
renames the file: no pool, no checksums, no record of chunks, no overlap of computing and
writing. Inside a block the kernel is called on as many rows as the sweep gives it at once
(``sweep._BLOCK`` points), so that both use the kernel alike. Prints one JSON object: the
seconds spent in the kernel and in the writes (the process's start-up is not in them).
"""

from __future__ import annotations

import json
import os
import sys
import time

t_start = time.perf_counter()

import h5py  # noqa: E402
import numpy as np  # noqa: E402

from cdprstiff.kernels.fields import SPECS, empty_fields, evaluate  # noqa: E402
from cdprstiff.kernels.kinematics import geometry_from_robot  # noqa: E402
from cdprstiff.robot import load_robot  # noqa: E402
from cdprstiff.robot.bundled import resolve  # noqa: E402
from cdprstiff.run.sweep import _BLOCK  # noqa: E402

BLOCK_ROWS = 256


def main(robot_name: str, n: int, out: str) -> dict:
    robot = load_robot(resolve(robot_name)).with_grid(n=n)
    geom = geometry_from_robot(robot)
    xs, ys = robot.grid.xs, robot.grid.ys
    buf = empty_fields((BLOCK_ROWS, xs.size))
    step = max(1, _BLOCK // xs.size)
    tmp = out + ".partial"
    t_kernel = t_write = 0.0
    with h5py.File(tmp, "w") as f:
        datasets = {name: f.create_dataset(name, shape=(ys.size, xs.size), dtype=s.dtype) for name, s in SPECS.items()}
        for r0 in range(0, ys.size, BLOCK_ROWS):
            r1 = min(r0 + BLOCK_ROWS, ys.size)
            t0 = time.perf_counter()
            for b0 in range(r0, r1, step):
                b1 = min(b0 + step, r1)
                evaluate(geom, xs[None, :], ys[b0:b1, None], out={k: v[b0 - r0 : b1 - r0] for k, v in buf.items()})
            t1 = time.perf_counter()
            for name, d in datasets.items():
                d[r0:r1] = buf[name][: r1 - r0]
            t_kernel += t1 - t0
            t_write += time.perf_counter() - t1
    os.replace(tmp, out)
    return {"kernel_s": t_kernel, "write_s": t_write, "points": int(xs.size * ys.size), "numpy": np.__version__}


if __name__ == "__main__":
    result = main(sys.argv[1], int(sys.argv[2]), sys.argv[3])
    result["in_process_s"] = time.perf_counter() - t_start
    print(json.dumps(result))
