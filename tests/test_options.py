"""The options model (cdprstiff.options): Compute (what to compute) and Execution (how to run),
checked when made with the CLI's messages, SweepOptions the two of them whole, every constant
defined once."""

from __future__ import annotations

import numpy as np
import pytest

from cdprstiff.errors import CdprError
from cdprstiff.kernels import solvers


@pytest.mark.parametrize(
    ("make", "kwargs", "message"),
    [
        ("Compute", {"model": "rigid"}, "--model: unknown model 'rigid'; choose one of elastic, full"),
        ("Compute", {"wfw_method": "qp"}, "--wfw-method: unknown method 'qp'; choose one of exact, lp"),
        ("Compute", {"wfw_method": "lp", "polygon": 2}, "--polygon: a polygon needs at least 3 vertices, got 2"),
        (
            "Compute",
            {"wfw_method": "lp", "polygon": 1025},
            "--polygon: at most 1024 vertices, got 1025 (with 1024 the polygon is already within 5e-6 of the force "
            "disk's radius)",
        ),
        ("Compute", {"polygon": 2.5}, "--polygon: expected an integer, got 2.5"),
        ("Compute", {"solver": "HIGHS"}, "--solver: names the solver of the LP; use it with --wfw-method lp"),
        ("Compute", {"wfw_method": "lp", "solver": " "}, "--solver: expected the name of a cvxpy solver, got ' '"),
        ("Execution", {"executor": "slurm"}, "--executor: unknown executor 'slurm'; choose one of local, dask"),
        ("Execution", {"compress": "zip"}, "--compress: unknown compression 'zip'; choose one of lzf, gzip"),
        ("Execution", {"workers": 0}, "--workers: at least 1, got 0"),
        ("Execution", {"workers": 2.0}, "--workers: expected an integer, got 2.0"),
        ("Execution", {"chunk_size": 0}, "--chunk-size: at least 1, got 0"),
        ("Execution", {"scheduler": 8786}, "--scheduler: expected an address such as tcp://host:8786, got 8786"),
    ],
)
def test_compute_and_execution_are_checked_when_made(make, kwargs, message):
    """Each part raises the CLI's message, the one SweepOptions raises for the same value."""
    from cdprstiff import options as opts

    with pytest.raises(CdprError) as part:
        getattr(opts, make)(**kwargs)
    assert str(part.value) == message
    with pytest.raises(CdprError) as whole:
        opts.SweepOptions(**kwargs)
    assert str(whole.value) == message


def test_a_value_with_several_faults_is_named_as_before():
    """SweepOptions checks its fields in its old order, across the two parts."""
    from cdprstiff.options import SweepOptions

    with pytest.raises(CdprError, match="--executor: unknown executor"):
        SweepOptions(executor="slurm", wfw_method="lp", polygon=2)
    with pytest.raises(CdprError, match="--polygon: a polygon needs"):
        SweepOptions(wfw_method="lp", polygon=2, scheduler=1)
    with pytest.raises(CdprError, match="--model: unknown model"):
        SweepOptions(compress="zip", model="rigid")


def test_sweep_options_are_a_compute_and_an_execution():
    import dataclasses
    import pickle

    from cdprstiff.options import Compression, Compute, Execution, Executor, Model, SweepOptions, WfwMethod

    assert SweepOptions(model="full", workers=2).model == Model.FULL == "full"
    assert SweepOptions(model="full", workers=2).workers == 2
    options = SweepOptions(
        model="full",
        wfw_method="lp",
        polygon=np.int64(12),
        solver=" highs",
        executor="dask",
        scheduler="tcp://h:8786",
        workers=2,
        chunk_size=100,
        compress="gzip",
    )
    compute, execution = options.compute, options.execution
    assert compute == Compute(model="full", wfw_method="lp", polygon=12, solver="HIGHS")
    assert type(compute.polygon) is int
    assert execution == Execution(
        executor=Executor.DASK, scheduler="tcp://h:8786", workers=2, chunk_size=100, compress=Compression.GZIP
    )
    assert SweepOptions.of(compute, execution) == options
    assert (
        SweepOptions.of(compute, execution).as_dict()
        == options.as_dict()
        == {**compute.as_dict(), **execution.as_dict()}
    )
    assert options.as_dict()["wfw_method"] == "lp"
    assert type(options.as_dict()["wfw_method"]) is str
    assert [f.name for f in dataclasses.fields(SweepOptions)] == [*compute.as_dict(), *execution.as_dict()]
    assert SweepOptions.of() == SweepOptions()
    assert SweepOptions.of(Compute(model="full")) == SweepOptions(model="full")
    assert SweepOptions().compute.plain
    assert not options.compute.plain
    assert not options.plain
    assert dataclasses.replace(options, workers=1).execution.workers == 1
    assert dataclasses.replace(options, workers=1).compute == compute
    for value in (options, compute, execution):
        assert pickle.loads(pickle.dumps(value)) == value
        assert hash(pickle.loads(pickle.dumps(value))) == hash(value)
    assert Compute(wfw_method=WfwMethod.LP).solves_per_point(3)
    assert not Compute(model="full").solves_per_point(3)
    assert Compute(model="full").solves_per_point(4)
    with pytest.raises(dataclasses.FrozenInstanceError):
        compute.model = "elastic"


def test_every_option_constant_is_defined_once():
    from cdprstiff import options
    from cdprstiff.kernels import fields
    from cdprstiff.run import sweep

    assert fields.DEFAULT_POLYGON is solvers.DEFAULT_POLYGON is options.DEFAULT_POLYGON == 32
    assert sweep.MAX_POLYGON is options.MAX_POLYGON == 1024
    assert fields.WFW_METHODS is options.WFW_METHODS == ("exact", "lp")
    assert fields.MODELS is options.MODELS == ("elastic", "full")
    assert options.EXECUTORS == ("local", "dask")
    assert options.COMPRESSIONS == ("lzf", "gzip")
