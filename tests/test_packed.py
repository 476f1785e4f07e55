"""A bundle packed into four arrays (stewart_pin.packed) reads and writes the same named
fields as the bundle, in Python and in a compiled kernel."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from stewart_pin.packed import (
    ArrayKind,
    BoolArray1,
    FloatArray1,
    FloatArray2,
    FloatArray3,
    FloatArray4,
    IntArray1,
    IntArray2,
    Packed,
    PackedViews,
    ReadOnlyFloatArray2,
    copy_back,
    field_kinds,
    layout_rows,
    pack,
    unpack,
)


class Sample(NamedTuple):
    """Every kind a packed bundle holds, the arrays of different sizes so that a wrong
    offset or shape reads another field's entries."""

    vector: FloatArray1
    matrix: FloatArray2
    stack: FloatArray3
    blocks: FloatArray4
    counters: IntArray1
    table: IntArray2
    flags: BoolArray1
    gain: float
    every: int
    enabled: bool


def _sample() -> Sample:
    rng = np.random.default_rng(7)
    return Sample(
        rng.normal(size=5), rng.normal(size=(3, 4)), rng.normal(size=(2, 3, 3)),
        rng.normal(size=(2, 2, 3, 3)), np.array([3, -1, 7]), np.arange(6).reshape(3, 2),
        np.array([True, False, True, True]), 0.25, 9, True,
    )  # fmt: skip


@njit
def _read_and_write(packed):
    """Every field's value folded into one number, then each array's first entry changed."""
    s = unpack(Sample, packed)
    total = s.gain * s.every + (1.0 if s.enabled else 0.0)
    for i in range(s.vector.shape[0]):
        total += (i + 1) * s.vector[i]
    for i in range(3):
        for m in range(4):
            total += (i + 2 * m) * s.matrix[i, m]
    for i in range(2):
        for m in range(3):
            for n in range(3):
                total += (i + m - n) * s.stack[i, m, n]
                total += (i - m + 2 * n) * s.blocks[1, i, m, n]
    for i in range(3):
        total += (i + 1) * s.counters[i] + s.table[i, 0] - 2 * s.table[i, 1]
    for i in range(4):
        if s.flags[i]:
            total += i + 1
    s.vector[0] = -1.0
    s.matrix[2, 3] = -2.0
    s.stack[1, 2, 2] = -3.0
    s.counters[2] = -4
    s.flags[1] = True
    return total


def _folded(s: Sample) -> float:
    i = np.arange(1, 6)
    total = s.gain * s.every + float(s.enabled) + float(i @ s.vector)
    total += sum((a + 2 * b) * s.matrix[a, b] for a in range(3) for b in range(4))
    for a in range(2):
        for b in range(3):
            for c in range(3):
                total += (a + b - c) * s.stack[a, b, c] + (a - b + 2 * c) * s.blocks[1, a, b, c]
    total += sum((a + 1) * s.counters[a] + s.table[a, 0] - 2 * s.table[a, 1] for a in range(3))
    return total + sum(a + 1 for a in range(4) if s.flags[a])


def test_the_fields_kinds_come_from_the_annotations():
    kinds = dict(field_kinds(Sample))
    assert kinds["stack"] == ArrayKind("float", 3)
    assert kinds["table"] == ArrayKind("int", 2)
    assert kinds["flags"] == ArrayKind("bool", 1)
    assert (kinds["gain"], kinds["every"], kinds["enabled"]) == (float, int, bool)


def test_the_python_views_hold_the_bundles_values_in_four_arrays():
    sample = _sample()
    packed, views = pack(sample)
    assert isinstance(packed, Packed)
    assert packed.floats.size == 5 + 12 + 18 + 36 + 1  # the float arrays and the gain
    for original, view, again in zip(sample, views, unpack(Sample, packed), strict=True):
        np.testing.assert_array_equal(view, original)
        np.testing.assert_array_equal(again, original)
        if isinstance(view, np.ndarray):
            assert view.dtype == original.dtype and view.flags.c_contiguous
            assert not np.shares_memory(view, original)  # (a copy: copy_back takes it home)


def test_a_kernel_reads_every_field_by_name_and_its_writes_reach_the_views_and_the_owner():
    sample = _sample()
    packed, views = pack(sample)
    # (every entry weighed differently: a field read at a wrong offset changes the sum)
    assert _read_and_write(packed) == pytest.approx(_folded(sample), rel=0, abs=1e-12)
    assert (views.vector[0], views.matrix[2, 3], views.stack[1, 2, 2]) == (-1.0, -2.0, -3.0)
    assert views.counters[2] == -4 and views.flags[1]
    assert sample.vector[0] != -1.0  # the owner's arrays change only with copy_back
    copy_back(views, sample, skip=("flags",))
    assert (sample.vector[0], sample.matrix[2, 3], sample.stack[1, 2, 2]) == (-1.0, -2.0, -3.0)
    assert sample.counters[2] == -4 and not sample.flags[1]


