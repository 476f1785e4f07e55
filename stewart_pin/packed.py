"""A bundle's arrays packed into one float64, one int64 and one bool buffer, for the compiled loop.

numba unboxes every array argument of a compiled call (about 0.1-0.2 us each, through the
compiled entry point), and the compiled loop's named bundles hold about a hundred arrays: that
unboxing cost more than the arithmetic of a mechanism interval. :func:`pack` copies a bundle
(a NamedTuple whose fields are annotated with the kinds below, or ``float``, ``int``,
``bool``) into a :class:`Packed`, four arrays, and gives the same NamedTuple of views into
them for Python; inside a kernel :func:`unpack` rebuilds the NamedTuple of views from the
packed arrays (fixed offsets and shapes in :attr:`Packed.layout`), so the kernels keep reading
named fields (``st.theta_hat``), never positions. The views are C-ordered arrays of the same
numba types the kernels get elsewhere (float64, int64, bool), so no kernel compiles a second
copy. :func:`copy_back` writes what a kernel changed back into the arrays a bundle was packed from
(their owners' own: the controller's ``theta_hat``, the supervisor's, the simulator's state).

A compiled call's bundles go packed as one set (:func:`pack` of a tuple of bundles: their
layouts one after the other in the same four arrays; a kernel unpacks each from its first row,
``unpack(Class, packed, row)``, :func:`layout_rows` apart), since even four arrays a bundle
were 46 arrays for the compiled loop's interval: measured, 2.4 us a call through the entry point
(a kernel doing nothing on the run's own arguments), 0.6 us for its two sets (8 arrays). Every
layout row carries its field's tag (a hash of its class's and its own name), so a bundle
unpacked from a wrong row raises IndexError.
"""

from __future__ import annotations

import typing
import zlib
from typing import Annotated, Any, NamedTuple

import numpy as np
from numba.core import cgutils, types
from numba.core.datamodel import models
from numba.core.imputils import impl_ret_new_ref
from numba.extending import lower_builtin, lower_getattr_generic, register_model, type_callable
from numba.np.arrayobj import load_item, populate_array

__all__ = [
    "ArrayKind",
    "BoolArray1",
    "FloatArray1",
    "FloatArray2",
    "FloatArray3",
    "FloatArray4",
    "IntArray1",
    "IntArray2",
    "Packed",
    "PackedViews",
    "ReadOnlyFloatArray2",
    "copy_back",
    "field_kinds",
    "layout_rows",
    "pack",
    "unpack",
]


class ArrayKind(NamedTuple):
    """What an array field of a packed bundle holds: ``"float"``, ``"int"`` or ``"bool"``
    items, in ``ndim`` dimensions; ``readonly``: a kernel's view of it is typed read-only (as
    a frozen parameter's array is: a kernel compiles once per argument type, and read-only is
    a type of its own, so a constant the Python path passes from the parameters shares the
    compiled loop's code only when both are read-only)."""

    items: str
    ndim: int
    readonly: bool = False


FloatArray1 = Annotated[np.ndarray, ArrayKind("float", 1)]
FloatArray2 = Annotated[np.ndarray, ArrayKind("float", 2)]
FloatArray3 = Annotated[np.ndarray, ArrayKind("float", 3)]
FloatArray4 = Annotated[np.ndarray, ArrayKind("float", 4)]
ReadOnlyFloatArray2 = Annotated[np.ndarray, ArrayKind("float", 2, readonly=True)]
IntArray1 = Annotated[np.ndarray, ArrayKind("int", 1)]
IntArray2 = Annotated[np.ndarray, ArrayKind("int", 2)]
BoolArray1 = Annotated[np.ndarray, ArrayKind("bool", 1)]

# the columns of Packed.layout: the offset, the shape (0-padded), the field's tag
_OFFSET, _SHAPE, _TAG, _LAYOUT_WIDTH = 0, 1, 5, 6
_MAX_NDIM = _TAG - _SHAPE


