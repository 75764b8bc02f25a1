"""The engines' field declarations (model/engine_support.py): a declared field runs at any
value, an undeclared one at its default only, nested objects are checked in turn, and a class
the engine does not run is refused by name."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated

import numpy as np

from hybrid_impedance.model.engine_support import (
    COMPILED,
    COMPILED_WHOLE,
    fields_run_by,
    unsupported_value,
)


@dataclass(frozen=True)
class _Inner:
    gain: Annotated[float, COMPILED] = 1.0
    new_option: float = 0.0


@dataclass(frozen=True)
class _Outer:
    inner: Annotated[_Inner, COMPILED] = field(default_factory=_Inner)
    items: Annotated[tuple[_Inner, ...], COMPILED] = ()
    vector: tuple[float, ...] = (1.0, 2.0)
    array: np.ndarray = field(default_factory=lambda: np.zeros(3))
    settings: Annotated[object, COMPILED_WHOLE] = None


CLASSES = {_Outer, _Inner}


def check(value: object) -> str | None:
    return unsupported_value(value, "compiled", CLASSES, "scenario")


def test_declared_fields_run_at_any_value_and_undeclared_ones_at_their_default():
    assert check(_Outer()) is None
    assert check(_Outer(inner=_Inner(gain=7.0))) is None
    assert check(_Outer(vector=(1.0, 2.0), array=np.zeros(3))) is None
    assert check(_Outer(vector=(1.0, 2.5))) == (
        "scenario.vector = (1.0, 2.5): the compiled engine runs this field at its default only "
        "((1.0, 2.0)); run it on Python")
    assert check(_Outer(array=np.zeros(4))).startswith("scenario.array = array(")
    assert check(_Outer(array=np.eye(1)[0] * np.ones(3))).startswith("scenario.array")


def test_nested_objects_are_checked_in_turn_and_a_class_the_engine_does_not_run_is_refused():
    assert check(_Outer(inner=_Inner(new_option=1.0))).startswith(
        "scenario.inner.new_option = 1.0: the compiled engine runs this field at its default")
    assert check(_Outer(items=(_Inner(), _Inner(new_option=2.0)))).startswith(
        "scenario.items.new_option = 2.0")

    @dataclass(frozen=True)
    class Mine(_Inner):
        pass

    assert check(_Outer(inner=Mine())) == (
        "scenario.inner is a Mine, which the compiled engine does not run (of its kind it runs "
        "_Inner only); run it on Python")


def test_a_field_taken_whole_is_not_looked_into():
    assert check(_Outer(settings=_Inner(new_option=3.0))) is None
    assert check(_Outer(settings=object())) is None


def test_the_fields_an_engine_runs_are_the_declared_ones_in_the_class_order():
    assert fields_run_by(_Outer, "compiled") == ("inner", "items", "settings")
    assert fields_run_by(_Inner, "compiled") == ("gain",)
    assert fields_run_by(_Inner, "mujoco") == ()