def test_a_value_of_the_wrong_kind_is_refused_by_name():
    sample = _sample()._replace(matrix=np.zeros(4))
    with pytest.raises(TypeError, match="Sample.matrix: expected a 2-D float array"):
        pack(sample)
    with pytest.raises(TypeError, match="Sample.counters: expected a 1-D int array"):
        pack(_sample()._replace(counters=np.zeros(3)))


def test_a_layout_beyond_the_buffer_raises_instead_of_reading_other_memory():
    packed, _ = pack(_sample())
    layout = packed.layout.copy()
    layout[1, 1] = 30  # the matrix's rows made 30: past the float buffer's end
    with pytest.raises(IndexError, match="beyond its buffer"):
        _read_and_write(packed._replace(layout=layout))


class _Smaller(NamedTuple):
    """Another bundle class: a packed one of these is not a packed :class:`Sample`."""

    vector: FloatArray1
    gain: float


def test_another_bundles_packed_arrays_are_refused_by_a_kernel():
    packed, _ = pack(_Smaller(np.zeros(100), 1.0))  # (room enough for Sample's float fields)
    with pytest.raises(IndexError, match="does not fit its class"):
        _read_and_write(packed)


def test_a_negative_offset_in_the_layout_raises():
    packed, _ = pack(_sample())
    layout = packed.layout.copy()
    layout[0, 0] = -1
    with pytest.raises(IndexError, match="beyond its buffer"):
        _read_and_write(packed._replace(layout=layout))


def test_unpacking_in_a_kernel_compiles_no_function_of_its_own():
    """The compiled unpack is written into the calling kernel: a generated function per
    bundle class cost about 1 s of compilation each (ten classes in the compiled loop)."""
    from numba.core import event

    class Fresh(NamedTuple):  # (a class no kernel of this process has unpacked yet)
        vector: FloatArray1
        gain: float

    @njit
    def first_entry(packed):
        return unpack(Fresh, packed).vector[0]

    packed, views = pack(Fresh(np.array([2.5, 1.0]), 3.0))
    compiled = []

    class Names(event.Listener):
        def on_start(self, ev):
            dispatcher = (ev.data or {}).get("dispatcher")
            compiled.append(getattr(getattr(dispatcher, "py_func", None), "__name__", ""))

        def on_end(self, ev):
            pass

    with event.install_listener("numba:compile", Names()):
        assert first_entry(packed) == views.vector[0]
    assert "first_entry" in compiled
    assert not [name for name in compiled if "unpack" in name], compiled


@njit
def _gain_of(bundle):
    return bundle.gain


@njit
def _copied(packed):
    """The bundle copied under three names and passed whole to another kernel (numba counts
    the references of a tuple's arrays at every copy and drop of it)."""
    s = unpack(Sample, packed)
    t = s
    u = t
    u.vector[0] += 1.0
    return _gain_of(u) + t.matrix[0, 0] + s.counters[0]


def _meminfos(numba_type) -> int:
    """How many references numba's reference counting finds in a value of ``numba_type``:
    what ``NRTContext.get_meminfos`` collects (it writes an ``NRT_incref``/``NRT_decref`` for
    each, at every copy and drop), from the same data models."""
    from numba.core.datamodel import default_manager

    model = default_manager[numba_type]
    own = 1 if model.has_nrt_meminfo() else 0
    return own + sum(_meminfos(member) for member, _ in model.traverse(None))


def test_a_bundle_unpacked_in_a_kernel_holds_no_reference_for_numba_to_count():
    """Its views have no meminfo (they live as long as the packed arrays a kernel gets), so
    counting the bundle's references did nothing at run time; writing that counting was
    54 000 of the 79 000 lines of the compiled loop's LLVM IR (about a hundred arrays in
    bundles copied at each inlined call), about half of its compilation."""
    from numba.core import types

    packed, views = pack(_sample())
    before = views.vector[0]
    assert _copied(packed) == views.gain + views.matrix[0, 0] + views.counters[0]
    assert views.vector[0] == before + 1.0  # (the write reached the packed arrays)
    (bundle_type,) = _gain_of.signatures[0]
    assert isinstance(bundle_type, PackedViews) and bundle_type.fields == Sample._fields
    assert _meminfos(bundle_type) == 0
    # the same arrays in a plain NamedTuple: one reference per array field
    plain = types.NamedTuple(bundle_type.types, Sample)
    assert _meminfos(plain) == sum(isinstance(t, types.Array) for t in bundle_type.types) == 7


@njit
def _strides(packed):
    s = unpack(Sample, packed)
    return s.vector.strides, s.matrix.strides, s.stack.strides, s.blocks.strides, s.table.strides


def test_a_kernels_views_have_the_strides_of_c_ordered_arrays():
    """(numba indexes a C-ordered array from its shape; its strides are what it hands on,
    to NumPy or back to Python.)"""
    packed, views = pack(_sample())
    assert _strides(packed) == (
        views.vector.strides, views.matrix.strides, views.stack.strides, views.blocks.strides,
        views.table.strides,
    )  # fmt: skip


class _Hinges(NamedTuple):
    """A constant (read-only in a kernel, as the parameters' frozen arrays) beside a buffer."""

    base: ReadOnlyFloatArray2
    lengths: FloatArray1