class Packed(NamedTuple):
    """A bundle's values in four arrays (see :func:`pack`)."""

    floats: np.ndarray  # float64: the float arrays' entries (C order) and the float scalars
    ints: np.ndarray  # int64: the int arrays' entries and the int scalars
    bools: np.ndarray  # bool: the bool arrays' entries and the bool scalars
    layout: np.ndarray  # int64 (fields, 6): per field its offset, its shape (0-padded), its tag


_KINDS: dict[type, tuple[tuple[str, Any], ...]] = {}


def field_kinds(cls: type) -> tuple[tuple[str, Any], ...]:
    """``(name, kind)`` of every field of the bundle class ``cls``: an :class:`ArrayKind`, or
    ``float``, ``int``, ``bool`` for a scalar. Raises TypeError for any other annotation."""
    kinds = _KINDS.get(cls)
    if kinds is None:
        hints = typing.get_type_hints(cls, include_extras=True)
        found = []
        for name in cls._fields:
            hint = hints[name]
            if hint in (float, int, bool):
                found.append((name, hint))
                continue
            meta = [m for m in getattr(hint, "__metadata__", ()) if isinstance(m, ArrayKind)]
            if len(meta) != 1:
                raise TypeError(
                    f"{cls.__name__}.{name}: a packed bundle's field is float, int, bool or an "
                    f"array kind of stewart_pin.packed (FloatArray1 ...), not {hint!r}"
                )
            found.append((name, meta[0]))
        kinds = _KINDS[cls] = tuple(found)
    return kinds


def _field_tag(cls: type, name: str) -> int:
    """The tag of field ``name`` of the bundle class ``cls`` in a layout (a CRC-32 of the
    class's and the field's names): a kernel checks every field's, so a bundle unpacked from
    another class's rows (a wrong first row in a packed set) raises instead of reading them."""
    return zlib.crc32(f"{cls.__module__}.{cls.__qualname__}.{name}".encode())


def layout_rows(cls: type) -> int:
    """How many rows of a layout a bundle of class ``cls`` takes (one a field): in a packed
    set (:func:`pack` of a tuple of bundles) the next bundle's first row is this much further."""
    return len(field_kinds(cls))


def _items(kind: Any) -> str:
    """Which buffer of :class:`Packed` holds a field of this kind."""
    if isinstance(kind, ArrayKind):
        return kind.items
    return {float: "float", int: "int", bool: "bool"}[kind]


_LAYOUT_ERROR = "a packed bundle's layout does not fit its class or reaches beyond its buffers"
_BUFFER = {"float": 0, "int": 1, "bool": 2}  # the buffers' places in Packed
_DTYPE = {"float": np.float64, "int": np.int64, "bool": np.bool_}