@njit
def _sum_into(packed):
    h = unpack(_Hinges, packed)
    for i in range(h.base.shape[0]):
        h.lengths[i] = h.base[i, 0] + h.base[i, 1] + h.base[i, 2]


@njit
def _write_constant(packed):
    unpack(_Hinges, packed).base[0, 0] = 1.0


def test_a_read_only_field_is_read_in_a_kernel_and_cannot_be_written():
    packed, views = pack(_Hinges(np.arange(18.0).reshape(6, 3), np.zeros(6)))
    _sum_into(packed)
    np.testing.assert_array_equal(views.lengths, np.arange(18.0).reshape(6, 3).sum(axis=1))
    with pytest.raises(TypingError):
        _write_constant(packed)


def test_read_only_buffers_are_refused_by_a_kernel():
    packed, _ = pack(_sample())
    floats = packed.floats.copy()
    floats.flags.writeable = False  # (the views would let a kernel write into them)
    with pytest.raises(TypingError):
        _read_and_write(packed._replace(floats=floats))


# ------------------------------------------------------------------ packed sets
_SET_HINGES = np.arange(18.0).reshape(6, 3)


def _set() -> tuple:
    """A packed set's bundles: a :class:`Sample`, a :class:`_Hinges` and another sample."""
    other = _sample()._replace(vector=np.linspace(-2.0, 3.0, 7), gain=-1.5, every=4)
    return _sample(), _Hinges(_SET_HINGES.copy(), np.zeros(6)), other


_HINGES_ROW = layout_rows(Sample)
_OTHER_ROW = _HINGES_ROW + layout_rows(_Hinges)


@njit
def _read_the_set(packed):
    """Each bundle of the set from its first row: the first sample's fold (its first entries
    changed), the hinges' sums written, the second sample's fold."""
    first = _read_and_write_at(packed, 0)
    h = unpack(_Hinges, packed, _HINGES_ROW)
    for i in range(h.base.shape[0]):
        h.lengths[i] = h.base[i, 0] + h.base[i, 1] + h.base[i, 2]
    return first, _read_and_write_at(packed, _OTHER_ROW)


@njit
def _read_and_write_at(packed, row):
    s = unpack(Sample, packed, row)
    total = s.gain * s.every + (1.0 if s.enabled else 0.0)
    for i in range(s.vector.shape[0]):
        total += (i + 1) * s.vector[i]
    s.vector[0] = -10.0 - row
    return total


def _vector_fold(sample: Sample) -> float:
    return sample.gain * sample.every + float(sample.enabled) + float(
        np.dot(np.arange(1, sample.vector.size + 1), sample.vector)
    )


def test_a_packed_set_holds_its_bundles_in_four_arrays_read_from_each_ones_first_row():
    """A compiled call's bundles packed as one set (four arrays to unbox, not four a bundle):
    each is read by name from its first row, and the writes reach each one's own views."""
    bundles = _set()
    packed, views = pack(bundles)
    assert isinstance(packed, Packed) and len(views) == 3
    assert packed.layout.shape[0] == 2 * layout_rows(Sample) + layout_rows(_Hinges)
    assert packed.floats.size == 2 * (5 + 12 + 18 + 36 + 1) + 2 + 18 + 6  # (the second: 7)
    first, second = _read_the_set(packed)
    assert first == pytest.approx(_vector_fold(bundles[0]), rel=0, abs=1e-12)
    assert second == pytest.approx(_vector_fold(bundles[2]), rel=0, abs=1e-12)
    assert views[0].vector[0] == -10.0 and views[2].vector[0] == -10.0 - _OTHER_ROW
    np.testing.assert_array_equal(views[1].lengths, _SET_HINGES.sum(axis=1))
    for bundle, view, row in zip(bundles, views, (0, _HINGES_ROW, _OTHER_ROW), strict=True):
        again = unpack(type(bundle), packed, row)
        for mine, theirs in zip(view, again, strict=True):
            np.testing.assert_array_equal(mine, theirs)
    copy_back(views[1], bundles[1])
    np.testing.assert_array_equal(bundles[1].lengths, _SET_HINGES.sum(axis=1))


@pytest.mark.parametrize("row", [1, _HINGES_ROW, _OTHER_ROW - 1, -1, _OTHER_ROW + 1])
def test_a_bundle_unpacked_from_a_wrong_first_row_of_a_set_raises(row):
    """Every layout row carries its field's tag (its class and name): a wrong first row (one
    off, another bundle's, past either end) raises instead of reading other fields' numbers,
    in a kernel and in Python."""
    packed, _ = pack(_set())
    with pytest.raises(IndexError, match="does not fit its class"):
        _read_and_write_at(packed, row)
    with pytest.raises(IndexError, match="does not fit its class"):
        unpack(Sample, packed, row)


def test_a_set_is_not_a_bundle_of_its_first_class():
    """Without a first row the layout must be the class's alone: a set's is longer."""
    packed, _ = pack(_set())
    with pytest.raises(IndexError, match="does not fit its class"):
        _read_and_write(packed)


def test_a_packed_set_holds_bundles_only():
    with pytest.raises(TypeError, match="holds bundles"):
        pack((_sample(), np.zeros(3)))