def pack(bundle: Any) -> tuple[Packed, Any]:
    """``(packed, views)``: the bundle's values copied into a :class:`Packed`, and a bundle of
    the same class whose arrays are views into it (scalars as they were). ``bundle`` may also
    be a plain tuple of bundles (a packed set: the arrays a compiled call gets, unboxed as
    four): then their layouts follow each other (the k-th bundle's first row is the sum of
    :func:`layout_rows` of those before it, where a kernel unpacks it,
    ``unpack(Class, packed, row)``) and ``views`` is the tuple of their views. Raises
    TypeError when a value does not match its field's kind."""
    single = hasattr(type(bundle), "_fields")
    bundles = (bundle,) if single else tuple(bundle)
    fields = []  # (class, name, kind, value, size) of every field of every bundle
    counts = dict.fromkeys(_BUFFER, 0)
    for part in bundles:
        cls = type(part)
        if not hasattr(cls, "_fields"):
            raise TypeError(f"a packed set holds bundles (NamedTuples), not {cls.__name__}")
        for (name, kind), value in zip(field_kinds(cls), part, strict=True):
            if isinstance(kind, ArrayKind):
                value = np.asarray(value)
                if value.ndim != kind.ndim or value.dtype.kind not in {
                    "float": "f", "int": "iu", "bool": "b"
                }[kind.items]:  # fmt: skip
                    raise TypeError(
                        f"{cls.__name__}.{name}: expected a {kind.ndim}-D {kind.items} array, "
                        f"got {value.ndim}-D {value.dtype}"
                    )
                size = value.size
            else:
                size = 1
            fields.append((cls, name, kind, value, size))
            counts[_items(kind)] += size
    buffers = {items: np.empty(n, dtype=_DTYPE[items]) for items, n in counts.items()}
    layout = np.zeros((len(fields), _LAYOUT_WIDTH), dtype=np.int64)
    values = []
    at = dict.fromkeys(_BUFFER, 0)
    for k, (cls, name, kind, value, size) in enumerate(fields):
        items = _items(kind)
        target, offset = buffers[items], at[items]
        layout[k, _OFFSET] = offset
        layout[k, _TAG] = _field_tag(cls, name)
        if isinstance(kind, ArrayKind):
            layout[k, _SHAPE:_SHAPE + value.ndim] = value.shape
            view = target[offset:offset + size].reshape(value.shape)
            view[...] = value
            values.append(view)
        else:
            target[offset] = value
            values.append(value)
        at[items] += size
    packed = Packed(buffers["float"], buffers["int"], buffers["bool"], layout)
    views, row = [], 0
    for part in bundles:
        n = layout_rows(type(part))
        views.append(type(part)(*values[row:row + n]))
        row += n
    return packed, views[0] if single else tuple(views)


def unpack(cls: type, packed: Packed, row: int | None = None) -> Any:
    """The bundle of class ``cls`` whose arrays are views into ``packed`` (as :func:`pack`
    gave); in a kernel, the same from the compiled arrays (no copy). ``row``: its first row
    in the layout of a packed set (without it the layout must be this class's alone). Raises
    IndexError when the layout's rows are not this class's fields or reach beyond the
    buffers."""
    kinds = field_kinds(cls)
    rows = packed.layout.shape[0]
    first = 0 if row is None else int(row)
    if (rows != len(kinds) if row is None else not 0 <= first <= rows - len(kinds)) or (
        packed.layout.shape[1] != _LAYOUT_WIDTH
    ):
        raise IndexError(_LAYOUT_ERROR)
    values = []
    for k, (name, kind) in enumerate(kinds):
        entry = packed.layout[first + k]
        if int(entry[_TAG]) != _field_tag(cls, name):
            raise IndexError(_LAYOUT_ERROR)
        offset = int(entry[_OFFSET])
        if isinstance(kind, ArrayKind):
            shape = tuple(int(d) for d in entry[_SHAPE:_SHAPE + kind.ndim])
            target = packed[_BUFFER[kind.items]]
            values.append(target[offset:offset + int(np.prod(shape))].reshape(shape))
        else:
            values.append(kind(packed[_BUFFER[_items(kind)]][offset]))
    return cls(*values)


_ITEM_TYPES = {"float": types.float64, "int": types.int64, "bool": types.boolean}


class PackedViews(types.NamedTuple):
    """The numba type of :func:`unpack`'s bundle in a kernel: the NamedTuple of its views,
    typed as a NamedTuple of the same fields (every NamedTuple operation applies), of a type
    of its own that holds no reference (its data model, :class:`_PackedViewsModel`, lists no
    member for numba's reference counting).

    Its views hold no reference either (:func:`_lower_unpack` makes them with no meminfo), so
    counting the bundle's references did nothing at run time; but numba writes an
    ``NRT_incref``/``NRT_decref`` per array of a tuple (after extracting every member of each
    array) wherever a kernel copies or drops the tuple, and the compiled loop's interval
    copies its bundles (about a hundred arrays) at each inlined call: measured, 54 000 of the
    79 000 lines of that kernel's LLVM IR. A field read from the bundle is an array of the
    usual type, so the kernels it is passed to compile for the types they get elsewhere (only
    a kernel taking a whole bundle, ``_save_state(st, ...)``, is typed on this type); reading
    it counts no reference either (:func:`_packed_views_getattr`)."""

    def __init__(self, fields, cls):
        super().__init__(fields, cls)
        self.name = f"PackedViews[{self.name}]"


@register_model(PackedViews)
class _PackedViewsModel(models.StructModel):
    """A NamedTuple's layout (one member a field, as numba's ``TupleModel``), with nothing for
    numba's reference counting to traverse: see :class:`PackedViews`."""

    def __init__(self, dmm, fe_type):
        members = [(f"f{k}", t) for k, t in enumerate(fe_type)]
        super().__init__(dmm, fe_type, members)

    def traverse(self, builder):
        return []


@lower_getattr_generic(PackedViews)
def _packed_views_getattr(context, builder, typ, value, attr):
    """A field of a :class:`PackedViews` bundle (preferred by numba over the NamedTuples'
    own, which counts one more reference to the field's array): the view is handed on as a
    new reference, so no ``NRT_incref`` is written for it; numba's later ``NRT_decref`` of a
    view without a meminfo does nothing."""
    index = typ.fields.index(attr)
    return impl_ret_new_ref(context, builder, typ[index], builder.extract_value(value, index))


def _compiled_bundle_type(cls: Any, packed: Any) -> Any:
    """The numba type of ``unpack(cls, packed)`` in a kernel (the NamedTuple of C-ordered
    arrays and scalars), or None when ``cls`` is not a bundle class or ``packed`` not a
    :class:`Packed` of writable 1-D C-ordered buffers and a 2-D C-ordered int64 layout."""
    if not isinstance(cls, types.NamedTupleClass) or not isinstance(packed, types.BaseTuple):
        return None
    wanted = [(_ITEM_TYPES[items], 1) for items in _BUFFER] + [(types.int64, 2)]
    if len(packed.types) != len(wanted) or not all(
        isinstance(t, types.Array) and t.layout == "C" and t.mutable and (t.dtype, t.ndim) == w
        for t, w in zip(packed.types, wanted, strict=True)
    ):
        return None
    target = cls.instance_class
    fields = [
        types.Array(_ITEM_TYPES[kind.items], kind.ndim, "C", readonly=kind.readonly)
        if isinstance(kind, ArrayKind)
        else _ITEM_TYPES[_items(kind)]
        for _, kind in field_kinds(target)
    ]
    return PackedViews(fields, target)


@type_callable(unpack)
def _type_unpack(context):
    """The compiled :func:`unpack`'s typing (:func:`_compiled_bundle_type`)."""

    def typer(cls, packed, row=None):
        if row is not None and not isinstance(row, types.Integer):
            return None
        return _compiled_bundle_type(cls, packed)

    return typer


@lower_builtin(unpack, types.NamedTupleClass, types.BaseTuple, types.Integer)
@lower_builtin(unpack, types.NamedTupleClass, types.BaseTuple)
def _lower_unpack(context, builder, sig, args):
    """The compiled :func:`unpack`, written straight into the calling kernel (no function of
    its own to compile per bundle class: the generated-code version cost about 1 s of compile
    per class): one check that the layout has a row per field (from the first row given, in
    a packed set), that every row's tag is its field's (:func:`_field_tag`) and that every
    field lies inside its buffer (else IndexError), then per field its value, an array field as a
    C-ordered view made as :func:`numba.carray` makes one (the data pointer into the buffer,
    the shape from the layout, C strides, no reference of its own: a sliced view costs two
    atomic reference counts, and a reshaped one a helper call, together more than unboxing the
    array was; sound while the packed arrays outlive the call, as a kernel's arguments do)."""
    bundle_type = sig.return_type
    packed_type = sig.args[1]
    arrays = [
        context.make_array(t)(context, builder, builder.extract_value(args[1], n))
        for n, t in enumerate(packed_type.types)
    ]
    buffers, table = arrays[:3], arrays[3]
    lengths = [builder.extract_value(a.shape, 0) for a in buffers]
    named = field_kinds(bundle_type.instance_class)
    kinds = [kind for _, kind in named]
    intp = context.get_value_type(types.intp)
    zero = intp(0)
    rows = builder.extract_value(table.shape, 0)
    if len(args) == 3:  # (a bundle of a packed set, from its first row)
        first = context.cast(builder, args[2], sig.args[2], types.intp)
        outside = builder.or_(
            builder.icmp_signed("<", first, zero),
            builder.icmp_signed(">", builder.add(first, intp(len(kinds))), rows),
        )
    else:
        first = zero
        outside = builder.icmp_signed("!=", rows, intp(len(kinds)))
    bad = builder.or_(
        outside,
        builder.icmp_signed("!=", builder.extract_value(table.shape, 1), intp(_LAYOUT_WIDTH)),
    )
    with cgutils.if_unlikely(builder, bad):
        context.call_conv.return_user_exc(builder, IndexError, (_LAYOUT_ERROR,))
    base = builder.mul(first, intp(_LAYOUT_WIDTH))
    fields = []
    for k, kind in enumerate(kinds):
        buffer = _BUFFER[_items(kind)]
        ndim = kind.ndim if isinstance(kind, ArrayKind) else 0

        def entry(column, k=k):
            at = builder.add(base, intp(k * _LAYOUT_WIDTH + column))
            return builder.load(builder.gep(table.data, [at]))

        row = [entry(column) for column in range(_SHAPE + ndim)]
        tag = _field_tag(bundle_type.instance_class, named[k][0])
        bad = builder.or_(bad, builder.icmp_signed("!=", entry(_TAG), intp(tag)))
        offset, shape = row[_OFFSET], row[_SHAPE:]
        size = intp(1)
        for extent in shape:
            bad = builder.or_(bad, builder.icmp_signed("<", extent, zero))
            size = builder.mul(size, extent)
        bad = builder.or_(bad, builder.icmp_signed("<", offset, zero))
        end = builder.add(offset, size)
        bad = builder.or_(bad, builder.icmp_signed(">", end, lengths[buffer]))
        fields.append((buffer, offset, shape))
    with cgutils.if_unlikely(builder, bad):
        context.call_conv.return_user_exc(builder, IndexError, (_LAYOUT_ERROR,))
    values = []
    for (buffer, offset, shape), field_type in zip(fields, bundle_type.types, strict=True):
        source = buffers[buffer]
        pointer = builder.gep(source.data, [offset])
        if not isinstance(field_type, types.Array):
            values.append(load_item(context, builder, packed_type.types[buffer], pointer))
            continue
        itemsize = context.get_abi_sizeof(context.get_data_type(field_type.dtype))
        strides = []
        stride = intp(itemsize)
        for extent in reversed(shape):
            strides.append(stride)
            stride = builder.mul(stride, extent)
        strides.reverse()
        view = context.make_array(field_type)(context, builder)
        populate_array(
            view, data=pointer, shape=shape, strides=strides, itemsize=intp(itemsize),
            meminfo=None,
        )  # fmt: skip
        values.append(view._getvalue())
    return context.make_tuple(builder, bundle_type, values)


def copy_back(views: Any, originals: Any, skip: tuple[str, ...] = ()) -> None:
    """Every array of the bundle ``views`` (from :func:`pack`) written back into the same
    field of ``originals`` (the bundle it was packed from), but the fields named in ``skip``."""
    for name, view, original in zip(type(views)._fields, views, originals, strict=True):
        if name in skip or not isinstance(view, np.ndarray):
            continue
        original[...] = view
